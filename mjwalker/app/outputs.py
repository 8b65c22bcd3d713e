"""What a command shows as it works and when it is done: its report, or JSON with ``--json``
(:func:`emit`); its figure in ``--plot``'s PNG; a progress bar on stderr."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from typing import Any

from mjwalker.core import figures


def emit(args: argparse.Namespace, payload: dict[str, Any], report: Callable[[], str]) -> None:
    """Print ``payload`` as JSON with ``--json``, else ``report()``."""
    print(json.dumps(_finite(payload), indent=2, allow_nan=False) if args.json else report())


def _finite(value: Any) -> Any:
    """``value`` with NaN and infinities as None: JSON has no such numbers (a walk without a push
    has no distance per push, one without forward motion no cost of transport), so null."""
    if isinstance(value, dict):
        return {key: _finite(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(item) for item in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def check_plot(args: argparse.Namespace) -> None:
    """Refuse a bad --plot name before the work starts."""
    if args.plot:
        figures.check_png(args.plot)


def plot(args: argparse.Namespace, draw: Callable[[], Any]) -> None:
    """Write ``draw()``'s figure to ``--plot``, when given."""
    if args.plot:
        figures.save(draw(), args.plot)


def progress(total: int, description: str, enabled: bool) -> Any:
    """A progress bar of ``total`` steps on stderr (none unless ``enabled``)."""
    from tqdm import tqdm

    # disable=None: tqdm draws only on a terminal, so pipes and CI logs stay clean.
    return tqdm(
        total=total,
        desc=description,
        unit="step",
        disable=None if enabled else True,
        file=sys.stderr,
        leave=False,
    )
