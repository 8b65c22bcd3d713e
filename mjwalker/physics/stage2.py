"""Stage 2: the hexapod one leg at a time, probed in physics against its statics-derived table.

``body="hexapod_legs"`` makes each of the hexapod's six legs a leg of the table: 4096 states and
12 actions (:func:`mjwalker.lab.table.transition_table` of six legs). :func:`probe` takes (state,
action) pairs from rest through a :class:`mjwalker.physics.batch.WalkerBatch`, each body taking all
the
actions of its states so that it settles each state once; :func:`compare` sets each probe against
:func:`mjwalker.physics.statics.derive`'s table: the next state, and whether it fell.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from mjwalker.bodies.hexapod import HEXAPOD_LEGS
from mjwalker.lab import table
from mjwalker.physics.batch import WalkerBatch
from mjwalker.physics.statics import StaticsTable

BODY = HEXAPOD_LEGS.name
EDGE = 0.015  # m: a margin closer to 0 than this is a knife edge (two feet in line with the centre)
ALL_PAIRS = [(s, a) for s in range(HEXAPOD_LEGS.n_states) for a in range(HEXAPOD_LEGS.n_actions)]


@dataclass(frozen=True)
class Probe:
    """One (state, action) taken from rest in physics."""

    state: int
    action: int
    next_state: int
    expected: int  # the table's next state
    split: bool
    stood: bool  # the body stood at rest before the action (not down)
    fell: bool
    fallen: bool
    dx: float  # m
    reward: float
    tilt: float  # rad, after the action
    torso_z: float  # m, after the action
    torso_contact: bool  # after the action
    rest_tilt: float  # rad, at rest before it
    rest_z: float  # m
    rest_contact: bool

    @classmethod
    def of(cls, state: int, action: int, moved, rest) -> Probe:
        """The probe of ``(state, action)``: its :class:`~mjwalker.physics.action.Transition`
        ``moved``, taken from ``rest`` (the body's :class:`~mjwalker.physics.measure.Reading`
        before it)."""
        return cls(
            state,
            action,
            moved.next_state,
            moved.expected,
            moved.split,
            not rest.down,
            moved.fell,
            moved.fallen,
            moved.dx,
            moved.reward,
            moved.tilt,
            moved.torso_z,
            moved.torso_contact,
            rest.tilt,
            rest.torso_z,
            rest.torso_contact,
        )


@dataclass(frozen=True)
class ProbeRun:
    probes: list[Probe]
    wall_s: float
    physics_steps: int  # actions' steps and the settling of each state
    nthread: int
    bodies: int

    @property
    def steps_per_s(self) -> float:
        return self.physics_steps / self.wall_s


def _probe_queue(walker, queue: list[tuple[int, int]]) -> list[Probe]:
    """Take each ``(state, action)`` of ``queue`` from rest on ``walker``, each state's rest
    read once."""
    found, rest = [], {}
    for state, action in queue:
        walker.reset(state)
        if state not in rest:
            rest[state] = walker.body.reading()
        walker.go(action)
        found.append(Probe.of(state, action, walker.last, rest[state]))
    return found


def _probe_rounds(batch, queues: list[list[tuple[int, int]]]) -> list[Probe]:
    """:func:`_probe_queue` of every body at once, in rounds: round ``r`` resets every body
    into the state of its ``r``-th pair and takes that pair's action (a body whose queue is
    done takes its last pair again, unrecorded). ``batch`` has ``reset``, ``go``, ``readings``
    (each body's reading at rest) and ``transitions`` (each body's last action), as
    :class:`mjwalker.warp.WarpBatch` has."""
    found: list[Probe] = []
    for r in range(max(len(queue) for queue in queues)):
        taken = [queue[min(r, len(queue) - 1)] for queue in queues]
        batch.reset([state for state, _ in taken])
        rests = batch.readings
        batch.go([action for _, action in taken])
        for i, moved in enumerate(batch.transitions):
            if r < len(queues[i]):
                found.append(Probe.of(*taken[i], moved, rests[i]))
    return found


def probe(
    pairs: Sequence[tuple[int, int]] | None = None,
    *,
    nthread: int = 2,
    bodies: int = 64,
    batch: Callable[..., Any] | None = None,
    **settings: object,
) -> ProbeRun:
    """Take each of ``pairs`` (default: all 49,152) once from rest, ``bodies`` at a time on
    ``nthread`` threads; each body takes every pair of its states, and settles each state once.

    ``batch(bodies, nthread=, body=, **settings)`` makes the bodies in place of a WalkerBatch:
    :class:`mjwalker.warp.WarpBatch` (``scripts/hexapod_stage2.py probe --engine warp``), whose
    bodies take their pairs in rounds, all at once (:func:`_probe_rounds`); each state's rest
    is the C engine's either way."""
    pairs = ALL_PAIRS if pairs is None else [(int(s), int(a)) for s, a in pairs]
    by_state: dict[int, list[int]] = {}
    for state, action in pairs:
        by_state.setdefault(state, []).append(action)
    states = sorted(by_state)
    bodies = max(1, min(bodies, len(states)))
    # body i takes states i, i + bodies, ...; each of its rounds is one action of one state
    queues = [[(s, a) for s in states[i::bodies] for a in by_state[s]] for i in range(bodies)]
    probes: list[Probe] = []
    start = time.perf_counter()
    if batch is not None:
        with batch(bodies, nthread=nthread, body=BODY, **settings) as made:
            settle_steps = round(0.5 / made.sims[0].model.opt.timestep)
            n_substeps = made.sims[0].n_substeps
            probes.extend(_probe_rounds(made, queues))
    else:
        with WalkerBatch(bodies, nthread=nthread, body=BODY, **settings) as batch:
            settle_steps = round(0.5 / batch.sims[0].model.opt.timestep)
            n_substeps = batch.sims[0].n_substeps

            def run(i: int, walker) -> list[Probe]:
                return _probe_queue(walker, queues[i])

            for found in batch.each(run):
                probes.extend(found)
    wall = time.perf_counter() - start
    steps = len(pairs) * n_substeps + len(states) * settle_steps
    probes.sort(key=lambda p: (p.state, p.action))
    return ProbeRun(probes, wall, steps, nthread, bodies)


