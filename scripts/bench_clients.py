"""The environments in clients' hands, timed: async vector envs and the lab notebook.

For each multiprocessing start method, builds ``gym.make_vec("mjwalker/WalkerSim-v0", num_envs=2,
vectorization_mode="async", render_mode="rgb_array")``, resets it, steps it and renders it; then
executes notebooks/lab.ipynb top to bottom as the tests do. Prints each figure with its target and
writes them to --json (default: bench_clients.json).

    python scripts/bench_clients.py [--quick]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import mjwalker  # noqa: F401  (registers the ids; EGL on a machine without a display)
from mjwalker.core import files

NOTEBOOK = Path(__file__).resolve().parent.parent / "notebooks" / "lab.ipynb"
START_METHODS = ("fork", "spawn", "forkserver")
VECTOR_TARGET_S = 60.0
NOTEBOOK_TARGET_S = 180.0


def time_vector_env(start_method: str, steps: int) -> float:
    started = time.perf_counter()
    envs = gym.make_vec(
        "mjwalker/WalkerSim-v0",
        num_envs=2,
        vectorization_mode="async",
        render_mode="rgb_array",
        vector_kwargs={"context": start_method},
    )
    envs.reset(seed=0)
    for _ in range(steps):
        envs.step(np.array([1, 3]))
        frames = envs.render()
    envs.close()
    assert all(frame.shape == (480, 640, 3) for frame in frames)
    return time.perf_counter() - started


def time_notebook() -> float:
    import nbformat
    from nbclient import NotebookClient

    notebook = nbformat.read(NOTEBOOK, as_version=4)
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        NotebookClient(
            notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": folder}}
        ).execute()
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2 steps, no notebook: a smoke test")
    parser.add_argument("--json", default="bench_clients.json")
    args = parser.parse_args()
    steps = 2 if args.quick else 20
    report: dict = {"vector_env_s": {}, "vector_env_steps": steps}
    for method in START_METHODS:
        seconds = report["vector_env_s"][method] = time_vector_env(method, steps)
        print(
            f"async vector env, 2 envs, rgb_array 640x480, {method}: built, reset, {steps} steps "
            f"and renders in {seconds:.1f} s (target: under {VECTOR_TARGET_S:.0f} s)"
        )
    if not args.quick:
        seconds = report["notebook_s"] = time_notebook()
        print(
            f"notebooks/lab.ipynb executed top to bottom in {seconds:.1f} s "
            f"(target: under {NOTEBOOK_TARGET_S:.0f} s)"
        )
    files.write_json(args.json, report)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
