"""Offscreen rendering and video (mjwalker.clients.render)."""

import os
import subprocess
import sys

import imageio.v2 as imageio
import imageio_ffmpeg
import numpy as np
import pytest

from mjwalker.clients import render
from mjwalker.core.errors import InvalidArgumentError, InvalidFileError
from mjwalker.lab import solvers, table
from mjwalker.lab.settings import QSettings
from mjwalker.physics import sim

WALK_POLICY = solvers.policy_iteration(table.TRANS, table.REWARDS["walk"], 0.9).policy


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    path = tmp_path_factory.mktemp("video") / "walk.mp4"
    recorded = render.record_walk(WALK_POLICY, path, seconds=4.0, width=320, height=240, fps=8)
    return path, recorded


def read_frames(path, width, height):
    if path.suffix == ".gif":
        return np.stack(imageio.mimread(path))
    command = [imageio_ffmpeg.get_ffmpeg_exe(), "-loglevel", "error", "-i", str(path)]
    command += ["-f", "rawvideo", "-pix_fmt", "rgb24", "-"]
    decoded = subprocess.run(command, capture_output=True, check=True).stdout
    return np.frombuffer(decoded, np.uint8).reshape(-1, height, width, 3)


def test_video_has_the_frames_size_and_motion_asked_for(video):
    path, recorded = video
    frames = read_frames(path, 320, 240)
    assert frames.shape == (32, 240, 320, 3) and recorded["frames"] == 32
    assert recorded["distance"] > 0.3  # 4 s of the walk gait: 5 actions, one push
    changes = np.abs(np.diff(frames.astype(int), axis=0)).mean(axis=(1, 2, 3))
    assert changes.min() > 0.05  # every frame differs from the last: the legs move


def is_leg_red(frame):
    r, g, b = (frame[..., i].astype(int) for i in range(3))
    return (r > 150) & (g < 120) & (b < 120)


def is_leg_blue(frame):
    r, b = frame[..., 0].astype(int), frame[..., 2].astype(int)
    return (b > 150) & (r < 120)


def test_robot_stays_in_view_of_the_tracking_camera(video):
    frames = read_frames(video[0], 320, 240)
    for frame in frames[::5]:
        legs = is_leg_red(frame) | is_leg_blue(frame)  # the near leg may hide the far one
        assert legs.sum() > 100
        columns = np.nonzero(legs.any(axis=0))[0]
        assert 0.2 * frame.shape[1] < columns.mean() < 0.8 * frame.shape[1]


def test_gif_output(tmp_path):
    path = tmp_path / "walk.gif"
    render.record_walk(WALK_POLICY, path, seconds=0.5, width=160, height=120, fps=10)
    frames = read_frames(path, 160, 120)
    assert frames.shape[:3] == (5, 120, 160)


def test_lean_renderer_draws_the_robot():
    walker = sim.WalkerSim(1)
    with render.renderer(walker.model, 320, 240) as screen:
        screen.update_scene(walker.data, camera="side")
        image = screen.render()
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    assert is_leg_red(image).sum() > 50 and is_leg_blue(image).sum() > 50


def test_bad_video_requests_are_clear_errors(tmp_path):
    with pytest.raises(InvalidArgumentError, match=r"\.mp4 or \.gif"):
        render.record_walk(WALK_POLICY, tmp_path / "walk.avi", seconds=1)
    with pytest.raises(InvalidArgumentError, match="unknown camera 'top'"):
        render.record_walk(WALK_POLICY, tmp_path / "walk.mp4", seconds=1, camera="top")
    with pytest.raises(InvalidArgumentError, match="width"):
        render.record_walk(WALK_POLICY, tmp_path / "walk.mp4", seconds=1, width=0)
    with pytest.raises(InvalidFileError, match="does not exist"):
        render.record_walk(WALK_POLICY, tmp_path / "no" / "walk.mp4", seconds=1)
    assert list(tmp_path.iterdir()) == []  # nothing half-written


def test_failed_video_leaves_no_partial_file(tmp_path, monkeypatch):
    def broken_go(self, a):
        raise KeyboardInterrupt

    path = tmp_path / "walk.mp4"
    monkeypatch.setattr(sim.WalkerSim, "go", broken_go)
    with pytest.raises(KeyboardInterrupt):
        render.record_walk(WALK_POLICY, path, seconds=1, width=160, height=120)
    assert list(tmp_path.iterdir()) == []


def test_no_gl_backend_is_one_clear_line(tmp_path):
    env = dict(os.environ, MUJOCO_GL="glfw", DISPLAY="")
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "mjwalker",
            "video",
            "--seconds",
            "0.2",
            "--out",
            str(tmp_path / "x.mp4"),
        ],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert result.returncode == 2
    assert (
        result.stderr.count("\n") == 1
        and "libegl1" in result.stderr
        and "MUJOCO_GL" in result.stderr
    )
    assert list(tmp_path.iterdir()) == []


def test_frames_are_captioned_with_state_and_distance(tmp_path):
    corners = {}
    for caption in (True, False):
        path = tmp_path / f"{caption}.mp4"
        render.record_walk(
            WALK_POLICY, path, seconds=0.2, width=320, height=240, fps=10, caption=caption
        )
        corners[caption] = read_frames(path, 320, 240)[:, :16, :160].max(axis=(1, 2, 3))
    assert (corners[True] > 180).all() and (corners[False] < 100).all()  # light text on black


def test_importing_mjwalker_picks_egl_on_a_headless_machine_without_loading_mujoco():
    env = {
        k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")
    }
    probe = "import os, sys, mjwalker; print(os.environ['MUJOCO_GL'], 'mujoco' in sys.modules)"
    result = subprocess.run(
        [sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True
    )
    assert result.stdout.split() == ["egl", "False"]
    env["MUJOCO_GL"] = "osmesa"
    result = subprocess.run(
        [sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True
    )
    assert result.stdout.split()[0] == "osmesa"  # the user's choice stands


def test_learning_schedule_shows_the_first_actions_then_every_kth_with_k_growing():
    assert render.learning_schedule(40, 4) == [0, 1, 2, 3, 5, 7, 9, 11, 15, 19, 23, 27, 35]
    assert render.learning_schedule(3, 8) == [0, 1, 2]


def test_the_learning_time_lapse_has_the_frames_it_reports_and_its_overlay_changes(tmp_path):

    path = tmp_path / "learning.mp4"
    q = QSettings(steps=40, eta=0.3, epsilon=0.1, epsilon_final=0.0, q0=1.0)
    recorded = render.record_learning(
        path, q_settings=q, seed=0, first=2, walk_seconds=1.6, width=160, height=120, fps=10
    )
    frames = read_frames(path, 160, 120)
    assert len(frames) == recorded["frames"] > 0
    assert recorded["steps"] == 40 and recorded["shown"] == len(render.learning_schedule(40, 2))
    assert recorded["gait"].endswith(")")
    corner = frames[:, :40, :110].astype(int)  # the overlay's first lines: count, epsilon
    assert np.abs(corner[2] - corner[len(frames) // 2]).mean() > 1
