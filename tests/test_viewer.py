"""``mjwalker view`` in MuJoCo's viewer, under a virtual X server (Xvfb), as a user sees it."""

import colorsys
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import types

import numpy as np
import pytest
from PIL import Image, ImageGrab

from mjwalker.core import validate
from mjwalker.core.errors import InvalidArgumentError, PhysicsError
from mjwalker.lab import solvers, table
from mjwalker.lab.settings import QSettings
from mjwalker.physics import sim
from mjwalker.physics.model import load_model

XVFB, XDOTOOL = shutil.which("Xvfb"), shutil.which("xdotool")
# CI installs both (.ci/run); elsewhere the window tests need them installed
needs_x = pytest.mark.skipif(
    not (XVFB and XDOTOOL) and not os.environ.get("CI"),
    reason="needs Xvfb and xdotool (Debian: apt-get install xvfb xdotool)",
)
WALK = solvers.policy_iteration(table.TRANS, table.REWARDS["walk"], 0.9).policy
TRANSITION = re.compile(
    r"state\s+(\d+)\s+action (\d) \(.*\)\s+->\s+state\s+(\d+)\s+dx ([+-]\d+\.\d+) m\s+fall (yes|no)"
)


@pytest.fixture(scope="module")
def display():
    """A fresh Xvfb display, its number chosen by Xvfb itself."""
    read, write = os.pipe()
    server = subprocess.Popen(
        [XVFB, "-displayfd", str(write), "-screen", "0", "640x480x24", "-nolisten", "tcp"],
        pass_fds=(write,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write)
    with os.fdopen(read) as announced:
        number = announced.readline().strip()
    assert number.isdigit(), "Xvfb did not start"
    yield f":{number}"
    server.terminate()
    server.wait(10)


def start_view(display, *argv):
    """``mjwalker view`` on ``display``, once it says its window is open. The tests' MUJOCO_GL
    (egl) is passed on: view has to pick GLFW itself."""
    # A shell that starts the tests in the background ignores SIGINT in them, and a process that
    # starts with SIGINT ignored ignores Ctrl-C for good: handled here, it starts at its default.
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    viewer = subprocess.Popen(
        [sys.executable, "-m", "mjwalker", "view", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "DISPLAY": display},
    )
    opened = viewer.stdout.readline()
    assert "viewer is open" in opened, viewer.communicate(timeout=30)
    return viewer


def screenshot(display):
    return np.asarray(ImageGrab.grab(xdisplay=display).convert("RGB"))


def leg_mask(image, geom, of="biped"):
    """Pixels of the colour of ``geom`` (its hue, saturated) as the model of body ``of`` gives
    it."""
    rgba = load_model(body=of, textures=False).geom(geom).rgba
    hue, saturation, _ = colorsys.rgb_to_hsv(*rgba[:3])
    hsv = np.asarray(Image.fromarray(image).convert("HSV"), dtype=float) / 255
    distance = np.abs(hsv[..., 0] - hue)
    distance = np.minimum(distance, 1 - distance)  # hue is an angle
    return (distance < 0.04) & (hsv[..., 1] > 0.8 * saturation) & (hsv[..., 2] > 0.25)


def watch_a_walk(display, *argv):
    """Two screenshots of ``mjwalker view *argv`` walking for 3 s at 4x real time, 1 s apart,
    and what it printed; it walked forward without a fall. (At 1x, 3 s hold three or four
    actions, and the walk's first push is its fourth: a busy machine made it none.)"""
    viewer = start_view(display, *argv, "--seconds", "3", "--speed", "4")
    time.sleep(0.7)
    first = screenshot(display)
    time.sleep(1.0)
    second = screenshot(display)
    out, err = viewer.communicate(timeout=60)
    assert viewer.returncode == 0, err
    actions, falls, distance = re.search(
        r"(\d+) actions in [\d.]+ s, (\d+) falls, ([+-][\d.]+) m walked", out
    ).groups()
    assert int(actions) > 0 and int(falls) == 0 and float(distance) > 0
    return first, second


@needs_x
def test_view_shows_the_robot_walking(display):
    first, second = watch_a_walk(display)
    for shot in (first, second):
        assert leg_mask(shot, "right_thigh").sum() > 200  # the right leg, red
        assert leg_mask(shot, "left_thigh").sum() > 200  # the left leg, blue
    # the legs moved between the two screenshots (not only the overlay's numbers)
    assert (leg_mask(first, "right_thigh") != leg_mask(second, "right_thigh")).sum() > 100


@needs_x
def test_view_shows_the_hexapod_walking_from_its_3d_camera(display):
    first, second = watch_a_walk(display, "--body", "hexapod")
    # The camera tracks the body from behind, right and above: both tripods in view, tripod A
    # red and tripod B blue (the sky and the torso are blue too, but paler).
    for shot in (first, second):
        assert leg_mask(shot, "front_left_thigh", "hexapod").sum() > 200  # tripod A
        assert leg_mask(shot, "front_right_thigh", "hexapod").sum() > 200  # tripod B
    mask = leg_mask(first, "front_left_thigh", "hexapod")
    assert (mask != leg_mask(second, "front_left_thigh", "hexapod")).sum() > 100


@needs_x
def test_view_manual_takes_the_keys_pressed(display):
    viewer = start_view(display, "--manual", "--seconds", "4")
    keyboard = {**os.environ, "DISPLAY": display}
    for key in ("Right", "Down", "Return", "Left", "Down"):
        subprocess.run([XDOTOOL, "key", key], env=keyboard, check=True)
        time.sleep(0.1)
    out, err = viewer.communicate(timeout=60)
    assert viewer.returncode == 0, err
    lines = out.splitlines()
    taken = [
        tuple(map(int, match.groups()[:3]))
        for match in map(TRANSITION.search, lines)
        if match is not None
    ]
    # from state 0: lift the right leg, swing it forward; reset; lift the left leg, then the
    # right leg's back/forward in state 4, which is the table's backward push of the left foot
    assert taken == [(0, 0, 1), (1, 1, 2), (0, 2, 4), (4, 1, 7)]
    assert lines.index("reset: state 0") == 2  # after the first two transitions
    assert [match.group(5) for match in map(TRANSITION.search, lines) if match] == ["no"] * 4


def run_view(environment):
    return subprocess.run(
        [sys.executable, "-m", "mjwalker", "view", "--seconds", "1"],
        capture_output=True,
        text=True,
        env=environment,
        timeout=60,
    )


def test_view_without_a_display_says_so_in_one_line():
    done = run_view({k: v for k, v in os.environ.items() if k != "DISPLAY"})
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert "DISPLAY" in done.stderr and "Xvfb" in done.stderr


def test_view_with_an_unreachable_display_says_so_in_one_line():
    done = run_view({**os.environ, "DISPLAY": ":4321"})
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert "DISPLAY=:4321" in done.stderr and "Xvfb" in done.stderr


@needs_x
def test_view_selects_glfw_before_mujoco_loads_whatever_mujoco_gl_says(display):
    code = (
        "from mjwalker.app import cli\n"
        "assert cli.main(['view', '--seconds', '0.3']) == 0\n"
        "import mujoco\n"
        "print(mujoco.GLContext.__module__)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={**os.environ, "DISPLAY": display, "MUJOCO_GL": "egl"},
        timeout=60,
        check=True,
    )
    assert done.stdout.splitlines()[-1] == "mujoco.glfw"


class FakeWindow:
    """Stands in for ``mujoco.viewer.launch_passive``'s handle: open for ``frames`` checks."""

    def __init__(self, frames):
        self.frames, self.closed = frames, False
        self.cam = types.SimpleNamespace()

    def is_running(self):
        self.frames -= 1
        return self.frames > 0 and not self.closed

    def set_texts(self, texts):
        pass

    def sync(self):
        pass

    def close(self):
        self.closed = True


@pytest.fixture
def fake_window(monkeypatch):
    import mujoco.viewer

    window = FakeWindow(frames=2000)
    monkeypatch.setattr(mujoco.viewer, "launch_passive", lambda *args, **kwargs: window)
    return window


@pytest.mark.parametrize("seconds", [12.0, 3600.0, validate.MAX_VIEW_SECONDS])
def test_the_viewer_takes_every_duration_the_cli_takes(fake_window, seconds):
    # `view --seconds 12` once printed "seconds must be in (0, 10]" with the window open
    from mjwalker.clients.viewer import Viewer

    walker = sim.WalkerSim(1)
    shown = Viewer(walker, WALK, speed=validate.MAX_SPEED, report=lambda line: None).run(seconds)
    assert shown.steps > 0 and fake_window.closed


def failing_after(walker, moves, monkeypatch):
    """Make ``walker.go`` raise a PhysicsError after ``moves`` actions; the actions taken."""
    taken, real_go = [], walker.go

    def go(action):
        if len(taken) == moves:
            raise PhysicsError("injected fault")
        taken.append(action)
        return real_go(action)

    monkeypatch.setattr(walker, "go", go)
    return taken


def test_a_failure_after_the_window_opens_closes_it(fake_window, monkeypatch):
    from mjwalker.clients.viewer import Viewer

    walker = sim.WalkerSim(1)
    moves = failing_after(walker, 3, monkeypatch)
    with pytest.raises(PhysicsError, match="injected"):
        Viewer(walker, WALK, speed=validate.MAX_SPEED, report=lambda line: None).run(5.0)
    assert fake_window.closed and len(moves) == 3


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"seconds": validate.MAX_VIEW_SECONDS * 2}, "seconds must be in"),
        ({"seconds": 0.0}, "seconds must be in"),
        ({"speed": 1000.0}, "speed must be in"),
        ({"start": 16}, "state must be in"),
        ({"policy": [0] * 15}, "policy"),
    ],
)
def test_bad_viewer_arguments_are_refused_before_any_window(monkeypatch, arguments, message):
    import mujoco.viewer

    from mjwalker.clients import viewer

    def no_window(*args, **kwargs):
        raise AssertionError("a window was opened")

    monkeypatch.setattr(mujoco.viewer, "launch_passive", no_window)
    monkeypatch.setattr(viewer, "check_display", no_window)
    with pytest.raises(InvalidArgumentError, match=message):
        viewer.view(**{"policy": WALK, **arguments})


