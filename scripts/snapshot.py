"""Every output mjwalker gives, recorded for a before/after compare of a change.

    python scripts/snapshot.py before.json               # record (about 2 minutes)
    python scripts/snapshot.py after.json
    python scripts/snapshot.py --compare before.json after.json [--renamed OLD=NEW ...]

It records the JSON of ``check``, ``walk``, ``learn`` (table, sim, model), ``solve`` and
``fidelity --variations 5``, the hexapod's ``check``, ``walk``, ``learn --method model`` and
``fidelity --variations 2``, seeded steps of ``WalkerSim-v0`` and of the dm_env environment,
``demo``'s report and the files it writes (by SHA-256), each with wall-clock times left out. The
compare goes key by key and names every key that differs, is missing or is new; a key renamed on
purpose is given as ``--renamed OLD=NEW`` (a dotted path's last part), and the compare then matches
it under its new name.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

TIMES = re.compile(r"\d+(\.\d+)? ?(s|ms)\b")  # wall-clock figures in reports
WALL_KEYS = {"wall_s", "seconds_wall", "elapsed_s"}
CLI = {
    "solve": ["solve", "--json"],
    "learn table": ["learn", "--seed", "3", "--json"],
    "learn sim q": ["learn", "--env", "sim", "--steps", "400", "--seed", "3", "--json"],
    "learn sim model": ["learn", "--env", "sim", "--method", "model", "--json"],
    "check": ["check", "--json"],
    "check varied": ["check", "--friction", "0.7", "--slope", "3", "--seed", "1", "--json"],
    "walk": ["walk", "--cycles", "5", "--json"],
    "walk noisy": ["walk", "--cycles", "3", "--joint-noise", "0.05", "--seed", "2", "--json"],
    "hexapod check": ["check", "--body", "hexapod", "--json"],
    "hexapod walk": ["walk", "--body", "hexapod", "--cycles", "3", "--json"],
    "hexapod learn model": [
        "learn",
        "--env",
        "sim",
        "--body",
        "hexapod",
        "--method",
        "model",
        "--json",
    ],
}


def without_wall_times(value):
    if isinstance(value, dict):
        return {k: without_wall_times(v) for k, v in value.items() if k not in WALL_KEYS}
    if isinstance(value, list):
        return [without_wall_times(v) for v in value]
    return value


def mjwalker(*argv: str, cwd: str | None = None) -> str:
    done = subprocess.run(
        [sys.executable, "-m", "mjwalker", *argv], capture_output=True, text=True, cwd=cwd
    )
    if done.returncode:
        raise SystemExit(f"mjwalker {' '.join(argv)} failed: {done.stderr.strip()}")
    return done.stdout


def plain(value):
    """JSON-able: numpy scalars and arrays as numbers and lists, anything else as its text."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return str(value)


def gymnasium_steps() -> dict:
    import gymnasium as gym

    import mjwalker  # noqa: F401  (registers the ids)

    record = {}
    for name, kwargs in {"default": {}, "randomised": {"randomise": True}}.items():
        env = gym.make("mjwalker/WalkerSim-v0", **kwargs)
        observation, info = env.reset(seed=5, options={"state": 1})
        steps = [plain({"observation": observation, "info": info})]
        for action in [1, 3, 0, 1, 0, 2, 3, 2, 0, 2]:
            observation, reward, terminated, truncated, info = env.step(action)
            steps.append(plain([observation, reward, terminated, truncated, info]))
            if terminated or truncated:
                observation, info = env.reset(seed=6)
        record[name] = steps
    return record


def dm_steps() -> list:
    import mjwalker.clients.dm

    env = mjwalker.clients.dm.load(seed=4)
    timestep = env.reset()
    steps = [plain(timestep._asdict())]
    for action in [1, 3, 0, 1, 0, 2, 3, 2, 0, 2]:
        timestep = env.step(action)
        steps.append(plain(timestep._asdict()))
        if timestep.last():
            timestep = env.reset()
    return steps


def demo() -> dict:
    with tempfile.TemporaryDirectory() as folder:
        report = mjwalker("demo", "--out-dir", "out", cwd=folder)
        written = {
            path.name: hashlib.sha256(path.read_bytes()).hexdigest()
            for path in sorted((Path(folder) / "out").iterdir())
        }
    return {"report": TIMES.sub("<time>", report).splitlines(), "files": written}


def fidelity(*options: str) -> dict:
    with tempfile.TemporaryDirectory() as folder:
        mjwalker("fidelity", *options, "--out-dir", folder, "--json")
        return json.loads((Path(folder) / "fidelity.json").read_text())


def record(path: Path) -> None:
    snapshot = {name: json.loads(mjwalker(*argv)) for name, argv in CLI.items()}
    snapshot["fidelity"] = fidelity("--variations", "5")
    snapshot["hexapod fidelity"] = fidelity("--body", "hexapod", "--variations", "2")
    snapshot["gymnasium"] = gymnasium_steps()
    snapshot["dm_env"] = dm_steps()
    snapshot["demo"] = demo()
    path.write_text(json.dumps(without_wall_times(snapshot), indent=1, sort_keys=True))
    print(f"wrote {path}")


def differences(before, after, renamed: dict[str, str], where: str = "") -> list[str]:
    if isinstance(before, dict) and isinstance(after, dict):
        found = []
        for key, value in before.items():
            new = renamed.get(key, key)
            if new not in after:
                found.append(f"missing: {where}{key}")
            else:
                found += differences(value, after[new], renamed, f"{where}{new}.")
        olds = {renamed.get(key, key) for key in before}
        found += [f"new: {where}{key}" for key in after if key not in olds]
        return found
    if isinstance(before, list) and isinstance(after, list) and len(before) == len(after):
        return [
            d
            for i, (b, a) in enumerate(zip(before, after, strict=True))
            for d in differences(b, a, renamed, f"{where}{i}.")
        ]
    return (
        [] if before == after else [f"differs: {where.rstrip('.')}: {before!r} -> {after!r}"[:300]]
    )


def compare(before: Path, after: Path, renamed: dict[str, str]) -> int:
    old, new = (json.loads(path.read_text()) for path in (before, after))
    found = differences(old, new, renamed)
    for line in found:
        print(line)
    leaves = len(re.findall(r'":', before.read_text()))
    print(
        f"{len(found)} differences in {leaves} keys ({len(renamed)} renamed: {renamed or 'none'})"
    )
    return 1 if found else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+", type=Path)
    parser.add_argument("--compare", action="store_true")
    parser.add_argument("--renamed", nargs="*", default=[], metavar="OLD=NEW")
    args = parser.parse_args()
    if not args.compare:
        record(args.paths[0])
        return 0
    renamed = dict(pair.split("=", 1) for pair in args.renamed)
    return compare(*args.paths[:2], renamed)


if __name__ == "__main__":
    sys.exit(main())
