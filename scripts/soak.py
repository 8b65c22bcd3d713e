"""Soak test: many sim transitions under random actions, without resets.

Reports transitions, agreement with the table (all, and on non-fall transitions), falls, the
physics faults met and the MuJoCo warnings behind them (counted before the reset that clears
them), wall time and peak memory. Exits 1 when there was any fault.

    python scripts/soak.py [--steps 100000] [--seed 0] [--json soak.json]
"""

from __future__ import annotations

import argparse
import resource
import sys
import time

import numpy as np

from mjwalker.core.errors import PhysicsError
from mjwalker.lab import table
from mjwalker.physics.sim import WalkerSim


def soak(steps: int, seed: int, walker: WalkerSim | None = None) -> dict:
    rng = np.random.default_rng(seed)
    actions = rng.integers(table.N_ACTIONS, size=steps).tolist()
    walker = walker if walker is not None else WalkerSim()
    agree = falls = faults = warnings = non_fall = non_fall_agree = 0
    disagreements: dict[str, int] = {}
    fault_messages: dict[str, int] = {}
    started = time.perf_counter()
    for action in actions:
        try:
            walker.go(action)
        except PhysicsError as fault:
            faults += 1
            warnings += int(walker.data.warning.number.sum())  # reset() clears them
            fault_messages[str(fault)] = fault_messages.get(str(fault), 0) + 1
            walker.reset()
            continue
        moved = walker.last
        agree += moved.next_state == moved.expected
        falls += moved.fell
        if not moved.fell and table.classify(moved.state, action) is not table.Move.FALL:
            non_fall += 1
            non_fall_agree += moved.next_state == moved.expected
        if moved.next_state != moved.expected:
            key = f"{moved.state},{action}->{moved.next_state}"
            disagreements[key] = disagreements.get(key, 0) + 1
    wall = time.perf_counter() - started
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {
        "steps": steps,
        "agree": agree,
        "agreement_rate": agree / steps,
        "non_fall_steps": non_fall,
        "non_fall_agree": non_fall_agree,
        "falls": falls,
        "faults": faults,
        "warnings": warnings,
        "fault_messages": fault_messages,
        "disagreements": disagreements,
        "wall_s": wall,
        "steps_per_s": steps / wall,
        "sim_time_s": walker.data.time,
        "peak_memory_mib": peak_kib / 1024,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000, help="random actions to take")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args()
    report = soak(args.steps, args.seed)
    for key, value in report.items():
        print(f"{key:>22}: {value}")
    if args.json:
        from mjwalker.core.files import write_json

        write_json(args.json, report)
    return 0 if report["faults"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
