"""Learning in physics, measured: Q-learning and model identification against the sim.

Every gait is measured by walking it continuously in the sim (80 actions from state 1) and
compared with the table's "walk" gait walked the same way, in the same run. The seeds' runs are the
bodies of one WalkerBatch (``learning.learn_seeds_in_sim``, on --threads threads: the figures do
not depend on it). Last, ``learn --bodies``: 8 bodies exploring into one table against 1, for the
same number of transitions and seeds: how well each learns per transition, and the wall-clock time
per transition. Prints each figure with its target and writes them to --json (default:
bench_learning.json).

    python scripts/bench_learning.py [--seeds 10] [--threads N] [--quick]
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import os
import statistics

from mjwalker.app import learning
from mjwalker.core import files
from mjwalker.lab import gaits
from mjwalker.lab.settings import SIM_Q_SETTINGS
from mjwalker.physics import trials


def q_learning_runs(
    seeds: int, steps: int, gamma: float, reference: trials.WalkReport, nthread: int
) -> list:
    settings = dataclasses.replace(SIM_Q_SETTINGS, steps=steps)
    runs = learning.learn_seeds_in_sim(
        range(seeds),
        gamma=gamma,
        q_settings=settings,
        nthread=nthread,
        reference=reference,
        evaluation_steps=reference.steps,
    )
    return [
        {
            "seed": learnt.seed,
            "speed": learnt.walked.speed,
            "falls": learnt.walked.falls,
            "wall_s": learnt.wall_s,
            "cycle": learnt.gait.cycle,
            "gait": gaits.story(learnt.gait),
            "cost_of_transport": learnt.walked.cost_of_transport,
        }
        for learnt in runs
    ]


def bodies_runs(
    seeds: int, steps: int, bodies: int, reference: trials.WalkReport, nthread: int
) -> dict:
    """``learn --bodies``: each seed's greedy gait after ``steps`` transitions in all (as a
    ratio to the table's walk gait), and the time learning took per transition."""
    settings = dataclasses.replace(SIM_Q_SETTINGS, steps=steps)
    runs = [
        learning.learn_in_sim(
            "q",
            q_settings=settings,
            seed=seed,
            bodies=bodies,
            nthread=nthread,
            reference=reference,
            evaluation_steps=reference.steps,
        )
        for seed in range(seeds)
    ]
    ratios = [learnt.speed_ratio for learnt in runs]
    return {
        "bodies": bodies,
        "steps": steps,
        "ratios": ratios,
        "median_ratio": statistics.median(ratios),
        "falls": sum(learnt.walked.falls for learnt in runs),
        "us_per_transition": 1e6 * sum(r.wall_s for r in runs) / sum(r.steps for r in runs),
    }


def bodies_comparison(seeds: int, steps: int, reference: trials.WalkReport, nthread: int) -> dict:
    one, many = (bodies_runs(seeds, steps, n, reference, nthread) for n in (1, 8))
    speed_up = one["us_per_transition"] / many["us_per_transition"]
    print(
        f"learn --bodies 8 vs 1, {steps} transitions, {seeds} seeds, {nthread} threads: "
        f"greedy gait {many['median_ratio']:.2f}x vs {one['median_ratio']:.2f}x the table gait "
        f"(median), {many['falls']} vs {one['falls']} falls; "
        f"{many['us_per_transition'] / 1e3:.2f} vs {one['us_per_transition'] / 1e3:.2f} ms per "
        f"transition: {speed_up:.2f}x faster ({os.cpu_count()} cores, shared machine)"
    )
    return {"one": one, "eight": many, "speed_up": speed_up}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument(
        "--quick",
        action="store_true",
        help="1 seed, 16 steps, gamma 0.9, 8-action walks: a smoke test",
    )
    parser.add_argument("--json", default="bench_learning.json")
    parser.add_argument(
        "--threads", type=int, default=os.cpu_count() or 1, help="threads stepping the bodies"
    )
    args = parser.parse_args()
    if args.threads < 1:
        parser.error(f"--threads must be at least 1, got {args.threads}")
    seeds, steps = (1, 16) if args.quick else (args.seeds, SIM_Q_SETTINGS.steps)
    gammas = (0.9,) if args.quick else (0.9, 0.99)

    walked = trials.table_walk(steps=8 if args.quick else 80)
    reference = walked.speed
    report: dict = {"table_walk_speed": reference, "q_learning": {}, "model": {}}
    print(f"table 'walk' gait walked in the sim: {reference:.3f} m/s")

    for gamma in gammas:
        runs = q_learning_runs(seeds, steps, gamma, walked, args.threads)
        median = statistics.median(r["speed"] for r in runs) / reference
        report["q_learning"][str(gamma)] = {
            "runs": runs,
            "median_ratio": median,
            "steps": steps,
        }
        print(
            f"Q-learning, gamma {gamma}: median of {seeds} seeds walks {median:.2f}x the table "
            f"gait (target >= 0.90), {steps} transitions, "
            # 3000 transitions of 800 physics steps (0.8 s actions at 1 ms) each
            f"{statistics.median(r['wall_s'] for r in runs):.2f} s each (target < 15 s), "
            f"{sum(r['falls'] for r in runs)} falls in their walks; gaits: "
            + ", ".join(
                f"{n} x{c}" for n, c in collections.Counter(r["gait"] for r in runs).items()
            )
        )

    for gamma in gammas:
        same = {"gamma": gamma, "reference": walked, "evaluation_steps": walked.steps}
        model = learning.learn_in_sim("model", **same)
        from_rest = learning.learn_in_sim("model", walk_budget=0, **same)
        report["model"][str(gamma)] = {
            "steps": model.steps,
            "wall_s": model.wall_s,
            "ratio": model.speed_ratio,
            "falls": model.walked.falls,
            "from_rest_ratio": from_rest.speed_ratio,
            "cycle": model.gait.cycle,
            "gait": gaits.story(model.gait),
            "walking_corrections": model.model.differences()["walking_corrections"],
        }
        print(
            f"model identification, gamma {gamma}: {model.steps} transitions "
            f"(target <= 128), {model.wall_s:.2f} s (target < 1 s), walks "
            f"{model.speed_ratio:.2f}x (target >= 0.90), {model.walked.falls} falls; "
            f"from-rest probes alone: {from_rest.speed_ratio:.2f}x; {gaits.story(model.gait)}"
        )
    report["bodies"] = bodies_comparison(seeds, steps, walked, args.threads)
    files.write_json(args.json, report)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
