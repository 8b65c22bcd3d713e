"""Write the hexapod's MJCF files, composed by :mod:`mjwalker.bodies.hexapod` with MjSpec.

    python scripts/make_hexapod.py          # writes models/hexapod.xml and models/hexapod_scene.xml
    python scripts/make_hexapod.py --check  # exit 1 if the committed files differ from the script's

The files are committed; ``tests/test_hexapod.py`` checks that they are what this script writes.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mjwalker.bodies import hexapod

MODELS = Path(__file__).resolve().parent.parent / "models"
FILES = {
    "hexapod.xml": lambda: hexapod.compose_robot().to_xml(),
    "hexapod_scene.xml": lambda: hexapod.compose_scene().to_xml(),
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    args = parser.parse_args(argv)
    stale = []
    for name, text in FILES.items():
        path = MODELS / name
        if args.check:
            if not path.is_file() or path.read_text() != text():
                stale.append(name)
        else:
            path.write_text(text())
            print(f"wrote {path}")
    if stale:
        print(f"stale: {', '.join(stale)}: run python scripts/make_hexapod.py", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