FAILING_VIEW = """
import sys
from mjwalker.app import cli
from mjwalker.physics import sim
from mjwalker.core.errors import PhysicsError

go, moves = sim.WalkerSim.go, []
def failing_go(self, action):
    if len(moves) == 2:
        raise {error}("injected after the window opened")
    moves.append(action)
    return go(self, action)
sim.WalkerSim.go = failing_go
sys.exit(cli.main(["view", "--seconds", "30", "--speed", "8"]))
"""


@needs_x
@pytest.mark.parametrize(("error", "code"), [("PhysicsError", 2), ("RuntimeError", 1)])
def test_a_failure_in_the_open_window_ends_the_process_cleanly(display, error, code):
    done = subprocess.run(
        [sys.executable, "-c", FAILING_VIEW.format(error=error)],
        capture_output=True,
        text=True,
        env={**os.environ, "DISPLAY": display},
        timeout=60,
    )
    # a clean exit with the command's own code, never a signal (a segfault was -11 / 139)
    assert done.returncode == code, done.stderr
    assert "viewer is open" in done.stdout
    assert "injected after the window opened" in done.stderr
    if code == 2:
        assert done.stderr.count("\n") == 1


class Lines:
    """A process's stdout, line by line as it comes, read in a thread of its own."""

    def __init__(self, process):
        import queue
        import threading

        self.process, self.seen, self._lines = process, [], queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.process.stdout:
            self._lines.put(line.rstrip("\n"))
        self._lines.put(None)

    def wait_for(self, pattern, timeout=60.0):
        """The match of the next line that matches ``pattern`` (lines before it are kept)."""
        deadline = time.monotonic() + timeout
        while True:
            line = self._lines.get(timeout=max(deadline - time.monotonic(), 0.01))
            assert line is not None, f"no line matched {pattern!r} in {self.seen}"
            self.seen.append(line)
            match = re.search(pattern, line)
            if match:
                return match


