"""A base for the objects that hold resources until ``close()``: used in a ``with`` block, they
close when it ends."""

from __future__ import annotations

from typing import TypeVar

C = TypeVar("C", bound="Closing")


class Closing:
    """A context manager that closes on exit: ``with Thing() as thing: ...`` calls
    ``thing.close()`` at the end of the block, however it ends. Subclasses define ``close``."""

    def close(self) -> None:
        """Let go of what the object holds; closing twice does nothing more."""

    def __enter__(self: C) -> C:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
