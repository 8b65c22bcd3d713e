"""Video files: what a video of given settings will be (:func:`video_plan`, checked before any
work) and its writers, H.264 MP4 through ffmpeg or GIF through Pillow, chosen by name."""

from __future__ import annotations

import contextlib
import io
import subprocess
from pathlib import Path

import numpy as np

from mjwalker.core import signals, validate
from mjwalker.core.errors import InvalidArgumentError, RenderError
from mjwalker.core.files import check_output, is_stream

MAX_GIF_PIXELS = 600_000_000  # a GIF's frames wait in memory, a byte a pixel, until written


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


def written(path: Path, frames: int, fps: int, width: int, height: int) -> dict:
    """What a video says of itself once written."""
    return {"path": str(path), "frames": frames, "fps": fps, "width": width, "height": height}


def writer_for(path: Path, temporary: Path, width: int, height: int, fps: int):
    """The writer of ``path``'s video into ``temporary``: GIF by name, anything else MP4 (a
    device or FIFO, written directly, gets a fragmented one)."""
    if path.suffix.lower() == ".gif":
        return GifWriter(temporary, fps)
    return Mp4Writer(temporary, width, height, fps, seekable=temporary.is_file())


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
