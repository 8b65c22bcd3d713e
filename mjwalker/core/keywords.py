"""Keyword arguments that one callable takes on another's behalf, so that the other's signature
stays their one definition."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any


def keywords_of(function: Callable[..., Any], options: dict[str, Any], *args: Any) -> dict:
    """``options`` as ``function``'s arguments after ``args``, by name, with its defaults for
    those not given (its ``**kwargs``, if any, under that name); one that it does not take is
    a TypeError, as calling it would raise."""
    bound = inspect.signature(function).bind(*args, **options)
    bound.apply_defaults()
    return dict(bound.arguments)
