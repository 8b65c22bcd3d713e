"""Offscreen rendering and video of the MuJoCo walker.

Rendering needs an OpenGL backend chosen before ``mujoco`` is first imported. Without a display,
``import mjwalker`` (and so the CLI) picks ``MUJOCO_GL=egl``, Mesa's EGL, unless you set another.
The lean settings skip what costs most on a CPU renderer (shadows, reflections, multisampling,
skybox, fog, haze) and keep the picture clear.
"""

from __future__ import annotations

import os
import threading
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from mjwalker.clients import live, video
from mjwalker.core import validate
from mjwalker.core.errors import InvalidArgumentError, RenderError
from mjwalker.core.files import output_path
from mjwalker.lab import solvers
from mjwalker.lab.settings import GAMMA, SIM_Q_SETTINGS, WALK_START, SimSettings, VideoSettings

VIDEO = VideoSettings()  # the defaults of a video
GL_HELP = (
    "install Debian's libegl1 and libgl1-mesa-dri and set MUJOCO_GL=egl "
    "(or MUJOCO_GL=osmesa with libosmesa6) before mujoco is first imported"
)


def use_egl_by_default() -> None:
    """Choose Mesa's EGL for offscreen rendering when there is no display and the user chose no
    backend. Effective only before ``mujoco`` is first imported."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ.setdefault("MUJOCO_GL", "egl")


def renderer(model, width: int = VIDEO.width, height: int = VIDEO.height, *, lean: bool = True):
    """A ``mujoco.Renderer``; ``lean`` turns off the effects that cost most on a CPU."""
    import mujoco

    width, height = validate.positive_int(width, "width"), validate.positive_int(height, "height")
    if lean:
        model.vis.quality.offsamples = 0  # multisampling is fixed when the GL context is made
    if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
        raise InvalidArgumentError(
            f"{width}x{height} is larger than the model's offscreen buffer "
            f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}: pick a smaller size"
        )
    try:
        with warnings.catch_warnings():  # GLFW warns on its way to failing without a display
            warnings.simplefilter("ignore")
            made = mujoco.Renderer(model, height, width)
    except Exception as error:  # each GL backend fails in its own way
        backend = os.environ.get("MUJOCO_GL", "(unset)")
        raise RenderError(
            f"cannot create an OpenGL context with MUJOCO_GL={backend} ({type(error).__name__}): "
            + GL_HELP
        ) from None
    if lean:
        flags = mujoco.mjtRndFlag
        for flag in (
            flags.mjRND_SHADOW,
            flags.mjRND_REFLECTION,
            flags.mjRND_SKYBOX,
            flags.mjRND_FOG,
            flags.mjRND_HAZE,
        ):
            made.scene.flags[flag] = False
    return made


def captioned(frame: np.ndarray, text: str, *, backdrop: bool = False) -> np.ndarray:
    """``frame`` with ``text`` written in its top-left corner (``backdrop``: on a dark box, for
    text of several lines)."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    if backdrop:  # darkened, not hidden: the robot may be behind the text
        left, top, right, bottom = draw.multiline_textbbox((8, 6), text)
        box = (max(left - 4, 0), max(top - 3, 0), right + 4, bottom + 3)
        image.paste(Image.eval(image.crop(box), lambda value: value * 2 // 5), box)
    draw.multiline_text((8, 6), text, fill=(235, 235, 235))
    return np.asarray(image)


def check_camera(model, camera: str | int) -> str | int:
    import mujoco

    if isinstance(camera, str) and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
        names = [model.camera(i).name for i in range(model.ncam)]
        raise InvalidArgumentError(f"unknown camera {camera!r}: use one of {', '.join(names)}")
    return camera


def record_walk(
    policy: Sequence[int],
    path: str | Path,
    *,
    seconds: float = VIDEO.seconds,
    width: int = VIDEO.width,
    height: int = VIDEO.height,
    fps: int = VIDEO.fps,
    camera: str = VIDEO.camera,
    start: int = WALK_START,
    caption: bool = True,
    settings: SimSettings | None = None,
    on_frame: Callable[[], None] | None = None,
    seed: int | None = None,
) -> dict:
    """Walk ``policy`` in the sim for ``seconds`` of sim time and write it as MP4 (or GIF).

    Each frame is captioned with the abstract state, the distance walked and the sim time, unless
    ``caption`` is false; ``settings`` are the sim's (:class:`mjwalker.lab.settings.SimSettings`)
    and ``seed`` seeds its reading noise. The file appears only when complete: an error or Ctrl-C
    leaves no partial video. Sizes and counts are checked before any work starts
    (:func:`mjwalker.clients.video.video_plan`); MP4 sizes are rounded up to even numbers (yuv420p
    needs them), and the result says what was written.
    Returns what was recorded: ``frames``, ``fps``, ``width``, ``height``, ``distance`` (m),
    ``steps`` (actions), ``path``.
    """
    from mjwalker.physics.sim import WalkerSim

    plan = video.video_plan(path, seconds=seconds, width=width, height=height, fps=fps)
    policy = validate.policy(policy)
    path, width, height, fps = plan["path"], plan["width"], plan["height"], plan["fps"]
    walker = WalkerSim(start, settings=settings, seed=seed)
    check_camera(walker.model, camera)
    with renderer(walker.model, width, height) as screen, output_path(path) as temporary:
        writer = video.writer_for(path, temporary, width, height, fps)
        snapshot = _Snapshots(screen, walker, camera)
        film = _WalkFilm(walker, snapshot, writer, plan["frames"], caption, on_frame)
        with writer:
            steps = film.walk(policy, fps)
    return {
        **video.written(path, film.frames, fps, width, height),
        "distance": walker.body.x_position() - film.x0,
        "steps": steps,
    }


class _WalkFilm:
    """The frames of a walk, ``wanted`` of them, each captioned (unless ``caption`` is false)
    with the abstract state, the distance walked and the sim time."""

    def __init__(self, walker, snapshot, writer, wanted: int, caption: bool, on_frame):
        self.walker, self.snapshot, self.writer = walker, snapshot, writer
        self.wanted, self.caption, self.on_frame = wanted, caption, on_frame
        self.frames = 0
        self.x0, self.t0 = walker.body.x_position(), walker.data.time

    def grab(self) -> None:
        if self.frames < self.wanted:
            frame = self.snapshot()
            if self.caption:
                frame = captioned(frame, _walk_caption(self.walker, self.x0, self.t0))
            self.writer.append_data(frame)
            self.frames += 1
            if self.on_frame is not None:
                self.on_frame()

    def walk(self, policy, fps: int) -> int:
        """Walk ``policy``, filmed at ``fps``, until every frame wanted is taken; the actions."""
        walker, steps = self.walker, 0
        walker.watch(self.grab, 1.0 / fps)
        while self.frames < self.wanted:
            walker.go(int(policy[walker.state]))
            steps += 1
        walker.watch(None)
        return steps


def _walk_caption(walker, x0: float, t0: float) -> str:
    """The abstract state, the distance walked and the sim time, for a frame of a walk."""
    return (
        f"state {walker.state:>2}   "
        f"x {walker.body.x_position() - x0:5.2f} m   "
        f"t {walker.data.time - t0:5.2f} s"
    )


FLOOR_PERIOD = 10.0  # m: a whole number of the floor's checker squares (0.5 m each)
FLOOR_MARGIN = 1.5  # m kept between the robot and the end of the floor as drawn


class _Snapshots:
    """Frames of a walker from ``camera``. The floor is drawn finite (``models/scene.xml``),
    physics' is not: a robot that has walked off the drawn floor is drawn FLOOR_PERIOD metres
    at a time further back on it (a copy of its state, moved; the sim is untouched), where the
    floor looks the same."""

    def __init__(self, screen, walker, camera: str | int):
        import mujoco

        self.screen, self.walker, self.camera = screen, walker, camera
        floor = walker.model.geom("floor")
        self._low = floor.pos[0] - floor.size[0] + FLOOR_MARGIN
        self._high = floor.pos[0] + floor.size[0] - FLOOR_MARGIN
        self._moved = mujoco.MjData(walker.model)

    def __call__(self) -> np.ndarray:
        import mujoco

        walker, data = self.walker, self.walker.data
        x = walker.body.x_position()
        if not self._low <= x <= self._high:
            moved, model = self._moved, walker.model
            moved.qpos[:] = data.qpos
            moved.qpos[walker.body.rootx] -= FLOOR_PERIOD * np.floor((x - self._low) / FLOOR_PERIOD)
            mujoco.mj_kinematics(model, moved)
            mujoco.mj_comPos(model, moved)  # the tracking camera follows the centre of mass
            mujoco.mj_camlight(model, moved)
            data = moved
        self.screen.update_scene(data, camera=self.camera)
        return self.screen.render()


FIRST_SHOWN = 8  # actions a time-lapse shows in each stretch: one after another, then sampled
FINAL_WALK = 6.4  # s of sim time the learnt gait walks at the end of a time-lapse (8 actions)


def learning_schedule(steps: int, first: int = FIRST_SHOWN) -> list[int]:
    """The actions (counted from 0) a time-lapse of ``steps`` shows: ``first`` one after
    another, then ``first`` of every 2nd action, then of every 4th, ..., until ``steps``."""
    steps, first = validate.steps(steps), validate.positive_int(first, "first")
    shown, stride = [], 1
    while not shown or shown[-1] + stride < steps:
        shown.extend(range(shown[-1] + stride if shown else 0, steps, stride)[:first])
        stride *= 2
    return shown


def _ordinal(n: int) -> str:
    return {1: "every", 2: "every 2nd", 3: "every 3rd"}.get(n, f"every {n}th")


def record_learning(
    path: str | Path,
    *,
    q_settings=None,
    gamma: float = GAMMA,
    seed: int | None = None,
    start: int = 0,
    settings: SimSettings | None = None,
    first: int = FIRST_SHOWN,
    walk_seconds: float = FINAL_WALK,
    width: int = VIDEO.width,
    height: int = VIDEO.height,
    fps: int = VIDEO.fps,
    camera: str = VIDEO.camera,
    on_action: Callable[[], None] | None = None,
) -> dict:
    """A time-lapse of Q-learning in the sim, as ``mjwalker learn --env sim`` learns
    (``q_settings``, default ``mjwalker.SIM_Q_SETTINGS``; ``gamma``, ``seed``, ``start``
    and the sim's ``settings``: the same run, the same Q table), written as MP4 (or GIF).

    The actions of :func:`learning_schedule` are shown at 1x, the others learnt without drawing;
    then the learnt greedy gait walks ``walk_seconds`` at 1x. Each frame carries the overlay of
    ``mjwalker view --learn`` (:func:`mjwalker.clients.live.overlay_lines`). Checked and written as
    :func:`record_walk` writes. Returns ``path``, ``frames``, ``fps``, ``width``, ``height``,
    ``steps`` (actions learnt), ``shown`` (actions shown while learning), ``gait`` (the learnt one,
    named) and ``distance`` (m, walked at the end); ``on_action()`` is called after each action
    learnt.
    """
    from mjwalker.physics.sim import WalkerSim

    q = SIM_Q_SETTINGS if q_settings is None else q_settings
    schedule = learning_schedule(q.steps, first)
    walk_seconds = validate.duration(walk_seconds, "walk_seconds", validate.MAX_SECONDS)
    seconds = len(schedule) * SimSettings.of(settings).action_time + walk_seconds
    plan = video.video_plan(path, seconds=seconds, width=width, height=height, fps=fps)
    path, width, height, fps = plan["path"], plan["width"], plan["height"], plan["fps"]
    walker = WalkerSim(start, settings=settings, seed=seed)
    learner = live.LiveLearner(walker, gamma=gamma, seed=seed, **live.learner_options(q))
    check_camera(walker.model, camera)
    with renderer(walker.model, width, height) as screen, output_path(path) as temporary:
        writer = video.writer_for(path, temporary, width, height, fps)
        snapshot = _Snapshots(screen, walker, camera)
        lapse = _TimeLapse(learner, _strides(schedule), writer, snapshot)
        with writer:
            lapse.learn(q.steps, fps, on_action)
            lapse.walk_learnt_gait(walk_seconds, fps)
    return {
        **video.written(path, lapse.frames, fps, width, height),
        "steps": learner.steps,
        "shown": len(schedule),
        "gait": live.describe_gait(lapse.walking),
        "distance": walker.body.x_position() - lapse.x0,
    }


def _strides(schedule: list[int]) -> dict[int, int]:
    """Each action a time-lapse shows: how many actions apart the shown ones are there."""
    return {
        action: action - before for before, action in zip([-1, *schedule], schedule, strict=False)
    }


class _TimeLapse:
    """The frames of a time-lapse: while learning, the overlay of ``view --learn``; then the
    learnt gait walking, captioned with its name and the distance it walked."""

    def __init__(self, learner: live.LiveLearner, strides: dict[int, int], writer, snapshot):
        self.learner, self.walker = learner, learner.env
        self.strides, self.writer, self.snapshot = strides, writer, snapshot
        self.frames, self.x0 = 0, 0.0
        self.walking: solvers.Gait | None = None  # the learnt gait, once it walks

    def caption(self) -> str:
        learner, walker = self.learner, self.walker
        if self.walking is None:
            every = _ordinal(self.strides[learner.steps])
            lines = [f"Q-learning in the sim, {every} action shown at 1x"]
            lines += [f"{label}: {value}" for label, value in live.overlay_lines(learner)]
        else:
            lines = [
                f"the learnt greedy gait, walking at 1x (after {learner.steps} actions)",
                live.describe_gait(self.walking),
                f"state {walker.state}, walked {walker.body.x_position() - self.x0:+.2f} m",
            ]
        return "\n".join(lines)

    def grab(self) -> None:
        self.writer.append_data(captioned(self.snapshot(), self.caption(), backdrop=True))
        self.frames += 1

    def learn(self, steps: int, fps: int, on_action: Callable[[], None] | None) -> None:
        """Learn ``steps`` actions, those that :attr:`strides` shows filmed at ``fps``;
        ``on_action()`` after each."""
        for action in range(steps):
            self.walker.watch(self.grab if action in self.strides else None, 1.0 / fps)
            self.learner.step()
            if on_action is not None:
                on_action()

    def walk_learnt_gait(self, seconds: float, fps: int) -> None:
        """The greedy policy of what was learnt, walked ``seconds`` of sim time, filmed."""
        walker, policy = self.walker, self.learner.greedy_policy()
        self.walking = self.learner.gait()
        self.x0, until = walker.body.x_position(), walker.data.time + seconds
        walker.watch(self.grab, 1.0 / fps)
        while walker.data.time < until - 1e-9:
            walker.go(int(policy[walker.state]))
        walker.watch(None)


class ThreadRenderer:
    """Offscreen frames of a model's data, for an environment's ``render()``.

    An OpenGL context is current in one thread at a time, so the ``mujoco.Renderer`` is made on
    the first ``render()`` inside a thread of its own, which does all the GL work: any thread may
    call ``render()``. Nothing GL-related is made before then, so an environment built in one
    process (Gymnasium's vector envs build one in the parent) and used in a forked or spawned one
    never carries a GL context over. Pickling and copying drop the renderer, and a copy makes
    its own on its first frame; so does a forked child, whose copy of the parent's context
    cannot be used.
    """

    def __init__(self, model, width: int, height: int, camera: str | int = VIDEO.camera):
        self.model, self.width, self.height = model, width, height
        self.camera = check_camera(model, camera)
        self.__setstate__({})

    def render(self, data) -> np.ndarray:
        """An ``(height, width, 3)`` uint8 frame of ``data`` from the camera."""
        return self._thread().submit(self._render, data).result()

    def _thread(self):
        """The GL thread, started on first use (one, even when threads race to the first
        frame), and again in a forked child, where the parent's is not running."""
        with self._starting:
            if self._pid != os.getpid():
                self._gl_thread = self._renderer = None
                self._pid = os.getpid()
            if self._gl_thread is None:
                from concurrent.futures import ThreadPoolExecutor

                self._gl_thread = ThreadPoolExecutor(1, thread_name_prefix="mjwalker-gl")
            return self._gl_thread

    def _render(self, data) -> np.ndarray:
        if self._renderer is None:
            self._renderer = renderer(self.model, self.width, self.height)
        self._renderer.update_scene(data, camera=self.camera)
        return self._renderer.render()

    def close(self) -> None:
        if self._gl_thread is not None and self._pid == os.getpid():
            if self._renderer is not None:
                self._gl_thread.submit(self._renderer.close).result()
            self._gl_thread.shutdown()
        self._gl_thread = self._renderer = None

    def __getstate__(self) -> dict:
        return {
            name: value
            for name, value in self.__dict__.items()
            if name in ("model", "width", "height", "camera")
        }

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._gl_thread = self._renderer = None
        self._starting = threading.Lock()
        self._pid = os.getpid()
