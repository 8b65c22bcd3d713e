"""Learning to walk, measured: Q-learning on the table, and Q-learning or model identification in
the sim, each with the figures that judge it.

``learn_on_table`` compares the learnt policy with policy iteration's on the table's own terms;
``learn_in_sim`` walks the learnt gait continuously in the sim next to the table's walk gait
(:func:`mjwalker.physics.trials.measure_gait`), since the sim is not exactly Markov in the 16
states. The CLI (``mjwalker learn``, ``mjwalker demo``) and ``scripts/`` call these.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from mjwalker.core import validate
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.core.versions import versions
from mjwalker.lab import gaits, solvers, table
from mjwalker.lab.settings import (
    EVALUATION_STEPS,
    GAMMA,
    LAB_Q_SETTINGS,
    SIM_Q_SETTINGS,
    WALK_START,
    QSettings,
    SimSettings,
)
from mjwalker.physics import identify, trials
from mjwalker.physics.batch import MAX_BODIES, WalkerBatch
from mjwalker.physics.sim import WalkerSim

METHODS = ("q", "model")  # Q-learning, model identification


@dataclass(frozen=True)
class TableLearning:
    """Q-learning on the abstract table, next to policy iteration on the same rewards."""

    result: solvers.QLearningResult
    settings: QSettings
    gamma: float
    seed: int | None
    wall_s: float  # s spent learning
    value: np.ndarray  # exact value of the learnt policy
    optimal_value: np.ndarray  # policy iteration's
    gait: solvers.Gait  # the learnt policy's, from the start state
    optimal_gait: solvers.Gait

    @property
    def value_gap(self) -> float:
        """How far the learnt policy's value falls short of the optimum, at most."""
        return float(np.max(self.optimal_value - self.value))

    def record(self) -> dict:
        """How the policy was learnt, as its policy file records it (:func:`policy_record`)."""
        return policy_record(
            "table",
            steps=self.result.steps,
            gamma=self.gamma,
            seed=self.seed,
            q_settings=self.settings,
            settings=None,
            interrupted=self.result.interrupted,
        )

    def summary(self) -> dict:
        """The figures for JSON (``mjwalker learn --json``)."""
        return {
            "env": "table",
            "steps": self.result.steps,
            "policy": self.result.policy.tolist(),
            "Q": self.result.Q.tolist(),
            "eta": self.settings.eta,
            "gamma": self.gamma,
            "epsilon": self.settings.epsilon,
            "seed": self.seed,
            "cycle": self.gait.cycle,
            "reward_per_step": self.gait.reward_per_step,
            "optimal_reward_per_step": self.optimal_gait.reward_per_step,
            "value_gap": self.value_gap,
            "wall_s": self.wall_s,
        }


def policy_record(
    env: str,
    steps: int,
    gamma: float,
    seed: int | None,
    q_settings: QSettings | None,
    settings: SimSettings | None,
    *,
    interrupted: bool = False,
    **how: object,
) -> dict:
    """What a policy file records of how its policy was learnt, enough to learn it again: the
    ``env`` (and ``how``: the method, the bodies), the ``steps`` learnt, ``gamma``, the ``seed``,
    Q-learning's settings (``q_settings``; None for model identification), the body and the
    sim's ``settings`` (None on the table), the versions of mjwalker and MuJoCo, and
    ``"interrupted": true`` for a run stopped early."""
    return {
        "env": env,
        **how,
        "steps": steps,
        "gamma": gamma,
        "seed": seed,
        **(q_settings.options() if q_settings is not None else {}),
        "body": None if settings is None else settings.body,
        "settings": None if settings is None else asdict(settings),
        "versions": versions(),
        **({"interrupted": True} if interrupted else {}),
    }


def learn_on_table(
    rew: object = table.DEFAULT_REWARD,
    *,
    settings: QSettings = LAB_Q_SETTINGS,
    gamma: float = GAMMA,
    seed: int | None = None,
    start: int = 0,
    on_progress: Callable[[int], None] | None = None,
    stop_on_interrupt: bool = False,
) -> TableLearning:
    """Q-learn on the table from ``start``; ``rew`` is a preset name, a file or a matrix."""
    rew = table.rewards(rew)
    started = time.perf_counter()
    result = solvers.q_learning(
        table.Environment(start, rew),
        settings.steps,
        gamma=gamma,
        seed=seed,
        on_progress=on_progress,
        stop_on_interrupt=stop_on_interrupt,
        **settings.options(),
    )
    wall_s = time.perf_counter() - started
    mdp = solvers.MDP.checked(table.TRANS, rew, gamma)  # the table, checked once
    optimal = mdp.solve()
    return TableLearning(
        result=result,
        settings=settings,
        gamma=mdp.gamma,
        seed=seed,
        wall_s=wall_s,
        value=mdp.evaluate(result.policy),
        optimal_value=optimal.value,
        gait=mdp.gait(result.policy, start),
        optimal_gait=mdp.gait(optimal.policy, start),
    )