ACTIONS = r"actions (\d+);"
CLOSING = (
    r"learnt (\d+) actions; epsilon ([\d.]+), alpha ([\d.]+), gamma ([\d.]+); "
    r"greedy gait: (.+) \((\d+(?: -> \d+)+)\), walked (-?[\d.]+) m/s in the sim"
)


def ended(process):
    """Wait for ``process`` to end (killed if it does not within seconds); its stderr."""
    try:
        _, err = process.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        process.kill()
        _, err = process.communicate(timeout=30)
    return err


def press(display, *keys):
    for key in keys:
        subprocess.run([XDOTOOL, "key", key], env={**os.environ, "DISPLAY": display}, check=True)


def overlay(shot):
    return shot[:200, :380].astype(int)  # the top-left corner: the learning figures


@needs_x
def test_view_learn_learns_and_its_keys_change_it(display):
    argv = ("--learn", "--seed", "0", "--speed", "4", "--seconds", "90", "--skip", "100")
    viewer = start_view(display, *argv)
    lines = Lines(viewer)
    try:
        press(display, "End")  # slower: 2x
        first_count = int(lines.wait_for(r"slower: " + ACTIONS).group(1))
        first = screenshot(display)
        time.sleep(2.0)
        press(display, "End")  # 1x
        second_count = int(lines.wait_for(r"slower: " + ACTIONS).group(1))
        second = screenshot(display)
        assert second_count > first_count  # it learns while the window is open
        assert np.abs(overlay(first) - overlay(second)).mean() > 0.5  # and the overlay says so
        press(display, "Up", "Right")
        assert lines.wait_for(r"epsilon \+0\.05: .*epsilon 0\.15,")
        assert lines.wait_for(r"alpha \+0\.05: .*alpha 0\.35,")
        press(display, "Return")
        paused = int(lines.wait_for(ACTIONS + r".*; paused$").group(1))
        time.sleep(1.5)
        press(display, "Return")
        going_on = int(lines.wait_for(r"pause / go on: " + ACTIONS + r".*x$").group(1))
        assert going_on == paused  # nothing learnt while paused
        press(display, *["Home"] * 8)  # 1x, 2x, ... 64x, then as fast as the machine steps
        assert lines.wait_for(r"faster: .*; full speed$")
        asked = time.monotonic()
        press(display, "Insert")
        skipped = lines.wait_for(r"skipped (\d+) actions in [\d.]+ s: " + ACTIONS, timeout=60)
        assert time.monotonic() - asked < 30  # within seconds, on a busy 2-core machine too
        assert int(skipped.group(1)) == 100 and int(skipped.group(2)) >= going_on + 100
        viewer.send_signal(signal.SIGINT)  # Ctrl-C: the window closes; the closing line says it all
        closing = lines.wait_for(CLOSING)
    finally:
        err = ended(viewer)
    assert viewer.returncode == 130, err
    assert int(closing.group(1)) >= int(skipped.group(2))
    assert closing.group(2, 3, 4) == ("0.15", "0.35", "0.90")


