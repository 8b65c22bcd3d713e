"""Learning in physics from a model: probe the sim, build its tables, solve them.

``probe(walker, nthread)`` takes every (state, action) once from rest, each pair a body of one
:class:`mjwalker.physics.batch.WalkerBatch` (bit-identical to resetting and acting one pair at a
time,
see :func:`mjwalker.physics.trials.check`). ``identify(walker)`` turns the probes into transition
and reward
tables, solves them with policy iteration, and then corrects the rewards by walking: the sim is not
exactly Markov in the 16 states (what an action does depends on how the body got there), so the
rewards seen while walking the current policy replace the from-rest probes of those pairs.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from mjwalker.core import validate
from mjwalker.core.closing import Closing
from mjwalker.lab import solvers, table
from mjwalker.lab.settings import GAMMA, WALK_START
from mjwalker.physics.action import Transition, describe
from mjwalker.physics.batch import WalkerBatch
from mjwalker.physics.measure import ActionPhysics, Reading
from mjwalker.physics.sim import WalkerSim
from mjwalker.physics.trials import CheckRow

ALL_PAIRS = [(s, a) for s in range(table.N_STATES) for a in range(table.N_ACTIONS)]


class BatchProber(Closing):
    """Probes (state, action) pairs from rest, each pair a body of one
    :class:`mjwalker.physics.batch.WalkerBatch` of the walker's twins (its scene and settings).

    The probes are the batch's own stepping (each body reset into its state and acting
    natively, ``nthread`` threads at once), each described by
    :func:`mjwalker.physics.action.describe`
    as ``WalkerSim.go`` describes an action, and read in pair order with the walker's
    ``read_state``, so that its reading noise is drawn as :func:`mjwalker.physics.trials.check`
    draws it.
    The batch is made on the first probe, with a body per pair, and grows when more are asked.
    """

    def __init__(self, walker: WalkerSim, nthread: int = 1):
        self.walker = walker
        self.nthread = validate.integer(nthread, "nthread", 1, 64)
        self._batch: WalkerBatch | None = None

    def close(self) -> None:
        if self._batch is not None:
            self._batch.close()

    def probe(self, pairs: list[tuple[int, int]] | None = None) -> list[CheckRow]:
        """Take each pair once from rest; the rows match :func:`mjwalker.physics.trials.check`'s.
        The
        walker is left at rest in its start state."""
        pairs = (
            ALL_PAIRS
            if pairs is None
            else [(validate.state(s), validate.action(a)) for s, a in pairs]
        )
        probed = self._bodies(len(pairs)).lent_each(
            lambda i, body: _probed(body, pairs[i]) if i < len(pairs) else None
        )
        walker = self.walker
        walker.reset()
        return [
            CheckRow.of(
                describe(
                    *pair,
                    before,
                    after,
                    walker.read_state(after.joint_angles),
                    _physics(moved),
                    walker.settings,
                )
            )
            for pair, (before, after, moved) in zip(pairs, probed, strict=False)
        ]

    def _bodies(self, n: int) -> WalkerBatch:
        if self._batch is None or self._batch.n < n:
            self.close()
            walker = self.walker
            self._batch = WalkerBatch(
                n,
                nthread=self.nthread,
                seed=0,  # draws only the bodies' own reading noise, which the probes do not read
                model_path=walker.model_path,
                **asdict(walker.settings),
            )
        return self._batch


def _probed(body: WalkerSim, pair: tuple[int, int]) -> tuple[Reading, Reading, Transition]:
    """The readings of ``body`` at rest in the pair's state and after its action, and the
    action's transition."""
    state, action = pair
    body.reset(state)
    before = body.body.reading()
    body.go(action)
    return before, body.body.reading(), body.last


def _physics(moved: Transition) -> ActionPhysics:
    """A transition's physics figures."""
    return ActionPhysics(moved.energy, moved.flight, moved.peak_accel, moved.slip)


def probe(
    walker: WalkerSim, pairs: list[tuple[int, int]] | None = None, nthread: int = 1
) -> list[CheckRow]:
    """Take each (state, action) once from rest, all in one batch (:class:`BatchProber`)."""
    with BatchProber(walker, nthread) as prober:
        return prober.probe(pairs)


@dataclass
class Identification:
    trans: np.ndarray  # (16, 4) next states seen in the sim
    rew: np.ndarray  # (16, 4) rewards, as the sim's settings weigh them (body.reward_terms)
    policy: np.ndarray
    value: np.ndarray
    steps: int  # sim actions used: probes plus walking
    probed_rew: np.ndarray  # the rewards from rest, before walking corrected them
    walked_pairs: list[tuple[int, int]] = field(default_factory=list)

    def differences(self) -> dict:
        """How the identified model differs from the abstract table."""
        trans = [
            (s, a, int(self.trans[s, a]))
            for s, a in ALL_PAIRS
            if self.trans[s, a] != table.TRANS[s][a]
        ]
        by_move: dict[str, list[float]] = {}
        for s, a in ALL_PAIRS:
            by_move.setdefault(table.classify(s, a).value, []).append(float(self.rew[s, a]))
        rewards = {
            move: {"min": min(v), "mean": float(np.mean(v)), "max": max(v)}
            for move, v in by_move.items()
        }
        walked = {
            f"{s},{a}": {
                "from_rest": float(self.probed_rew[s, a]),
                "walking": float(self.rew[s, a]),
            }
            for s, a in self.walked_pairs
        }
        return {"transitions": trans, "rewards_by_move": rewards, "walking_corrections": walked}


def identify(
    walker: WalkerSim,
    *,
    gamma: float = GAMMA,
    walk_budget: int = 64,
    chunk: int = 16,
    nthread: int = 1,
) -> Identification:
    """Probe all 64 pairs from rest, solve, then walk the policy ``walk_budget`` transitions
    continuously (re-solving every ``chunk``), replacing the rewards of walked pairs by their mean
    while walking."""
    gamma = validate.gamma(gamma)
    walk_budget = validate.integer(walk_budget, "walk_budget", 0)
    chunk = validate.positive_int(chunk, "chunk")
    rows = probe(walker, nthread=nthread)
    trans = np.array([r.next_state for r in rows]).reshape(table.N_STATES, table.N_ACTIONS)
    rew = np.array([r.reward for r in rows]).reshape(trans.shape)
    probed = rew.copy()
    policy, value = solvers.policy_iteration(trans, rew, gamma)
    seen: dict[tuple[int, int], list[float]] = {}
    state = walker.reset(solvers.gait_cycle(policy, trans, WALK_START).cycle[0])
    walked = 0
    while walked < walk_budget:
        for _ in range(min(chunk, walk_budget - walked)):
            action = int(policy[state])
            next_state, earned = walker.go(action)
            seen.setdefault((state, action), []).append(earned)
            trans[state, action] = next_state
            state = next_state
            walked += 1
        for pair, rewards in seen.items():
            rew[pair] = np.mean(rewards)
        policy, value = solvers.policy_iteration(trans, rew, gamma)
    return Identification(trans, rew, policy, value, len(rows) + walked, probed, sorted(seen))