@dataclass(frozen=True)
class SimLearning:
    """A policy learnt in the sim and how it walks there. ``walked`` and ``reference`` are None
    when learning was interrupted."""

    method: str  # "q" or "model"
    policy: np.ndarray
    Q: np.ndarray  # (16, 4) action values: learnt, or the identified model's
    steps: int  # sim actions spent learning
    wall_s: float  # s spent learning
    gamma: float
    seed: int | None
    settings: SimSettings
    q_settings: QSettings | None  # Q-learning's (None for model identification)
    result: solvers.QLearningResult | None  # Q-learning's (None for model identification)
    model: identify.Identification | None  # model identification's (None for Q-learning)
    interrupted: bool
    walked: trials.WalkReport | None  # the learnt gait (trials.measure_gait)
    reference: trials.WalkReport | None  # the table's walk gait, walked the same way
    bodies: int = 1  # bodies exploring into the one Q table (solvers.q_learning_batch)
    engine: str = "c"  # the physics the bodies learnt on: "c" (MuJoCo) or "warp" (MuJoCo Warp)

    @property
    def speed_ratio(self) -> float:
        return self.walked.speed / self.reference.speed

    def record(self) -> dict:
        """How the policy was learnt, as its policy file records it (:func:`policy_record`)."""
        return policy_record(
            "sim",
            steps=self.steps,
            gamma=self.gamma,
            seed=self.seed,
            q_settings=self.q_settings,
            settings=self.settings,
            method=self.method,
            interrupted=self.interrupted,
            **({"bodies": self.bodies} if self.bodies > 1 else {}),
            **({"engine": self.engine} if self.engine != "c" else {}),
        )

    @property
    def gait(self) -> solvers.Gait:
        """The learnt policy's cycle on the table, from the state gaits are measured from."""
        return solvers.gait_cycle(self.policy, table.TRANS, WALK_START)

    def summary(self) -> dict:
        """The figures for JSON (``mjwalker learn --env sim --json``), once measured."""
        payload = {
            "env": "sim",
            "method": self.method,
            "steps": self.steps,
            "wall_s": self.wall_s,
            "policy": self.policy.tolist(),
            "Q": self.Q.tolist(),
            "gamma": self.gamma,
            "seed": self.seed,
            "cycle": self.gait.cycle,
            "gait": gaits.story(self.gait),
            "is_table_gait": gaits.is_table_gait(self.gait),
            **gait_figures(self.walked),
            "table_walk": gait_figures(self.reference),
            "table_walk_speed": self.reference.speed,
            "speed_ratio": self.speed_ratio,
        }
        if self.model is not None:
            payload["differences"] = self.model.differences()
        else:
            q = self.q_settings
            payload.update(eta=q.eta, epsilon=q.epsilon, epsilon_final=q.epsilon_final, q0=q.q0)
            if self.bodies > 1:  # one body's JSON is as it was before there were several
                payload["bodies"] = self.bodies
        if self.engine != "c":  # the C engine's JSON is as it was before there were two
            payload["engine"] = self.engine
        payload["settings"] = asdict(self.settings)
        return payload


def gait_figures(walked: trials.WalkReport) -> dict:
    """What judges a gait walked in the sim: its speed, falls, cost of transport, time in the
    air and peak torso acceleration."""
    return {
        "speed": walked.speed,
        "falls": walked.falls,
        "cost_of_transport": walked.cost_of_transport,
        "flight": walked.flight_fraction,
        "peak_accel": walked.peak,
    }


def gait_line(gait: solvers.Gait, walked: trials.WalkReport) -> str:
    """The gait in the table's moves with its figures in physics, e.g. "the 8-step walk: lift,
    ...: 0.113 m/s, cost of transport 0.83, 0.0% in the air, peak 7.1 m/s^2 (the table's
    gait)"."""
    which = "the table's gait" if gaits.is_table_gait(gait) else "not the table's gait"
    return (
        f"{gaits.story(gait)}: {walked.speed:.3f} m/s, "
        f"{gaits.transport_text(walked.cost_of_transport)}, "
        f"{walked.flight_fraction:.1%} in the air, peak "
        f"{walked.peak:.1f} m/s^2, {walked.falls} falls ({which})"
    )


