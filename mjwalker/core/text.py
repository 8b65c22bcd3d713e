"""English for reports and messages."""

from __future__ import annotations

import re


def a_or_an(text: str) -> str:
    """``text`` after its indefinite article, for a ``text`` that starts with a number: "an
    8-step gait", "an 11-step gait", "an 18 ms step", "a 4-step gait", "a 0.8 ms step" ("an"
    before the numbers said with a vowel first: eight..., eleven, eighteen)."""
    whole = re.match(r"\d*", text).group()  # type: ignore[union-attr]
    return f"{'an' if whole.startswith('8') or whole in ('11', '18') else 'a'} {text}"