@needs_x
def test_view_learn_seeded_with_a_skip_ends_with_a_named_gait(display):
    # epsilon falls over 300 actions (--steps). The skip of 300, asked for during the first action
    # (1.6 s at half speed), follows it, and Ctrl-C comes during the next: 301 actions take epsilon
    # to 0, whatever the machine's load. (Queued skips: test_live; full speed: above.)
    argv = ("--learn", "--seed", "0", "--steps", "300", "--speed", "0.5", "--seconds", "300")
    argv = (*argv, "--skip", "300")
    viewer = start_view(display, *argv)
    lines = Lines(viewer)
    try:
        press(display, "Insert")
        skipped = lines.wait_for(r"skipped 300 actions in [\d.]+ s: " + ACTIONS, timeout=120)
        viewer.send_signal(signal.SIGINT)
        closing = lines.wait_for(CLOSING)
    finally:
        err = ended(viewer)
    assert viewer.returncode == 130, err
    assert int(skipped.group(1)) == int(closing.group(1)) == 301 and float(closing.group(2)) == 0.0
    # the gait the sim's reward pays most for (docs/learning.md: Learning in physics), or the
    # table's walk
    assert closing.group(5) in ("the 4-step scoot", "the 8-step walk"), closing.group(0)
    assert float(closing.group(7)) > 0.1


