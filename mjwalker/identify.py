"""Learning in physics from a model: probe the sim, build its tables, solve them.

``probe(sim, nthread)`` takes every (state, action) once from rest, batched through
``mujoco.rollout`` (bit-identical to resetting and acting one pair at a time, see
:func:`mjwalker.trials.check`). ``identify(sim)`` turns the probes into transition and reward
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
from mjwalker.sim import WalkerSim, discretise, ease_schedule, pose_targets
from mjwalker.trials import CheckRow

ALL_PAIRS = [(s, a) for s in range(table.N_STATES) for a in range(table.N_ACTIONS)]
FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


def _controls(sim: WalkerSim, state: int, action: int) -> np.ndarray:
    """``(n_substeps, nu)`` actuator targets of one action, as ``WalkerSim.go`` sets them."""
    poses = list(table.decode(state))
    leg = action // 2
    end_pose = table.decode(table.TRANS[state][action])[leg]
    targets = np.concatenate([pose_targets(pose) for pose in poses])
    ease_substeps, hold_substeps = sim._substeps
    rows = []
    for chunk in [*ease_schedule(poses[leg], end_pose), None]:
        if chunk is not None:
            targets[2 * leg : 2 * leg + 2] = chunk
        rows.extend([targets.copy()] * (ease_substeps if chunk is not None else hold_substeps))
    controls = np.array(rows)
    order = [sim.model.actuator(f"{leg}_{part}").id for leg in table.LEG_NAMES
             for part in ("hip", "knee")]  # fmt: skip
    return controls[:, np.argsort(order)]


def probe(
    sim: WalkerSim, pairs: list[tuple[int, int]] | None = None, nthread: int = 1
) -> list[CheckRow]:
    """Take each (state, action) once from rest, all in one ``mujoco.rollout`` batch."""
    pairs = (
        ALL_PAIRS if pairs is None else [(validate.state(s), validate.action(a)) for s, a in pairs]
    )
    nthread = validate.integer(nthread, "nthread", 1, 64)
    model, data = sim.model, sim.data
    start_states, warmstarts, was_down = {}, {}, {}
    for state in {s for s, _ in pairs}:
        sim.reset(state)
        start_states[state] = np.empty(mujoco.mj_stateSize(model, FULL))
        mujoco.mj_getState(model, data, start_states[state], FULL)
        warmstarts[state] = data.qacc_warmstart.copy()
        was_down[state] = sim.body.is_down()
    initial = np.array([start_states[s] for s, _ in pairs])
    controls = np.array([_controls(sim, s, a) for s, a in pairs])
    with rollout.Rollout(nthread=nthread) as runner:
        final = runner.rollout(
            model, [mujoco.MjData(model) for _ in range(nthread)], initial, controls,
            initial_warmstart=np.array([warmstarts[s] for s, _ in pairs]),
        )[0][:, -1]  # fmt: skip
    rows = []
    for (state, action), start, end in zip(pairs, initial, final, strict=True):
        mujoco.mj_setState(model, data, end, FULL)
        mujoco.mj_forward(model, data)
        fell = sim.body.is_down() and not was_down[state]
        dx = sim.body.torso_x() - start[1 + model.jnt_qposadr[model.joint("rootx").id]]
        rows.append(CheckRow(state, action, table.classify(state, action).value,
                             table.TRANS[state][action], discretise(sim.body.joint_angles()),
                             float(dx), fell))  # fmt: skip
    sim.reset()
    return rows


@dataclass
class Identification:
    trans: np.ndarray  # (16, 4) next states seen in the sim
    rew: np.ndarray  # (16, 4) rewards: displacement (m) minus the fall penalty
    policy: np.ndarray
    value: np.ndarray
    transitions: int  # sim transitions used: probes plus walking
    probed_rew: np.ndarray  # the rewards from rest, before walking corrected them
    walked_pairs: list[tuple[int, int]] = field(default_factory=list)

    def differences(self) -> dict:
        """How the identified model differs from the abstract table."""
        trans = [(s, a, int(self.trans[s, a])) for s, a in ALL_PAIRS
                 if self.trans[s, a] != table.TRANS[s][a]]  # fmt: skip
        by_move: dict[str, list[float]] = {}
        for s, a in ALL_PAIRS:
            by_move.setdefault(table.classify(s, a).value, []).append(float(self.rew[s, a]))
        rewards = {move: {"min": min(v), "mean": float(np.mean(v)), "max": max(v)}
                   for move, v in by_move.items()}  # fmt: skip
        walked = {f"{s},{a}": {"from_rest": float(self.probed_rew[s, a]),
                               "walking": float(self.rew[s, a])}
                  for s, a in self.walked_pairs}  # fmt: skip
        return {"transitions": trans, "rewards_by_move": rewards, "walking_corrections": walked}


def identify(
    sim: WalkerSim, *, gamma: float = 0.9, walk_budget: int = 64, chunk: int = 16,
    nthread: int = 1,
) -> Identification:  # fmt: skip
    """Probe all 64 pairs from rest, solve, then walk the policy ``walk_budget`` transitions
    continuously (re-solving every ``chunk``), replacing the rewards of walked pairs by their mean
    while walking."""
    gamma = validate.gamma(gamma)
    walk_budget = validate.integer(walk_budget, "walk_budget", 0)
    chunk = validate.positive_int(chunk, "chunk")
    rows = probe(sim, nthread=nthread)
    trans = np.array([r.sim for r in rows]).reshape(table.N_STATES, table.N_ACTIONS)
    rew = np.array([r.dx - (sim.fall_penalty if r.fell else 0.0) for r in rows]).reshape(
        trans.shape
    )
    probed = rew.copy()
    policy, value = solvers.policy_iteration(trans, rew, gamma)
    seen: dict[tuple[int, int], list[float]] = {}
    state = sim.reset(solvers.gait_cycle(policy, trans, 1).cycle[0])
    walked = 0
    while walked < walk_budget:
        for _ in range(min(chunk, walk_budget - walked)):
            action = int(policy[state])
            next_state, reward = sim.go(action)
            seen.setdefault((state, action), []).append(reward)
            trans[state, action] = next_state
            state = next_state
            walked += 1
        for pair, rewards in seen.items():
            rew[pair] = np.mean(rewards)
        policy, value = solvers.policy_iteration(trans, rew, gamma)
    return Identification(trans, rew, policy, value, len(rows) + walked, probed, sorted(seen))
