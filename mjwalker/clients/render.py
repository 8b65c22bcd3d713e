"""Offscreen rendering and video of the MuJoCo walker.

Rendering needs an OpenGL backend chosen before ``mujoco`` is first imported. Without a display,
``import mjwalker`` (and so the CLI) picks ``MUJOCO_GL=egl``, Mesa's EGL, unless you set another.
The lean settings skip what costs most on a CPU renderer (shadows, reflections, multisampling,
skybox, fog, haze) and keep the picture clear.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import threading
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from mjwalker.clients import live
from mjwalker.core import signals, validate
from mjwalker.core.errors import InvalidArgumentError, RenderError
from mjwalker.core.files import check_output, is_stream, output_path
from mjwalker.lab import solvers
from mjwalker.lab.settings import GAMMA, SIM_Q_SETTINGS, WALK_START, SimSettings, VideoSettings

VIDEO = VideoSettings()  # the defaults of a video
MAX_GIF_PIXELS = 600_000_000  # a GIF's frames wait in memory, a byte a pixel, until written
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


def video_plan(path: str | Path, *, seconds: float, width: int, height: int, fps: int) -> dict:
    """What a video of these settings will be, checked against the limits before any work:
    ``path``, ``frames`` (at least 1, at most MAX_FRAMES), ``fps``, and the frame size as written
    (MP4: rounded up to even numbers, at most the model's offscreen buffer, 1280x720)."""

    path = Path(path)
    if path.suffix.lower() not in (".mp4", ".gif") and not is_stream(path):
        raise InvalidArgumentError(f"{path}: video names must end in .mp4 or .gif")
    seconds = validate.duration(seconds, "seconds", high=validate.MAX_SECONDS)
    fps = validate.integer(fps, "fps", 1, validate.MAX_FPS)
    width, height = validate.positive_int(width, "width"), validate.positive_int(height, "height")
    frames = round(seconds * fps)
    if frames < 1:
        raise InvalidArgumentError(
            f"{seconds:g} s at {fps} fps is no frame: film at least {0.5 / fps:.3g} s"
        )
    if frames > validate.MAX_FRAMES:
        raise InvalidArgumentError(
            f"{seconds:g} s at {fps} fps is {frames} frames, more than the limit of "
            f"{validate.MAX_FRAMES}: film fewer seconds or at a lower fps"
        )
    if path.suffix.lower() != ".gif":  # MP4: yuv420p wants even sizes
        width, height = width + width % 2, height + height % 2
    elif frames * width * height > MAX_GIF_PIXELS:
        raise InvalidArgumentError(
            f"{frames} frames of {width}x{height} is more than a GIF may hold in memory until it "
            f"is written ({MAX_GIF_PIXELS // 10**6} million pixels in all): film fewer seconds, "
            "a smaller size, or MP4"
        )
    if width > validate.MAX_WIDTH or height > validate.MAX_HEIGHT:
        raise InvalidArgumentError(
            f"{width}x{height} is larger than the offscreen buffer "
            f"{validate.MAX_WIDTH}x{validate.MAX_HEIGHT}: "
            "pick a smaller size"
        )
    check_output(path)
    return {"path": path, "frames": frames, "fps": fps, "width": width, "height": height}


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
    and ``seed`` seeds its reading noise. The
    file appears only when complete: an error or Ctrl-C leaves no partial video.
    Sizes and counts are checked before any work starts (:func:`video_plan`); MP4 sizes are
    rounded up to even numbers (yuv420p needs them), and the result says what was written.
    Returns what was recorded: ``frames``, ``fps``, ``width``, ``height``, ``distance`` (m),
    ``steps`` (actions), ``path``.
    """
    from mjwalker.physics.sim import WalkerSim

    plan = video_plan(path, seconds=seconds, width=width, height=height, fps=fps)
    policy = validate.policy(policy)
    path, width, height, fps = plan["path"], plan["width"], plan["height"], plan["fps"]
    frames_wanted = plan["frames"]
    walker = WalkerSim(start, settings=settings, seed=seed)
    check_camera(walker.model, camera)
    with renderer(walker.model, width, height) as screen, output_path(path) as temporary:
        writer = _writer(path, temporary, width, height, fps)
        snapshot = _Snapshots(screen, walker, camera)
        frames = 0

        def grab() -> None:
            nonlocal frames
            if frames < frames_wanted:
                frame = snapshot()
                if caption:
                    frame = captioned(frame, _walk_caption(walker, x0, t0))
                writer.append_data(frame)
                frames += 1
                if on_frame is not None:
                    on_frame()

        x0, t0, steps = walker.body.torso_x(), walker.data.time, 0
        with writer:
            walker.watch(grab, 1.0 / fps)
            while frames < frames_wanted:
                walker.go(int(policy[walker.state]))
                steps += 1
            walker.watch(None)
    return {
        **_written(path, frames, fps, width, height),
        "distance": walker.body.torso_x() - x0,
        "steps": steps,
    }


def _walk_caption(walker, x0: float, t0: float) -> str:
    """The abstract state, the distance walked and the sim time, for a frame of a walk."""
    return (
        f"state {walker.state:>2}   "
        f"x {walker.body.torso_x() - x0:5.2f} m   "
        f"t {walker.data.time - t0:5.2f} s"
    )


def _written(path: Path, frames: int, fps: int, width: int, height: int) -> dict:
    """What a video says of itself once written."""
    return {"path": str(path), "frames": frames, "fps": fps, "width": width, "height": height}


def _writer(path: Path, temporary: Path, width: int, height: int, fps: int):
    """The writer of ``path``'s video into ``temporary``: GIF by name, anything else MP4 (a
    device or FIFO, written directly, gets a fragmented one)."""
    if path.suffix.lower() == ".gif":
        return GifWriter(temporary, fps)
    return Mp4Writer(temporary, width, height, fps, seekable=temporary.is_file())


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
        x = walker.body.torso_x()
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
    strides = {  # shown action: how many actions apart the shown ones are there
        action: action - before for before, action in zip([-1, *schedule], schedule, strict=False)
    }
    walk_seconds = validate.duration(walk_seconds, "walk_seconds", validate.MAX_SECONDS)
    action_time = SimSettings.of(settings).action_time
    plan = video_plan(
        path,
        seconds=len(schedule) * action_time + walk_seconds,
        width=width,
        height=height,
        fps=fps,
    )
    path, width, height, fps = plan["path"], plan["width"], plan["height"], plan["fps"]
    walker = WalkerSim(start, settings=settings, seed=seed)
    learner = live.LiveLearner(walker, gamma=gamma, seed=seed, **live.learner_options(q))
    check_camera(walker.model, camera)
    with renderer(walker.model, width, height) as screen, output_path(path) as temporary:
        writer = _writer(path, temporary, width, height, fps)
        lapse = _TimeLapse(learner, strides, writer, _Snapshots(screen, walker, camera))
        with writer:
            for action in range(q.steps):
                walker.watch(lapse.grab if action in strides else None, 1.0 / fps)
                learner.step()
                if on_action is not None:
                    on_action()
            lapse.walk_learnt_gait(walk_seconds, fps)
    return {
        **_written(path, lapse.frames, fps, width, height),
        "steps": learner.steps,
        "shown": len(schedule),
        "gait": live.describe_gait(lapse.walking),
        "distance": walker.body.torso_x() - lapse.x0,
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
                f"state {walker.state}, walked {walker.body.torso_x() - self.x0:+.2f} m",
            ]
        return "\n".join(lines)

    def grab(self) -> None:
        self.writer.append_data(captioned(self.snapshot(), self.caption(), backdrop=True))
        self.frames += 1

    def walk_learnt_gait(self, seconds: float, fps: int) -> None:
        """The greedy policy of what was learnt, walked ``seconds`` of sim time, filmed."""
        walker, policy = self.walker, self.learner.greedy_policy()
        self.walking = self.learner.gait()
        self.x0, until = walker.body.torso_x(), walker.data.time + seconds
        walker.watch(self.grab, 1.0 / fps)
        while walker.data.time < until - 1e-9:
            walker.go(int(policy[walker.state]))
        walker.watch(None)


class GifWriter:
    """GIF through Pillow: frames wait palette-quantized (a byte a pixel) and are written at the
    end, once; an error while writing is raised once, and nothing retries it later."""

    def __init__(self, path: Path, fps: int):
        self._path, self._duration = path, 1000 / fps
        self._frames: list = []

    def append_data(self, frame: np.ndarray) -> None:
        from PIL import Image

        image = Image.fromarray(np.ascontiguousarray(frame, dtype=np.uint8))
        self._frames.append(image.convert("P", palette=Image.Palette.ADAPTIVE))

    def __enter__(self) -> GifWriter:
        return self

    def __exit__(self, error_type, error, traceback) -> None:
        frames, self._frames = self._frames, []
        if error_type is None and frames:
            encoded = io.BytesIO()  # Pillow seeks while it writes; a FIFO cannot
            frames[0].save(
                encoded,
                format="GIF",
                save_all=True,
                append_images=frames[1:],
                duration=self._duration,
                loop=0,
            )
            with open(self._path, "wb") as handle:
                handle.write(encoded.getbuffer())


class Mp4Writer:
    """H.264 MP4 through the ffmpeg that imageio-ffmpeg ships, fed raw RGB frames on a pipe.

    ``seekable=False`` (a FIFO or a device) writes a fragmented MP4, which needs no seeking back.
    Sizes must be even (yuv420p)."""

    def __init__(self, path: Path, width: int, height: int, fps: int, *, seekable: bool = True):
        import imageio_ffmpeg

        command = [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-s",
            f"{width}x{height}",
            "-r",
            str(fps),
            "-i",
            "-",
            "-an",
            "-c:v",
            "libx264",
            "-pix_fmt",
            "yuv420p",
            "-crf",
            "23",
            *([] if seekable else ["-movflags", "frag_keyframe+empty_moov"]),
            "-f",
            "mp4",
            str(path),
        ]
        self._command = command
        self._process: subprocess.Popen | None = None

    def append_data(self, frame: np.ndarray) -> None:
        try:
            self._process.stdin.write(np.ascontiguousarray(frame, dtype=np.uint8).tobytes())
        except BrokenPipeError:  # ffmpeg stopped: say why
            self._process.wait()
            raise RenderError(f"ffmpeg could not write the video: {self._message()}") from None

    def _message(self) -> str:
        lines = self._process.stderr.read().decode(errors="replace").strip().splitlines()
        return lines[-1] if lines else f"exit code {self._process.returncode}"

    def __enter__(self) -> Mp4Writer:
        """Start ffmpeg. No signal may come between its start and this writer owning it: a
        running ffmpeg nobody stops could write its file after the file was cleaned away."""
        try:
            with signals.deferred():
                self._process = subprocess.Popen(
                    self._command,
                    stdin=subprocess.PIPE,
                    stderr=subprocess.PIPE,
                    start_new_session=True,  # a terminal's Ctrl-C reaches mjwalker, which stops it
                )
        except BaseException:
            self._stop()
            raise
        return self

    def _stop(self) -> None:
        if self._process is not None:
            self._process.kill()
            self._process.wait()

    def __exit__(self, error_type, error, traceback) -> None:
        if error_type is not None:
            self._stop()
        try:
            with contextlib.suppress(BrokenPipeError):
                self._process.stdin.close()
            self._process.wait()  # ffmpeg writes the end of the file
        except BaseException:  # a signal while waiting: stop ffmpeg before its file is removed
            self._stop()
            raise
        message = "" if error_type is not None else self._message()
        self._process.stderr.close()
        if error_type is None and self._process.returncode:
            raise RenderError(f"ffmpeg could not write the video: {message}")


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
