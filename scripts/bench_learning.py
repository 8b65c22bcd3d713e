"""Learning in physics, measured: Q-learning and model identification against the sim.

Every gait is measured by walking it continuously in the sim (80 actions from state 1) and
compared with the table's "walk" gait walked the same way, in the same run. Prints each figure with
its target and writes them to --json (default: bench_learning.json).

    python scripts/bench_learning.py [--seeds 10] [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import time

from mjwalker import files, identify, solvers, table, trials
from mjwalker.cli import SIM_DEFAULTS
from mjwalker.sim import WalkerSim


def speed_and_falls(policy) -> tuple[float, int]:
    walked = trials.measure_gait(policy)
    return walked.speed, walked.falls


def q_learning_runs(seeds: int, steps: int, gamma: float) -> list[dict]:
    runs = []
    for seed in range(seeds):
        started = time.perf_counter()
        options = {k: v for k, v in SIM_DEFAULTS.items() if k != "steps"}
        result = solvers.q_learning(WalkerSim(), steps, gamma=gamma, seed=seed, **options)
        wall = time.perf_counter() - started
        speed, falls = speed_and_falls(result.policy)
        runs.append(
            {
                "seed": seed,
                "speed": speed,
                "falls": falls,
                "wall_s": wall,
                "cycle": solvers.gait_cycle(result.policy, table.TRANS, 1).cycle,
            }
        )
    return runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--quick", action="store_true", help="2 seeds, 300 steps: a smoke test")
    parser.add_argument("--json", default="bench_learning.json")
    args = parser.parse_args()
    seeds, steps = (2, 300) if args.quick else (args.seeds, SIM_DEFAULTS["steps"])

    walk_policy = trials.table_walk_policy()
    reference, _ = speed_and_falls(walk_policy)
    report: dict = {"table_walk_speed": reference, "q_learning": {}, "model": {}}
    print(f"table 'walk' gait walked in the sim: {reference:.3f} m/s")

    for gamma in (0.9, 0.99):
        runs = q_learning_runs(seeds, steps, gamma)
        median = statistics.median(r["speed"] for r in runs) / reference
        report["q_learning"][str(gamma)] = {
            "runs": runs,
            "median_ratio": median,
            "transitions": steps,
        }
        print(
            f"Q-learning, gamma {gamma}: median of {seeds} seeds walks {median:.2f}x the table "
            f"gait (target >= 0.90), {steps} transitions, "
            f"{statistics.median(r['wall_s'] for r in runs):.2f} s each (target < 10 s), "
            f"{sum(r['falls'] for r in runs)} falls in their walks"
        )

    for gamma in (0.9, 0.99):
        started = time.perf_counter()
        model = identify.identify(WalkerSim(), gamma=gamma)
        wall = time.perf_counter() - started
        speed, falls = speed_and_falls(model.policy)
        from_rest = identify.identify(WalkerSim(), gamma=gamma, walk_budget=0)
        rest_speed, _ = speed_and_falls(from_rest.policy)
        report["model"][str(gamma)] = {
            "transitions": model.transitions,
            "wall_s": wall,
            "ratio": speed / reference,
            "falls": falls,
            "from_rest_ratio": rest_speed / reference,
            "cycle": solvers.gait_cycle(model.policy, table.TRANS, 1).cycle,
            "walking_corrections": model.differences()["walking_corrections"],
        }
        print(
            f"model identification, gamma {gamma}: {model.transitions} transitions "
            f"(target <= 128), {wall:.2f} s (target < 1 s), walks {speed / reference:.2f}x "
            f"(target >= 0.90), {falls} falls; from-rest probes alone: "
            f"{rest_speed / reference:.2f}x"
        )
    files.write_json(args.json, report)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
