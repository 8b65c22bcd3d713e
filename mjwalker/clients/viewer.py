"""The robot in MuJoCo's interactive viewer: a gait walked in real time, or driven by hand.

``view(policy)`` opens MuJoCo's passive viewer (``mujoco.viewer.launch_passive``) on a
:class:`mjwalker.physics.sim.WalkerSim` and walks the policy with ``go()``, as ``mjwalker walk``
does. The
sim's ``watch()`` observer runs every ``FRAME_PERIOD`` of sim time inside each action: it syncs
the viewer and paces sim time against the wall clock (``speed`` times real time). The camera
tracks the torso; an overlay shows the abstract state, the last action and the distance walked.

``view(None)`` is manual: the arrow keys take the four abstract actions (``KEY_ACTIONS``), Enter
puts the robot back into its start state, and each transition is reported (state, action, next
state, dx, fall): the lab's table, felt.

The viewer draws into a window with GLFW: it needs a display (an X server; Xvfb on a machine
without one), and mujoco should be imported after ``use_glfw()``, since it fixes its OpenGL
backend at import.
"""

from __future__ import annotations

import os
import queue
import sys
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from mjwalker.core import validate
from mjwalker.core.errors import DisplayError
from mjwalker.lab import table
from mjwalker.lab.settings import WALK_START

# GLFW key codes: MuJoCo's viewer binds every letter and the digits 0-5 to its own toggles, so
# the actions take the arrow keys, which it leaves alone in a passive viewer.
KEY_ACTIONS = {262: ("Right", 0), 264: ("Down", 1), 263: ("Left", 2), 265: ("Up", 3)}
KEY_RESET = (257, "Enter")
FRAME_PERIOD = 1 / 60  # s of sim time between viewer syncs
MAX_LAG = 0.25  # s of wall time the pacing may fall behind before it stops trying to catch up
CLOSE_TIMEOUT = 5.0  # s to wait for the viewer's window thread to finish


def use_glfw() -> None:
    """Select GLFW as MuJoCo's OpenGL backend, when mujoco is not imported yet (it reads
    ``MUJOCO_GL`` once, at import). The viewer opens its window with GLFW either way."""
    if "mujoco" not in sys.modules:
        os.environ["MUJOCO_GL"] = "glfw"


def check_display() -> str:
    """The display the viewer's window opens on; ``DisplayError`` when there is none. (macOS and
    Windows open windows without a ``DISPLAY``.)"""
    display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY", "")
    if not display and sys.platform not in ("darwin", "win32"):
        raise DisplayError(
            "no display for the viewer's window: set DISPLAY, or on a machine without one run "
            "it under Xvfb (e.g. xvfb-run -a mjwalker view)"
        )
    import glfw

    with warnings.catch_warnings():  # pyGLFW warns on its way to failing
        warnings.simplefilter("ignore")
        opened = glfw.init()
    if not opened:
        raise DisplayError(
            f"cannot open a window on DISPLAY={display}: start an X server there "
            f"(e.g. Xvfb {display} &) or run under xvfb-run -a"
        )
    return display


@dataclass(frozen=True)
class ViewReport:
    """What happened while the viewer was open."""

    steps: int  # actions taken
    falls: int
    distance: float  # m, torso x since the last reset
    wall_s: float  # s the window was open


class Pacer:
    """Maps sim time to wall time, sim time running ``speed`` times as fast as the wall clock."""

    def __init__(self, speed: float, sim_time: float = 0.0):
        self.speed = speed
        self.restart(sim_time)

    def restart(self, sim_time: float) -> None:
        self._wall0, self._sim0 = time.perf_counter(), sim_time

    def delay(self, sim_time: float) -> float:
        """Wall seconds until ``sim_time`` is due (negative: late). Far behind (physics slower
        than ``speed`` asks), it starts again from now: the motion slows instead of jumping."""
        delay = self._wall0 + (sim_time - self._sim0) / self.speed - time.perf_counter()
        if delay < -MAX_LAG:
            self.restart(sim_time)
            return 0.0
        return delay


