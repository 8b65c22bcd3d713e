"""Fidelity's gait runs on the Warp engine: :func:`gait_runs` is
:func:`mjwalker.physics.variations.gait_runs` (each physics variation's check of the 64 pairs
and its walk of the table's walk gait) with every run a body of one :class:`WarpBatch`, all
stepped together, action by action.

Each run's body does what :func:`mjwalker.physics.variations.gait_figures` does to its
``WalkerSim``, in the same order: the 64 (state, action) pairs, each from rest in its state,
then the walk from ``WALK_START``, its reading noise drawn from its own generator (seeded with
the run's seed) in the same order. Only the physics differs: float32 on Warp, within the
tolerances of docs/warp.md (tests/test_warp.py holds them).

``mjwalker fidelity --engine warp`` passes :func:`runner` to
:func:`mjwalker.physics.variations.full`: the physics layer does not import this one.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from mjwalker.core import validate
from mjwalker.lab import table
from mjwalker.lab.settings import WALK_START
from mjwalker.physics import trials, variations
from mjwalker.physics.batch import body_seeds
from mjwalker.physics.variations import GaitRun
from mjwalker.warp.batch import WarpBatch


@dataclass(frozen=True)
class Walked(trials.Pace):
    """One run's walk, as :func:`mjwalker.physics.trials.walk` counts it."""

    steps: int
    agree: int
    falls: int
    forward_pushes: int
    distance: float  # m: the sum of the actions' dx
    sim_time: float  # s: the actions' physics steps times the timestep
    states: list[int]  # the states read, from the start


@dataclass(frozen=True)
class Gait:
    """One run's check (its 64 rows, as :func:`mjwalker.physics.trials.check` gives them) and
    its walk."""

    rows: list[trials.CheckRow]
    walked: Walked | trials.WalkReport  # the Warp engine's counts, or the C engine's walk

    def figures(self) -> dict:
        """The run's figures, as :func:`mjwalker.physics.variations.gait_figures` gives them."""
        return variations.figures_of(self.rows, self.walked)


def gaits(
    runs: Sequence[GaitRun],
    nthread: int | None = None,
    body: str = "biped",
    *,
    device: str | None = None,
    nconmax: int | None = None,
    njmax: int | None = None,
) -> list[Gait]:
    """Every run's check and walk on ``device``: the checks as one :class:`WarpBatch` of 64
    bodies a run (each pair from rest, one action each), then the walks as one of a body a run
    (``nthread``: the C engine's threads that make the bodies and their rest states).

    A run's bodies share its reading-noise generator (seeded with its seed, as
    ``variations.gait_runs`` reseeds its sim), which the check's 64 bodies draw from in the
    order of the pairs, and the walk after them: the draws of the C engine's run, in its order.
    """
    runs = list(runs)
    if not runs:
        return []
    drawn = iter(body_seeds(None, len(runs)))  # a run without a seed: fresh entropy, as on C
    seeds = [run.seed if run.seed is not None else next(drawn) for run in runs]
    noise = [np.random.default_rng(validate.seed(seed)) for seed in seeds]
    pairs = [(s, a) for s in range(table.N_STATES) for a in range(table.N_ACTIONS)]
    sizes = {"device": device, "nthread": nthread, "nconmax": nconmax, "njmax": njmax}

    def batch(per_run: int) -> WarpBatch:
        made = WarpBatch(
            len(runs) * per_run,
            seeds=[seed for seed in seeds for _ in range(per_run)],
            variations=[run.settings for run in runs for _ in range(per_run)],
            body=body,
            **sizes,
        )
        for j, walker in enumerate(made.sims):
            walker.np_random = noise[j // per_run]  # the run's one generator
        return made

    with batch(len(pairs)) as checks:
        checks.reset([state for _ in runs for state, _ in pairs])
        checks.go([action for _ in runs for _, action in pairs])
        moved = checks.transitions
        rows = [
            [trials.CheckRow.of(m) for m in moved[k * len(pairs) : (k + 1) * len(pairs)]]
            for k in range(len(runs))
        ]
    with batch(1) as walkers:
        walks = _walks(walkers, runs)
    return [Gait(rows[k], walks[k]) for k in range(len(runs))]


def _walks(bodies: WarpBatch, runs: list[GaitRun]) -> list[Walked]:
    """Each body walks the table's walk gait its run's steps from ``WALK_START`` (all of them
    as many as the longest; a body's figures count its own run's steps)."""
    policy = trials.table_walk_policy()
    n = len(runs)
    lengths = np.array([run.steps for run in runs])
    states = bodies.reset(WALK_START)
    seen = [[int(state)] for state in states]
    agree, falls, pushes = np.zeros(n, int), np.zeros(n, int), np.zeros(n, int)
    distance = np.zeros(n)
    for t in range(int(lengths.max())):
        actions = policy[states]
        counted = t < lengths
        pushes += counted & [
            bodies.sims[i].layout.moves[states[i]][actions[i]] is table.Move.FORWARD_PUSH
            for i in range(n)
        ]
        states, _ = bodies.go(actions)
        moved = bodies.transitions
        agree += counted & [m.next_state == m.expected and not m.split for m in moved]
        falls += counted & bodies.last.fell
        distance += np.where(counted, bodies.last.dx, 0.0)
        for i in np.flatnonzero(counted):
            seen[i].append(int(states[i]))
    return [
        Walked(
            steps=int(lengths[i]),
            agree=int(agree[i]),
            falls=int(falls[i]),
            forward_pushes=int(pushes[i]),
            distance=float(distance[i]),
            sim_time=float(
                lengths[i] * bodies.sims[i].steps.total * bodies.sims[i].model.opt.timestep
            ),
            states=seen[i],
        )
        for i in range(n)
    ]


def on_the_c_engine(
    runs: Sequence[GaitRun], nthread: int | None = None, body: str = "biped"
) -> list[Gait]:
    """Every run's check and walk on the C engine, the reference: what
    ``variations.gait_runs`` does (each run's sim reseeded with its seed, the check, then the
    walk), kept in full to set :func:`gaits`' figures against."""
    from mjwalker.physics.batch import WalkerBatch

    runs = list(runs)
    policy = trials.table_walk_policy()

    def gait(i: int, walker) -> Gait:
        walker.reset(seed=runs[i].seed)
        rows = trials.check(walker)
        return Gait(rows, trials.walk(walker, policy, runs[i].steps, WALK_START))

    variations = [run.settings for run in runs]
    with WalkerBatch(len(runs), nthread=nthread, variations=variations, body=body) as bodies:
        return bodies.each(gait)


def gait_runs(
    runs: Sequence[GaitRun],
    nthread: int | None = None,
    body: str = "biped",
    *,
    device: str | None = None,
) -> list[dict]:
    """:func:`mjwalker.physics.variations.gait_runs` on the Warp engine: each run's figures."""
    return [gait.figures() for gait in gaits(runs, nthread, body, device=device)]


def runner(device: str | None = None) -> Callable[..., list[dict]]:
    """:func:`gait_runs` on ``device``, with :func:`mjwalker.physics.variations.gait_runs`'s
    arguments (``runs, nthread, body``): what ``variations.full(runner=...)`` takes."""
    return functools.partial(gait_runs, device=device)
