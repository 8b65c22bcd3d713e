"""``mjwalker sweep SPEC.toml`` runs a spec's runs into SQLite, and ``mjwalker sweep report DB``
tables them.

The sweep skips the runs the database already holds, runs the rest on the chosen backend
(:mod:`mjwalker.app.cluster`) and commits each result as it arrives, with a progress line on
stderr: runs done out of the total, and the time left.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import statistics
import sys
import time
from pathlib import Path

from mjwalker.app import cluster, results, sweep
from mjwalker.core import figures as figure_files
from mjwalker.core import files
from mjwalker.core.errors import InvalidArgumentError


def cmd_sweep(args: argparse.Namespace) -> int:
    if args.target[0] == "report" and len(args.target) == 2:
        return _report(Path(args.target[1]), args)
    if len(args.target) != 1:
        raise InvalidArgumentError("give one spec (sweep SPEC.toml) or sweep report DB")
    spec = sweep.load_spec(args.target[0])
    db = Path(args.db) if args.db else spec.path.with_suffix(".db")
    done, total = run(spec, db, args.dask, args.threads)
    print(f"{done} of {total} runs in {db}; mjwalker sweep report {db} tables them")
    return 0


def run(spec: sweep.Spec, db: Path, dask: str | None = None, threads: int | None = None) -> tuple:
    """The spec's runs not yet in ``db``, each committed as it finishes; how many are done."""
    if dask:
        cluster.check_address(dask)
    if threads is not None and not 1 <= threads <= 1024:
        raise InvalidArgumentError(f"--threads must be 1 to 1024, not {threads}")
    keys = [sweep.run_key(run) for run in spec.runs]
    with (
        cluster.backend(dask, threads) as mapped,
        results.Results(db, spec.digest, spec.to_json()) as store,
    ):
        done = store.done()
        todo = [index for index, key in enumerate(keys) if key not in done]
        runs = [spec.runs[index] for index in todo]
        progress = Progress(len(keys), len(keys) - len(todo))
        for position, outcome in mapped(sweep.execute, runs, [keys[i] for i in todo]):
            run = runs[position]
            store.add(keys[todo[position]], run, sweep.run_seed(run), outcome)
            progress.step()
        return len(store.done()), len(keys)


class Progress:
    """``sweep: 12/77 runs, 3 min left`` on stderr, rewritten in place on a terminal."""

    def __init__(self, total: int, done: int):
        self.total, self.done, self.skipped = total, done, done
        self.started = time.monotonic()
        self._show()

    def step(self) -> None:
        self.done += 1
        self._show()

    def _show(self) -> None:
        ran = self.done - self.skipped
        left = self.total - self.done
        eta = f", {_duration((time.monotonic() - self.started) / ran * left)} left" if ran else ""
        line = f"sweep: {self.done}/{self.total} runs{eta}"
        terminal = sys.stderr.isatty()
        end = "\n" if not terminal or left == 0 else ""
        print(("\r" if terminal else "") + line, end=end, file=sys.stderr, flush=True)


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.0f} min"


def flat_rows(db: Path) -> list[dict]:
    """The database's runs, each its settings, seed and figures in one dict."""
    _, rows = results.read(db)
    return [{**row.settings, "seed": row.seed, **row.figures} for row in rows]


def _report(db: Path, args: argparse.Namespace) -> int:
    flat = flat_rows(db)
    if args.json:
        print(json.dumps(flat, indent=1))
    elif args.csv:
        print(to_csv(flat), end="")
    else:
        print("\n".join(table(flat)))
    if args.plot:
        files.check_output(args.plot)
        print(f"wrote {figure_files.save(plot(flat), args.plot)}", file=sys.stderr)
    return 0


def to_csv(flat: list[dict]) -> str:
    """The rows as CSV, their lists and tables as JSON."""
    columns = list(dict.fromkeys(name for row in flat for name in row))
    out = io.StringIO()
    writer = csv.DictWriter(out, columns)
    writer.writeheader()
    writer.writerows(
        {k: json.dumps(v) if isinstance(v, list | dict) else v for k, v in r.items()} for r in flat
    )
    return out.getvalue()


def grouped(flat: list[dict]) -> dict[tuple, list[dict]]:
    """The rows by their settings but the seed: the runs of one setting over its seeds."""
    varying = _varying(flat)
    groups: dict[tuple, list[dict]] = {}
    for row in flat:
        groups.setdefault(tuple(row.get(name) for name in varying), []).append(row)
    return groups


def _varying(flat: list[dict]) -> list[str]:
    settings = [name for name in sweep.RUN_KEYS if name != "seed"]
    return [name for name in settings if len({json.dumps(r.get(name)) for r in flat}) > 1]


def table(flat: list[dict]) -> list[str]:
    """A Markdown table: one line per setting, its figures the median over its seeds, and its
    most common gait with how many seeds learnt it."""
    if not flat:
        return ["no runs yet"]
    varying = _varying(flat)
    numbers = [
        n
        for n in (
            "speed",
            "speed_ratio",
            "cost_of_transport",
            "flight_fraction",
            "peak",
            "falls",
            "check_agree",
            "walk_agree",
            "pairs",
            "agree",
            "physics_falls",
            "statics_falls",
        )
        if any(n in r for r in flat)
    ]
    lines = ["| " + " | ".join([*varying, "runs", "gait", *numbers]) + " |"]
    lines.append("|" + "---|" * (len(varying) + 2 + len(numbers)))
    for setting, group in grouped(flat).items():
        gaits = [r.get("gait", "") for r in group]
        common = max(set(gaits), key=gaits.count)
        counted = f"{common} x{gaits.count(common)}" if common and len(group) > 1 else common
        cells = [*map(str, setting), str(len(group)), counted]
        for name in numbers:
            values = [r[name] for r in group if r.get(name) is not None]
            cells.append(f"{statistics.median(values):.3f}" if values else "")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def plot(flat: list[dict]):
    """Each learner's median speed and cost of transport against the grid's first numeric
    setting."""
    from matplotlib.figure import Figure

    numeric = [
        name
        for name in _varying(flat)
        if all(isinstance(r[name], int | float) for r in flat if r.get(name) is not None)
    ]
    if not numeric:
        raise InvalidArgumentError("--plot draws over a numeric setting, and this grid has none")
    x_name = numeric[0]
    flat = [r for r in flat if r.get(x_name) is not None]
    figure = Figure(figsize=(10, 3.4))
    speed_axes, cost_axes = figure.subplots(1, 2)
    for learner in sorted({r["learner"] for r in flat}):
        mine = [r for r in flat if r["learner"] == learner]
        xs = sorted({r[x_name] for r in mine})
        for axes, name in ((speed_axes, "speed"), (cost_axes, "cost_of_transport")):
            ys = [_median([r.get(name) for r in mine if r[x_name] == x]) for x in xs]
            axes.plot(range(len(xs)), ys, "s-", label=learner)
            axes.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
            axes.set(xlabel=x_name, ylabel=name.replace("_", " "))
    speed_axes.legend()
    figure.tight_layout()
    return figure


def _median(values: list) -> float:
    known = [v for v in values if v is not None]
    return statistics.median(known) if known else float("nan")
