"""Soak test: many sim transitions under random actions, without resets.

Reports transitions, agreement with the table (all, and on non-fall transitions), falls, MuJoCo
warnings, NaNs, physics faults, wall time and peak memory.

    python scripts/soak.py [--transitions 100000] [--seed 0] [--json soak.json]
"""

from __future__ import annotations

import argparse
import resource
import sys
import time

import numpy as np

from mjwalker import table
from mjwalker.errors import PhysicsError
from mjwalker.sim import WalkerSim


def soak(transitions: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    actions = rng.integers(table.N_ACTIONS, size=transitions).tolist()
    walker = WalkerSim()
    agree = falls = faults = nan_rewards = non_fall = non_fall_agree = 0
    disagreements: dict[str, int] = {}
    started = time.perf_counter()
    for action in actions:
        state = walker.state
        try:
            next_state, reward = walker.go(action)
        except PhysicsError:
            faults += 1
            walker.reset()
            continue
        expected = table.TRANS[state][action]
        fell = walker.info["fell"]
        agree += next_state == expected
        falls += fell
        nan_rewards += not np.isfinite(reward)
        if not fell and table.classify(state, action) is not table.Move.FALL:
            non_fall += 1
            non_fall_agree += next_state == expected
        if next_state != expected:
            key = f"{state},{action}->{next_state}"
            disagreements[key] = disagreements.get(key, 0) + 1
    wall = time.perf_counter() - started
    warnings = int(sum(w.number for w in walker.data.warning))
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {
        "transitions": transitions,
        "agree": agree,
        "agreement_rate": agree / transitions,
        "non_fall_transitions": non_fall,
        "non_fall_agree": non_fall_agree,
        "falls": falls,
        "faults": faults,
        "warnings": warnings,
        "nan_rewards": nan_rewards,
        "disagreements": disagreements,
        "wall_s": wall,
        "transitions_per_s": transitions / wall,
        "sim_time_s": walker.data.time,
        "peak_memory_mib": peak_kib / 1024,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--transitions", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args()
    report = soak(args.transitions, args.seed)
    for key, value in report.items():
        print(f"{key:>22}: {value}")
    if args.json:
        from mjwalker.files import write_json

        write_json(args.json, report)
    healthy = report["faults"] == report["warnings"] == report["nan_rewards"] == 0
    return 0 if healthy else 1


if __name__ == "__main__":
    sys.exit(main())