def test_a_failure_while_learning_in_the_window_closes_it(fake_window, monkeypatch):
    from mjwalker.clients import live
    from mjwalker.clients.learning_viewer import LearningViewer

    walker = sim.WalkerSim(0)
    failing_after(walker, 3, monkeypatch)
    learner = live.LiveLearner(walker, seed=0)
    with pytest.raises(PhysicsError, match="injected"):
        LearningViewer(walker, learner, speed=validate.MAX_SPEED, report=lambda line: None).run(5)
    assert fake_window.closed and learner.steps == 3


def test_a_skip_in_the_window_shows_its_progress_and_learns_what_one_skip_learns(
    fake_window, monkeypatch
):
    from mjwalker.clients import live
    from mjwalker.clients.learning_viewer import LearningViewer

    shown, legends = [], []

    def set_texts(texts):  # the overlay's values, top left; the keys' legend, bottom right
        shown.append(texts[0][3])
        legends.append(texts[1][3])

    monkeypatch.setattr(fake_window, "set_texts", set_texts)

    def report(line):  # the window closes once the skip is told
        if line.startswith("skipped"):
            fake_window.close()

    walker = sim.WalkerSim(0, seed=0)
    learner = live.LiveLearner(walker, seed=0)
    window = LearningViewer(walker, learner, skip=120, report=report)  # chunks of 50, 50, 20
    window.keys.put(next(key.code for key in live.KEYS if key.name == "Insert"))
    assert window.run(60).steps == 120
    progress = [values.splitlines()[-1] for values in shown]
    assert progress == ["50/120 actions", "100/120 actions", "120/120 actions", "1x"]
    assert "skip 120 actions" in legends[-1].splitlines()
    alone = live.LiveLearner(sim.WalkerSim(0, seed=0), seed=0)
    assert alone.skip(120) == 120  # the skip in one go, as the window skipped before
    assert np.array_equal(learner.Q, alone.Q) and learner.last == alone.last
    assert walker.body.x_position() == alone.env.body.x_position()


def test_bad_learning_arguments_are_refused_before_any_window(monkeypatch):
    import mujoco.viewer

    from mjwalker.clients import learning_viewer, viewer

    def no_window(*args, **kwargs):
        raise AssertionError("a window was opened")

    monkeypatch.setattr(mujoco.viewer, "launch_passive", no_window)
    monkeypatch.setattr(viewer, "check_display", no_window)
    for arguments, message in (
        ({"gamma": 1.0}, "gamma"),
        ({"q_settings": {"eta": 0.5}}, "QSettings"),
        ({"speed": 0.0}, "speed"),
        ({"seed": -1}, "seed"),
    ):
        with pytest.raises(InvalidArgumentError, match=message):
            learning_viewer.learn(**arguments)
    with pytest.raises(InvalidArgumentError, match="eta"):  # settings check themselves
        QSettings(eta=0.0)