def judged(p: Probe, fall_tilt: float = HEXAPOD_LEGS.fall.tilt) -> Probe:
    """``p`` with its standing and fall read again by the down rule with another tilt threshold:
    the rule reads the body, it does not move it, so this is what a probe with that threshold
    would have found."""

    rule = replace(HEXAPOD_LEGS.fall, tilt=fall_tilt)
    stood = not rule.down(p.rest_z, p.rest_contact, p.rest_tilt)
    fallen = rule.down(p.torso_z, p.torso_contact, p.tilt)
    fell = stood and fallen
    reward = p.reward + (1.0 if p.fell else 0.0) - (1.0 if fell else 0.0)  # fall_penalty 1
    return replace(p, stood=stood, fallen=fallen, fell=fell, reward=reward)


def agrees(p: Probe, derived: StaticsTable) -> bool:
    """The probe reached the table's next state and fell exactly where statics says."""
    return (
        p.next_state == derived.trans[p.state][p.action]
        and not p.split
        and p.fell == bool(derived.falls[p.state, p.action])
    )


def compare(run: ProbeRun, derived: StaticsTable) -> dict:
    """Agreement of the probes with the statics-derived table, and where it fails."""
    failures: Counter = Counter()
    examples: dict[str, list] = {}
    agree = 0
    for p in run.probes:
        if agrees(p, derived):
            agree += 1
            continue
        predicted = bool(derived.falls[p.state, p.action])
        if p.next_state != p.expected or p.split:
            kind = "state"
        elif predicted:
            kind = "statics falls, physics stands"
        elif not derived.standing[p.state] and p.stood:
            kind = "statics: tipped at rest, physics stood, then fell"
        else:
            kind = "statics stands, physics falls"
        margin = float(derived.action_margin[p.state, p.action])
        near = (
            "near an edge"
            if abs(margin) < 0.01 or abs(derived.rest_margin[p.state]) < 0.01
            else "clear"
        )
        failures[f"{kind} ({near})"] += 1
        examples.setdefault(kind, []).append(
            {**asdict(p), "move": table.classify(p.state, p.action, 6).value, "margin": margin}
        )
    rest_agree = sum(
        1 for p in run.probes if p.action == 0 and p.stood == bool(derived.standing[p.state])
    )
    rest_total = sum(1 for p in run.probes if p.action == 0)
    return {
        "pairs": len(run.probes),
        "agree": agree,
        "agreement": agree / len(run.probes) if run.probes else float("nan"),
        "failures": dict(failures),
        "examples": {kind: rows[:5] for kind, rows in examples.items()},
        "rest_states_agree": rest_agree,
        "rest_states": rest_total,
        "statics_falls": int(sum(bool(derived.falls[p.state, p.action]) for p in run.probes)),
        "physics_falls": int(sum(p.fell for p in run.probes)),
        "wall_s": run.wall_s,
        "physics_steps": run.physics_steps,
        "steps_per_s": run.steps_per_s,
        "nthread": run.nthread,
        "bodies": run.bodies,
    }


def identified(run: ProbeRun) -> tuple[np.ndarray, np.ndarray]:
    """The (4096, 12) next states and rewards the probes measured (every pair probed).

    A state the body cannot stand in is where a walk ends, as a Gymnasium episode ends on a fall:
    it is absorbing, with no reward. Its probes measure nothing of walking: the body is still
    tipping over from the settling when the action starts, and the hips that the tumble carries
    0.18 m along would make lying on one's side the fastest gait."""
    n_states, n_actions = HEXAPOD_LEGS.n_states, HEXAPOD_LEGS.n_actions
    trans = np.tile(np.arange(n_states)[:, None], (1, n_actions))
    rew = np.zeros((n_states, n_actions))
    for p in run.probes:
        if p.stood:
            trans[p.state, p.action] = p.next_state
            rew[p.state, p.action] = p.reward
    return trans, rew
