"""Learning in physics from a model: probe the sim, build its tables, solve them.

``probe(walker, nthread)`` takes every (state, action) once from rest, batched through
``mujoco.rollout`` (bit-identical to resetting and acting one pair at a time, see
:func:`mjwalker.trials.check`). ``identify(walker)`` turns the probes into transition and reward
tables, solves them with policy iteration, and then corrects the rewards by walking: the sim is not
exactly Markov in the 16 states (what an action does depends on how the body got there), so the
rewards seen while walking the current policy replace the from-rest probes of those pairs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
from mujoco import rollout

from mjwalker import solvers, table, validate
from mjwalker.body import Body, Reading, action_controls, action_physics, describe
from mjwalker.settings import GAMMA, WALK_START
from mjwalker.sim import WalkerSim
from mjwalker.trials import CheckRow

ALL_PAIRS = [(s, a) for s in range(table.N_STATES) for a in range(table.N_ACTIONS)]
FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


class BatchProber:
    """Probes (state, action) pairs from rest in batches through ``mujoco.rollout``.

    Everything that does not change between batches (rest states, warm starts, controls, one
    MjData per thread, the thread pool) is made once, so a batch is almost all stepping. Each
    probe is described by :func:`mjwalker.body.describe` from the readings before and after it,
    as ``WalkerSim.go`` describes an action.
    """

    def __init__(self, walker: WalkerSim, nthread: int = 1):
        self.walker = walker
        self.nthread = validate.integer(nthread, "nthread", 1, 64)
        self._datas = [mujoco.MjData(walker.model) for _ in range(self.nthread)]
        self._runner = rollout.Rollout(nthread=self.nthread)
        self._starts: dict[int, tuple[np.ndarray, np.ndarray, Reading]] = {}
        self._controls: dict[tuple[int, int], np.ndarray] = {}
        self._end = Body(walker.model, mujoco.MjData(walker.model))  # reads a probe's end state

    def close(self) -> None:
        self._runner.close()

    def __enter__(self) -> BatchProber:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _start(self, state: int) -> tuple[np.ndarray, np.ndarray, Reading]:
        """The full physics state, warm start and reading of the body at rest in ``state``."""
        if state not in self._starts:
            walker = self.walker
            walker.reset(state)
            full = np.empty(mujoco.mj_stateSize(walker.model, FULL))
            mujoco.mj_getState(walker.model, walker.data, full, FULL)
            self._starts[state] = (full, walker.data.qacc_warmstart.copy(), walker.body.reading())
            walker.reset()
        return self._starts[state]

    def _control(self, pair: tuple[int, int]) -> np.ndarray:
        if pair not in self._controls:
            self._controls[pair] = action_controls(
                self.walker.body, *pair, self.walker.steps, self.walker.settings.slide
            )
        return self._controls[pair]

    def probe(self, pairs: list[tuple[int, int]] | None = None) -> list[CheckRow]:
        """Take each pair once from rest; the rows match :func:`mjwalker.trials.check`'s."""
        pairs = (
            ALL_PAIRS
            if pairs is None
            else [(validate.state(s), validate.action(a)) for s, a in pairs]
        )
        starts = [self._start(s) for s, _ in pairs]
        states, logs = self._runner.rollout(
            self.walker.model,
            self._datas,
            np.array([start[0] for start in starts]),
            np.array([self._control(pair) for pair in pairs]),
            initial_warmstart=np.array([start[1] for start in starts]),
        )
        return [
            self._row(pair, start[2], end, log)
            for pair, start, end, log in zip(pairs, starts, states[:, -1], logs, strict=True)
        ]

    def _row(
        self, pair: tuple[int, int], before: Reading, end: np.ndarray, log: np.ndarray
    ) -> CheckRow:
        body = self._end
        mujoco.mj_setState(body.model, body.data, end, FULL)
        mujoco.mj_forward(body.model, body.data)  # the contacts of the end state
        after = body.reading()
        next_state = self.walker.read_state(after.joint_angles)
        physics = action_physics(body, log)
        return CheckRow.of(
            describe(*pair, before, after, next_state, physics, self.walker.settings)
        )


def probe(
    walker: WalkerSim, pairs: list[tuple[int, int]] | None = None, nthread: int = 1
) -> list[CheckRow]:
    """Take each (state, action) once from rest, all in one ``mujoco.rollout`` batch."""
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
