"""Stage 2: the hexapod one leg at a time (4096 states, 12 actions) against its statics.

    python scripts/hexapod_stage2.py probe --out stage2.json  # all 49,152 pairs (~10 min)
    python scripts/hexapod_stage2.py report stage2.json       # agreement, failures, the gait
    python scripts/hexapod_stage2.py scaling --pairs 480      # steps/s on 1, 2, ... threads

``probe`` takes every (state, action) from rest through the batch (:mod:`mjwalker.physics.stage2`)
and writes each probe's figures; ``report`` sets them against the statics-derived table
(:mod:`mjwalker.physics.statics`), says which rule fails where, solves the table the probes measured
and walks its gait in physics against the tripod gait.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
from dataclasses import asdict, fields

import numpy as np

from mjwalker.lab import solvers, table
from mjwalker.lab.settings import GAMMA
from mjwalker.physics import stage2, statics, trials
from mjwalker.physics.model import load_model
from mjwalker.physics.sim import WalkerSim


def _batch(args: argparse.Namespace):
    """The bodies' batch factory for ``--engine warp`` (None: the C engine's WalkerBatch),
    refused in one line as ``mjwalker learn`` refuses it (``arguments.check_engine``)."""
    from mjwalker.app import arguments
    from mjwalker.core.errors import MjwalkerError

    try:
        arguments.check_engine(args)
    except MjwalkerError as error:
        _refuse(str(error))
    if args.engine == "c":
        return None
    from mjwalker.warp import WarpBatch

    return functools.partial(WarpBatch, device=args.device)


def _refuse(line: str) -> None:
    """A usage error: one line on stderr, exit 2."""
    print(f"hexapod_stage2.py probe: error: {line}", file=sys.stderr)
    raise SystemExit(2)


def _probe(args: argparse.Namespace) -> int:
    made = _batch(args)
    run = stage2.probe(nthread=args.threads, bodies=args.bodies, batch=made)
    payload = {
        "wall_s": run.wall_s,
        "physics_steps": run.physics_steps,
        "steps_per_s": run.steps_per_s,
        "nthread": run.nthread,
        "bodies": run.bodies,
        **({"engine": args.engine, "device": args.device} if made is not None else {}),
        "probes": [list(asdict(p).values()) for p in run.probes],
        "columns": [item.name for item in fields(stage2.Probe)],
    }
    with open(args.out, "w") as out:
        json.dump(payload, out)
    print(
        f"probed {len(run.probes)} pairs in {run.wall_s:.0f} s on {run.nthread} threads: "
        f"{run.physics_steps / 1e6:.1f} M physics steps, {run.steps_per_s:,.0f} steps/s; "
        f"wrote {args.out}"
    )
    return 0


def load_run(path: str) -> stage2.ProbeRun:
    with open(path) as source:
        payload = json.load(source)
    probes = [stage2.Probe(*row) for row in payload["probes"]]
    return stage2.ProbeRun(
        probes, payload["wall_s"], payload["physics_steps"], payload["nthread"], payload["bodies"]
    )


def _scaling(args: argparse.Namespace) -> int:
    rng = np.random.default_rng(0)
    states = rng.choice(4096, max(1, args.pairs // 12), replace=False)
    pairs = [(int(s), a) for s in states for a in range(12)]
    base = None
    for nthread in range(1, (os.cpu_count() or 1) + 1):
        run = stage2.probe(pairs, nthread=nthread, bodies=max(8, 4 * nthread))
        base = base or run.steps_per_s
        print(
            f"{nthread} thread(s): {len(pairs)} pairs in {run.wall_s:.1f} s, "
            f"{run.steps_per_s:,.0f} steps/s ({run.steps_per_s / base:.2f} x one thread)"
        )
    return 0


def _report(args: argparse.Namespace) -> int:
    run = load_run(args.run)
    model = load_model(body="hexapod", textures=False)
    for margin in args.margins:  # how the agreement depends on the statics' margin
        found = stage2.compare(run, statics.derive(model, margin=margin))
        print(f"margin {margin * 1e3:g} mm: {found['agree']}/{found['pairs']} agree")
    derived = statics.derive(model)
    found = stage2.compare(run, derived)
    print(json.dumps({k: v for k, v in found.items() if k != "examples"}, indent=1))
    for kind, rows in found["examples"].items():
        print(f"e.g. {kind}: {rows[0]}")
    trans, rew = stage2.identified(run)
    solution = solvers.policy_iteration(trans, rew, GAMMA)
    start = table.encode([table.Pose.DOWN_BACK] * 6)  # all six feet down
    gait = solvers.gait_cycle(solution.policy, trans, start, rew)
    moves = [table.classify(s, int(solution.policy[s]), 6).value for s in gait.cycle]
    print(
        f"gait solved from the probes (policy iteration, gamma {GAMMA}), from all feet down: "
        f"{len(gait.cycle)} actions a cycle ({', '.join(moves)}), "
        f"{gait.reward_per_step:.4f} m per action on the probes"
    )
    walks = {}
    for name, body, policy, begin in (
        ("4096-state gait", stage2.BODY, solution.policy, start),
        ("tripod gait", "hexapod", trials.table_walk_policy(), 1),
    ):
        walker = WalkerSim(body=body, seed=0)
        walked = trials.walk(walker, policy, args.steps, begin)
        walks[name] = walked
        print(
            f"{name}, {walked.steps} actions in physics: {walked.agree}/{walked.steps} agree, "
            f"{walked.falls} falls, {walked.distance:.2f} m at {walked.speed:.4f} m/s, "
            f"{walked.flight_fraction:.1%} in the air, tilt at most {walked.tilt_max:.3f} rad"
        )
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    probe = commands.add_parser("probe")
    probe.add_argument("--out", default="stage2.json")
    probe.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    probe.add_argument("--bodies", type=int, default=64)
    probe.add_argument(
        "--engine",
        choices=["c", "warp"],
        default="c",
        help="c: MuJoCo's C engine (the reference); warp: MuJoCo Warp, the bodies' pairs in "
        'rounds, all at once (pip install "mjwalker[gpu]"; docs/warp.md) (default: c)',
    )
    probe.add_argument("--device", default=None, help="with --engine warp: cuda or cpu")
    report = commands.add_parser("report")
    report.add_argument("run")
    report.add_argument("--steps", type=int, default=160)
    report.add_argument(
        "--margins", type=float, nargs="*", default=[0.0, 0.02, 0.03], help="m, to compare"
    )
    scaling = commands.add_parser("scaling")
    scaling.add_argument("--pairs", type=int, default=480)
    args = parser.parse_args(argv)
    return {"probe": _probe, "report": _report, "scaling": _scaling}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
