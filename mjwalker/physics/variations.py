"""The sim's fidelity as its physics varies: the walk and the check at smaller timesteps
(:func:`convergence`), one setting at a time (:func:`sweep`) and in seeded random variations
(:func:`random_variations`), all bodies of a run stepped together in one
:class:`mjwalker.physics.batch.WalkerBatch`; :func:`full` adds them to the default body's
:func:`mjwalker.physics.fidelity.measure`.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from mjwalker.lab.settings import WALK_START, draw_variation
from mjwalker.physics import trials
from mjwalker.physics.batch import WalkerBatch
from mjwalker.physics.fidelity import PAIRS, WALK_STEPS, Fidelity, measure
from mjwalker.physics.model import load_model
from mjwalker.physics.sim import WalkerSim


def gait_figures(steps: int = WALK_STEPS, seed: int | None = None, **settings: object) -> dict:
    """Check agreement and the walk's speed, agreement and falls for one physics variation;
    ``seed`` seeds the sim's reading noise."""
    return _gait(WalkerSim(**settings), steps, seed)


def _gait(walker: WalkerSim, steps: int, seed: int | None) -> dict:
    walker.reset(seed=seed)
    rows = trials.check(walker)
    return figures_of(rows, trials.walk(walker, trials.table_walk_policy(), steps, WALK_START))


def figures_of(rows: list[trials.CheckRow], walked) -> dict:
    """A run's figures from its check's ``rows`` and its walk (a
    :class:`~mjwalker.physics.trials.WalkReport`, or anything with its counts and speeds)."""
    return {
        "check_agree": trials.agreement(rows),
        "walk_agree": walked.agree,
        "walk_steps": walked.steps,
        "falls": walked.falls,
        "speed": walked.speed,
        "distance_per_push": walked.distance_per_push,
    }


@dataclass(frozen=True)
class GaitRun:
    """One :func:`gait_figures` call: a physics variation, the walk's length and the seed."""

    settings: dict
    steps: int = WALK_STEPS
    seed: int | None = None


def gait_runs(runs: list[GaitRun], nthread: int | None = None, body: str = "biped") -> list[dict]:
    """:func:`gait_figures` of every run, all bodies in one
    :class:`mjwalker.physics.batch.WalkerBatch`
    on ``nthread`` threads (default: the machine's cores): bit-identical to one at a time."""
    if not runs:
        return []
    variations = [run.settings for run in runs]
    with WalkerBatch(len(runs), nthread=nthread, variations=variations, body=body) as bodies:
        return bodies.each(lambda i, walker: _gait(walker, runs[i].steps, runs[i].seed))


def convergence_runs(halvings: int = 2, steps: int = WALK_STEPS) -> list[GaitRun]:
    timestep = load_model().opt.timestep
    return [GaitRun({"timestep": timestep / 2**k}, steps) for k in range(halvings + 1)]


def convergence(
    halvings: int = 2, steps: int = WALK_STEPS, nthread: int | None = None
) -> list[dict]:
    """The walk and check at the model's timestep and at each halving of it."""
    runs = convergence_runs(halvings, steps)
    return [
        {**run.settings, **found} for run, found in zip(runs, gait_runs(runs, nthread), strict=True)
    ]


# One setting varied at a time, well past the robustness ranges, to find where walking ends.
SWEEPS: dict[str, list[float]] = {
    "friction": [0.2, 0.3, 0.45, 0.6, 1.0, 1.5],
    "torso_mass_scale": [0.5, 0.7, 1.0, 1.5, 2.0, 3.0],
    "leg_mass_scale": [0.5, 0.7, 1.0, 1.5, 2.0, 3.0],
    "kp_scale": [0.25, 0.4, 0.7, 1.0, 1.5, 2.0],
    "slope": [-20.0, -10.0, -5.0, 0.0, 5.0, 10.0, 20.0],
    "joint_noise": [0.0, 0.02, 0.05, 0.1, 0.2],
}


def sweep_runs(sweeps: dict[str, list[float]] | None = None, steps: int = 80) -> list[GaitRun]:
    sweeps = SWEEPS if sweeps is None else sweeps
    return [
        GaitRun({name: value}, steps, seed=0) for name, values in sweeps.items() for value in values
    ]


def sweep(
    sweeps: dict[str, list[float]] | None = None, steps: int = 80, nthread: int | None = None
) -> dict:
    """Vary one physics setting at a time over its values (default: SWEEPS); the rest stay at
    the defaults."""
    runs = sweep_runs(sweeps, steps)
    return _sweep_table(runs, gait_runs(runs, nthread))


def _sweep_table(runs: list[GaitRun], results: list[dict]) -> dict:
    by_setting: dict[str, list[dict]] = {}
    for run, found in zip(runs, results, strict=True):
        ((name, value),) = run.settings.items()
        by_setting.setdefault(name, []).append({"value": value, **found})
    return by_setting


def agrees(run: dict) -> bool:
    """Whether a run of :func:`gait_figures` agrees with the table in every check pair and every
    walked action."""
    return run["check_agree"] == PAIRS and run["walk_agree"] == run["walk_steps"]


def random_runs(count: int, seed: int = 0) -> list[GaitRun]:
    rng = np.random.default_rng(seed)
    return [GaitRun(draw_variation(rng), seed=i) for i in range(count)]


def random_variations(count: int, seed: int = 0, nthread: int | None = None) -> dict:
    """``count`` seeded random variations: how many still agree 64/64, walk 160/160 without a fall,
    and the spread of their speeds."""
    runs = random_runs(count, seed)
    return _random_table(runs, gait_runs(runs, nthread))


def _random_table(runs: list[GaitRun], results: list[dict]) -> dict:
    found = [{**run.settings, **f} for run, f in zip(runs, results, strict=True)]
    good = [run for run in found if agrees(run) and run["falls"] == 0]
    speeds = [run["speed"] for run in found]
    return {
        "count": len(found),
        "passing": len(good),
        "speed_min": min(speeds, default=float("nan")),
        "speed_median": float(np.median(speeds)) if speeds else float("nan"),
        "speed_max": max(speeds, default=float("nan")),
        "runs": found,
    }


def full(
    variations: int = 20,
    seed: int = 0,
    nthread: int | None = None,
    body: str = "biped",
    runner: Callable[[list[GaitRun], int | None, str], list[dict]] | None = None,
) -> Fidelity:
    """Everything: the default body's figures, the timestep convergence, one-setting sweeps and
    ``variations`` seeded random variations, all of them but the first in one batch of bodies
    on ``nthread`` threads; of the biped or the hexapod (``body``). The default body is
    measured on a thread of its own meanwhile: watched step by step, it is mostly Python, which
    would otherwise leave the other cores idle for its few seconds.

    ``runner(runs, nthread, body)`` runs the batch of variations in place of :func:`gait_runs`
    (the C engine): ``mjwalker fidelity --engine warp`` passes
    :func:`mjwalker.warp.gaits.runner`'s. The default body is measured on the C engine."""
    parts = [convergence_runs(), sweep_runs(), random_runs(variations, seed)]
    run_all = gait_runs if runner is None else runner
    with ThreadPoolExecutor(1) as aside:
        measured = aside.submit(measure, body=body)
        results = iter(run_all([run for part in parts for run in part], nthread, body))
        report = measured.result()
    converged, swept, drawn = ([next(results) for _ in part] for part in parts)
    return replace(
        report,
        convergence=[{**r.settings, **f} for r, f in zip(parts[0], converged, strict=True)],
        sweeps=_sweep_table(parts[1], swept),
        random=_random_table(parts[2], drawn) if variations else {},
    )