def learn_in_sim(
    method: str = "q",
    *,
    gamma: float = GAMMA,
    q_settings: QSettings = SIM_Q_SETTINGS,
    seed: int | None = None,
    start: int = 0,
    settings: SimSettings | None = None,
    walk_budget: int = 64,
    reference: trials.WalkReport | None = None,
    on_progress: Callable[[int], None] | None = None,
    stop_on_interrupt: bool = False,
    bodies: int = 1,
    nthread: int | None = None,
    evaluation_steps: int = EVALUATION_STEPS,
    engine: str = "c",
    device: str | None = None,
) -> SimLearning:
    """Learn a policy in a fresh sim from ``start``, then measure it walking.

    ``method`` "q" runs :func:`mjwalker.lab.solvers.q_learning` through ``go()`` with ``q_settings``
    and ``seed``; with ``bodies`` > 1 it runs :func:`mjwalker.lab.solvers.q_learning_batch` on a
    :class:`mjwalker.physics.batch.WalkerBatch` of that many bodies (seeded from ``seed``, stepped
    on ``nthread`` threads, which never change the result) exploring into one table for
    ``q_settings.steps`` transitions in all. "model" runs :func:`mjwalker.physics.identify.identify`
    (``walk_budget`` transitions of walking after the 64 probes). The learnt gait and the table's
    walk gait are each walked ``evaluation_steps`` actions to measure them; ``reference`` is the
    table walk gait's measurement, when already made (it does not depend on the method).

    ``engine`` "warp" steps the ``bodies`` (more than one) on MuJoCo Warp
    (:class:`mjwalker.warp.WarpBatch`, on ``device``: "cpu", "cuda" or None, a GPU where there
    is one) in place of the C engine's WalkerBatch; the learnt gait and the table's are still
    walked on the C engine, the reference.
    """
    if method not in METHODS:
        raise InvalidArgumentError(f"unknown method {method!r}: use q (Q-learning) or model")
    bodies = validate.integer(bodies, "bodies", 1, MAX_BODIES)
    if bodies > 1 and method != "q":
        raise InvalidArgumentError("several bodies learn by Q-learning: use method q, or 1 body")
    gamma = validate.gamma(gamma)
    evaluation_steps = validate.positive_int(evaluation_steps, "evaluation_steps")
    engine = _engine(engine, device)
    if engine == "warp" and bodies < 2:  # one body learns through WalkerSim.go
        raise InvalidArgumentError(
            "the Warp engine steps a batch of bodies: give 2 bodies or more, or the C engine"
        )
    with _bodies(bodies, nthread, start, settings, seed, engine, device) as env:
        started = time.perf_counter()
        if method == "model":
            learnt = identify.identify(env, gamma=gamma, walk_budget=walk_budget)
        else:
            learnt = _q_learn(env, q_settings, gamma, seed, on_progress, stop_on_interrupt)
        wall_s = time.perf_counter() - started
        settings = env.sims[0].settings if bodies > 1 else env.settings
    run = _SimRun(gamma, q_settings, settings, reference, evaluation_steps, engine)
    return run.measured(learnt, seed, wall_s, bodies)


def learn_seeds_in_sim(
    seeds: Sequence[int],
    *,
    gamma: float = GAMMA,
    q_settings: QSettings = SIM_Q_SETTINGS,
    start: int = 0,
    settings: SimSettings | None = None,
    nthread: int | None = None,
    reference: trials.WalkReport | None = None,
    evaluation_steps: int = EVALUATION_STEPS,
    engine: str = "c",
    device: str | None = None,
) -> list[SimLearning]:
    """One Q-learning run per seed, the runs stepped together as the bodies of one WalkerBatch
    (on ``nthread`` threads): run ``i`` is ``learn_in_sim("q", seed=seeds[i], ...)``'s bit for
    bit, but its ``wall_s``, which is the batch's time shared out evenly. ``engine`` "warp":
    the bodies are a :class:`mjwalker.warp.WarpBatch` on ``device`` (within docs/warp.md's
    tolerances of the C engine, not bit for bit)."""
    gamma = validate.gamma(gamma)
    evaluation_steps = validate.positive_int(evaluation_steps, "evaluation_steps")
    engine = _engine(engine, device)
    changes = {} if settings is None else asdict(settings)
    seeds = [validate.seed(seed) for seed in seeds]
    if engine == "warp":
        from mjwalker.warp import WarpBatch

        made = WarpBatch(
            len(seeds), device=device, nthread=nthread, seeds=seeds, state=start, **changes
        )
    else:
        made = WalkerBatch(len(seeds), nthread=nthread, seeds=seeds, state=start, **changes)
    with made as batch:
        started = time.perf_counter()
        results = solvers.q_learning_each(
            batch, q_settings.steps, seeds=seeds, gamma=gamma, **q_settings.options()
        )
        wall_s = (time.perf_counter() - started) / len(seeds)
        settings = batch.sims[0].settings
    run = _SimRun(gamma, q_settings, settings, reference, evaluation_steps, engine)
    return [run.measured(result, seed, wall_s) for seed, result in zip(seeds, results, strict=True)]


