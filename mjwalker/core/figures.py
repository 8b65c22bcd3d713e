"""matplotlib figures without a display, written as PNG atomically: the one way every picture of
mjwalker (policy grids, learning curves, cartoon strips, the fidelity map) is made and saved."""

from __future__ import annotations

from pathlib import Path

from mjwalker.core import files
from mjwalker.core.errors import InvalidArgumentError


def figure(width_in: float, height_in: float, dpi: int = 100):
    """A matplotlib ``Figure`` on the Agg canvas (no display, no pyplot state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    made = Figure(figsize=(width_in, height_in), dpi=dpi)
    FigureCanvasAgg(made)
    return made


def check_png(path: str | Path) -> Path:
    """``path`` as a PNG output (a .png name, or a device or FIFO), writable as far as can be
    told before drawing (:func:`mjwalker.core.files.check_output`)."""
    path = Path(path)
    if path.suffix.lower() != ".png" and not files.is_stream(path):
        raise InvalidArgumentError(f"{path}: plot names must end in .png")
    files.check_output(path)
    return path


def write_png(made, path: str | Path, dpi: float | None = None) -> Path:
    """Write the figure to ``path`` as PNG; the file appears only when complete, and a device or
    FIFO is written directly (:func:`mjwalker.core.files.output_path`)."""
    with files.output_path(path) as temporary:
        made.savefig(temporary, format="png", dpi=dpi)
    return Path(path)


def save(made, path: str | Path) -> Path:
    """:func:`write_png` to a checked PNG name (:func:`check_png`)."""
    return write_png(made, check_png(path))
