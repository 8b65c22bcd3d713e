"""A sweep on the local backend against a Dask cluster on this machine, side by side.

    python scripts/bench_sweep.py [specs/energy.toml] [--workers 2] [--tasks 2000] [--json FILE]

Runs the spec twice into fresh databases, first on the local backend (threads) and then with
``--dask local:N`` (N worker processes on 127.0.0.1), checks that both give the same rows bit for
bit, and prints both wall times and their ratio (target: Dask within 10% of local). Then it
measures the scheduler's overhead per task (empty tasks through the same cluster) and projects
the sweep's time on 10 and 100 machines of this one's cores from a run's measured cost.
"""

from __future__ import annotations

import argparse
import os
import sqlite3
import statistics
import tempfile
import time
from pathlib import Path

from mjwalker.app import sweep, sweeping
from mjwalker.core import files


def timed_sweep(spec: sweep.Spec, db: Path, dask: str | None) -> float:
    started = time.perf_counter()
    sweeping.run(spec, db, dask=dask)
    return time.perf_counter() - started


def rows(db: Path) -> dict[str, str]:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as reader:
        return dict(reader.execute("SELECT key, figures FROM runs"))


def run_costs(db: Path) -> list[float]:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as reader:
        return [wall for (wall,) in reader.execute("SELECT wall_s FROM runs")]


def overhead_per_task(workers: int, tasks: int = 2000) -> float:
    """s of scheduling per task: empty tasks mapped through a LocalCluster of ``workers``."""
    from dask.distributed import Client, LocalCluster, wait

    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
    )
    with cluster, Client(cluster) as client:
        wait(client.map(abs, range(100)))  # warm
        started = time.perf_counter()
        wait(client.map(abs, range(100, 100 + tasks)))
        return (time.perf_counter() - started) / tasks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("spec", nargs="?", default="specs/energy.toml")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--json", default="bench_sweep.json")
    parser.add_argument("--tasks", type=int, default=2000, help="empty tasks timing the scheduler")
    args = parser.parse_args()
    spec = sweep.load_spec(args.spec)
    with tempfile.TemporaryDirectory(prefix="mjwalker-bench-sweep-") as folder:
        local_db, dask_db = Path(folder) / "local.db", Path(folder) / "dask.db"
        local_s = timed_sweep(spec, local_db, None)
        dask_s = timed_sweep(spec, dask_db, f"local:{args.workers}")
        identical = rows(local_db) == rows(dask_db)
        costs = run_costs(local_db)
    overhead = overhead_per_task(args.workers, args.tasks)
    cores, cost = args.workers, statistics.mean(costs)
    figures = {
        "spec": str(args.spec),
        "runs": len(spec.runs),
        "local_s": local_s,
        "dask_s": dask_s,
        "dask_over_local": dask_s / local_s,
        "rows_identical": identical,
        "run_cost_mean_s": cost,
        "run_cost_max_s": max(costs),
        "overhead_per_task_s": overhead,
    }
    print(
        f"{args.spec}: {len(spec.runs)} runs, local {local_s:.0f} s, Dask local:{cores} "
        f"{dask_s:.0f} s: {dask_s / local_s:.3f}x (target <= 1.10); rows identical: {identical}"
    )
    print(
        f"a run: {cost:.1f} s mean, {max(costs):.1f} s at most; the scheduler: "
        f"{overhead * 1e3:.2f} ms a task ({overhead / cost:.1e} of a run)"
    )
    for machines in (10, 100):
        slots = machines * cores
        waves = -(-len(spec.runs) // slots)  # a run is not split: whole waves of runs
        projected = max(len(spec.runs) * cost / slots, max(costs)) + len(spec.runs) * overhead
        figures[f"projected_s_{machines}_machines"] = projected
        print(
            f"on {machines} machines of {cores} cores: about {projected:.0f} s "
            f"({waves} wave(s) of runs; the longest run bounds it)"
        )
    files.write_json(args.json, figures)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