def describe_transition(moved, leg_names: Sequence[str] = table.LEG_NAMES) -> str:
    """One line for a :class:`mjwalker.physics.action.Transition`: state, action (its leg named by
    ``leg_names``), next state, dx, fall."""
    state, action = moved.state, moved.action
    line = (
        f"state {state:>2}  action {action} ({table.action_name(action, leg_names)}, "
        f"{table.classify(state, action).value})  ->  state {moved.next_state:>2}  "
        f"dx {moved.dx:+.3f} m  fall {'yes' if moved.fell else 'no'}"
    )
    if moved.next_state != moved.expected:
        line += f"  (the table says {moved.expected})"
    return line


class Viewer:
    """MuJoCo's passive viewer on a ``WalkerSim``: walks ``policy``, or takes keys when it is
    None. ``report`` gets one line per event worth telling (opened, each manual transition)."""

    def __init__(
        self,
        walker,
        policy: Sequence[int] | None = None,
        *,
        speed: float = 1.0,
        report: Callable[[str], None] = print,
    ):
        self.walker = walker
        self.policy = None if policy is None else validate.policy(policy)
        self.speed = validate.speed(speed)
        self.report = report
        self.keys: queue.Queue[int] = queue.Queue()
        self._handle = None
        self._deadline = float("inf")
        self._pacer = Pacer(self.speed)
        self._x0 = 0.0
        self._steps = self._falls = 0

    @property
    def manual(self) -> bool:
        return self.policy is None

    def run(self, seconds: float | None = None) -> ViewReport:
        """Open the window and walk (or take keys) until it is closed or ``seconds`` have passed.

        Whatever ends the walk (the deadline, the window closed, an error, Ctrl-C), the window is
        closed and its thread joined before ``run`` returns or raises: a process that exits with
        the viewer's thread still drawing dies in MuJoCo's GL code."""
        import mujoco.viewer

        if seconds is not None:
            seconds = validate.duration(seconds, "seconds", validate.MAX_VIEW_SECONDS)
        walker = self.walker
        before = set(threading.enumerate())
        try:
            self._handle = mujoco.viewer.launch_passive(
                walker.model,
                walker.data,
                key_callback=self.keys.put,
                show_left_ui=False,
                show_right_ui=False,
            )
        except RuntimeError as error:  # on macOS: not run under mjpython
            raise DisplayError(
                f"MuJoCo's viewer cannot start here ({error}); on macOS run: "
                "mjpython -m mjwalker view"
            ) from None
        window_threads = set(threading.enumerate()) - before
        opened = time.perf_counter()
        try:
            if seconds is not None:
                self._deadline = opened + seconds
            self._aim_camera()
            self._x0 = walker.body.x_position()
            self._pacer.restart(walker.data.time)
            self.report(self._opening_line(seconds))
            walker.watch(self._frame, FRAME_PERIOD)
            self._loop()
        finally:
            walker.watch(None)
            self._handle.close()
            for thread in window_threads:
                thread.join(CLOSE_TIMEOUT)
        return ViewReport(
            steps=self._steps,
            falls=self._falls,
            distance=walker.body.x_position() - self._x0,
            wall_s=time.perf_counter() - opened,
        )

    def _loop(self) -> None:
        if self.manual:
            self._take_keys()
        else:
            self._walk()

    def _opening_line(self, seconds: float | None) -> str:
        until = f"closes after {seconds:g} s" if seconds is not None else "close it to stop"
        if self.manual:
            keys = ", ".join(f"{key}: a{a}" for key, a in KEY_ACTIONS.values())
            return f"MuJoCo's viewer is open ({until}); keys {keys}, {KEY_RESET[1]}: reset"
        return f"MuJoCo's viewer is open, walking at {self.speed:g}x real time ({until})"

    def _aim_camera(self) -> None:
        import mujoco

        camera = self._handle.cam
        camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        camera.trackbodyid = self.walker.model.body("torso").id
        camera.distance, camera.azimuth, camera.elevation = self.walker.layout.view

    def _stopping(self) -> bool:
        return time.perf_counter() > self._deadline or not self._handle.is_running()

    def _frame(self) -> None:
        """The observer of each physics chunk: show it when it is due, then wait for the wall
        clock. A frame already late is skipped (a software-rendered window draws fewer frames
        than FRAME_PERIOD asks for), so the gait keeps to real time."""
        if self._stopping():  # let the action finish at full speed
            return
        sim_time = self.walker.data.time
        if self._pacer.delay(sim_time) < 0:
            return
        self._show()
        delay = self._pacer.delay(sim_time)
        if delay > 0:
            time.sleep(delay)

    def _show(self) -> None:
        import mujoco

        self._handle.set_texts(self._overlay(mujoco))
        self._handle.sync()

    def _overlay(self, mujoco) -> list[tuple]:
        walker = self.walker
        legs = walker.layout.leg_names
        moved = walker.last
        last = "none yet"
        if moved is not None:
            last = (
                f"{moved.action}: {table.action_name(moved.action, legs)} "
                f"({table.classify(moved.state, moved.action).value}"
                f"{', fell' if moved.fell else ''})"
            )
        font, grid = mujoco.mjtFontScale.mjFONTSCALE_150, mujoco.mjtGridPos
        texts = [
            (
                font,
                grid.mjGRID_TOPLEFT,
                "state\nlast action\ndistance\nsim time",
                f"{table.describe_state(walker.state, legs)}\n{last}\n"
                f"{walker.body.x_position() - self._x0:+.2f} m\n{walker.data.time:.1f} s",
            )
        ]
        if self.manual:
            texts.append(
                (
                    font,
                    grid.mjGRID_BOTTOMLEFT,
                    "\n".join([key for key, _ in KEY_ACTIONS.values()] + [KEY_RESET[1]]),
                    "\n".join(
                        [f"a{a} {table.action_name(a, legs)}" for _, a in KEY_ACTIONS.values()]
                        + ["back to the start state"]
                    ),
                )
            )
        return texts

    def _act(self, action: int) -> None:
        self.walker.go(action)
        self._steps += 1
        self._falls += self.walker.last.fell

    def _walk(self) -> None:
        while not self._stopping():
            self._act(int(self.policy[self.walker.state]))

    def _take_keys(self) -> None:
        while not self._stopping():
            try:
                key = self.keys.get(timeout=FRAME_PERIOD)
            except queue.Empty:
                self._show()
                continue
            if key == KEY_RESET[0]:
                state = self.walker.reset()
                self._x0 = self.walker.body.x_position()
                self.report(f"reset: state {state}")
            elif key in KEY_ACTIONS:
                self._pacer.restart(self.walker.data.time)
                self._act(KEY_ACTIONS[key][1])
                self.report(describe_transition(self.walker.last, self.walker.layout.leg_names))
            self._show()


def view(
    policy: Sequence[int] | None = None,
    *,
    seconds: float | None = None,
    speed: float = 1.0,
    start: int = WALK_START,
    settings=None,
    seed: int | None = None,
    report: Callable[[str], None] = print,
) -> ViewReport:
    """Walk ``policy`` (or, with None, take keys) in MuJoCo's viewer from ``start``, in a sim
    with ``settings`` (a :class:`mjwalker.lab.settings.SimSettings`; default: the defaults) whose
    reading noise ``seed`` seeds.

    Raises ``DisplayError`` when no window can be opened.
    """
    # Every argument is checked before a window opens.
    start = validate.state(start)
    speed = validate.speed(speed)
    if seconds is not None:
        seconds = validate.duration(seconds, "seconds", validate.MAX_VIEW_SECONDS)
    if policy is not None:
        policy = validate.policy(policy)
    seed = validate.seed(seed)
    check_display()
    use_glfw()
    from mjwalker.physics.sim import WalkerSim

    walker = WalkerSim(start, settings=settings, seed=seed)
    return Viewer(walker, policy, speed=speed, report=report).run(seconds)