@dataclass(frozen=True)
class _SimRun:
    """What the runs of one call of :func:`learn_in_sim` or :func:`learn_seeds_in_sim` share."""

    gamma: float
    q_settings: QSettings
    settings: SimSettings  # the sim's, as its bodies were made
    reference: trials.WalkReport | None  # the table's walk gait walked, when already measured
    evaluation_steps: int = EVALUATION_STEPS  # actions each gait is walked to measure it
    engine: str = "c"  # the physics learnt on (the gaits are walked on the C engine)

    def measured(
        self,
        learnt: solvers.QLearningResult | identify.Identification,
        seed: int | None,
        wall_s: float,
        bodies: int = 1,
    ) -> SimLearning:
        """A run's Q-learning result or identified model, its gait walked in the sim (unless
        learning was interrupted) next to the table's walk gait."""
        if isinstance(learnt, identify.Identification):
            model, result, q_settings = learnt, None, None
            q = learnt.rew + self.gamma * learnt.value[learnt.trans]
        else:
            model, result, q_settings, q = None, learnt, self.q_settings, learnt.Q
        policy, interrupted = learnt.policy, result is not None and result.interrupted
        steps = self.evaluation_steps
        walked = None if interrupted else trials.measure_gait(policy, self.settings, steps=steps)
        reference = self.reference
        if reference is None and not interrupted:
            reference = trials.table_walk(self.settings, steps)
        return SimLearning(
            method="q" if model is None else "model",
            policy=policy,
            Q=np.asarray(q),
            steps=learnt.steps,
            wall_s=wall_s,
            gamma=self.gamma,
            seed=seed,
            settings=self.settings,
            q_settings=q_settings,
            result=result,
            model=model,
            interrupted=interrupted,
            walked=walked,
            reference=reference,
            bodies=bodies,
            engine=self.engine,
        )


ENGINES = ("c", "warp")  # MuJoCo's C engine (the default, the reference), MuJoCo Warp


def _engine(engine: str, device: str | None) -> str:
    """The engine's name, checked (a device is the Warp engine's)."""
    if engine not in ENGINES:
        raise InvalidArgumentError(f"unknown engine {engine!r}: use c (MuJoCo) or warp")
    if engine == "c" and device is not None:
        raise InvalidArgumentError("a device is for the Warp engine: add engine warp")
    return engine


def _bodies(
    n: int,
    nthread: int | None,
    start: int,
    settings: SimSettings | None,
    seed: int | None,
    engine: str = "c",
    device: str | None = None,
) -> contextlib.AbstractContextManager[Any]:
    """The sim learning happens in: one WalkerSim, or a WalkerBatch of ``n`` bodies (a
    WarpBatch on the Warp engine)."""
    if n == 1:
        return contextlib.nullcontext(WalkerSim(start, settings=settings, seed=seed))
    changes = {} if settings is None else asdict(settings)
    if engine == "warp":
        from mjwalker.warp import WarpBatch  # the gpu extra: only when asked for

        return WarpBatch(n, device=device, nthread=nthread, seed=seed, state=start, **changes)
    return WalkerBatch(n, nthread=nthread, seed=seed, state=start, **changes)


def _q_learn(
    env: Any,
    q_settings: QSettings,
    gamma: float,
    seed: int | None,
    on_progress: Callable[[int], None] | None,
    stop_on_interrupt: bool,
) -> solvers.QLearningResult:
    """Q-learning through the sim's ``go()``, or the batch's, progress told every 100
    transitions."""
    learn = solvers.q_learning if isinstance(env, WalkerSim) else solvers.q_learning_batch
    return learn(
        env,
        q_settings.steps,
        gamma=gamma,
        seed=seed,
        on_progress=on_progress,
        progress_every=100,
        stop_on_interrupt=stop_on_interrupt,
        **q_settings.options(),
    )
