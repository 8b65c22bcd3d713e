"""The fall rule of a many-legged body from statics: stage 2, the hexapod one leg at a time.

With each of the hexapod's six legs a leg of the table (``body="hexapod_legs"``: 4096 states, 12
actions), the table's own fall rule (a fall only when no leg is left down,
:func:`mjwalker.lab.table.classify`) no longer says what falls: a body on two feet, or on three in a
line, tips over. Statics says what does: a body at rest stands while its centre of mass lies inside
the support polygon of its down feet, and an action *falls* when, anywhere along it, the centre of
mass comes within ``margin`` of that polygon's edge (or leaves it) from a state that stood.

Along an action a lifted leg stops carrying the body as it starts, and a lowered foot lands only
at the end; a down leg that sweeps while others are down (a slide) is skimmed a few millimetres
clear of the floor (:data:`mjwalker.lab.poses.SLIDE_DESIGNS`), so near that a tip lands on it: it
supports the body where the sweep carries it. So the support is the feet of the down legs but a
lifted one, each where its pose puts it under a level torso at the standing height; the centre of
mass moves with the moving leg along its joint-target schedule
(:func:`mjwalker.lab.poses.ease_schedule`), computed by MuJoCo's kinematics. :func:`derive` makes
the table; the physics probes of ``scripts/hexapod_stage2.py`` check it.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from mjwalker.bodies.hexapod import HEXAPOD_LEGS
from mjwalker.bodies.layout import Layout
from mjwalker.lab import poses, table
from mjwalker.physics.action import slide_of
from mjwalker.physics.measure import Body

# m, how far inside the support polygon the centre of mass must stay for the body to stand, set
# against the 49,152 probes (docs/physics.md: Beyond the rail): 0, 10 or 20 mm agree on 99.6% of
# them (no support edge lies within 20 mm of the centre of mass) and 30 mm on 97.1%.
MARGIN = 0.01
SAMPLES = 9  # points along an action at which the centre of mass is checked


@dataclass(frozen=True)
class StaticsTable:
    """The statics-derived table of a body whose table legs are single legs."""

    margin: float  # m, the MARGIN it was derived with
    rest_margin: np.ndarray  # (n_states,) m, the centre of mass's margin at rest in each state
    action_margin: np.ndarray  # (n_states, n_actions) m, its smallest margin along each action
    standing: np.ndarray  # (n_states,) bool: the body stands at rest in the state
    falls: np.ndarray  # (n_states, n_actions) bool: the action falls (from a standing state)
    trans: tuple[tuple[int, ...], ...]  # the poses' transition table (the table's)


class _Stance:
    """The body's centre of mass ``(x, y)`` and each foot's ``(n, 2)`` with the torso level at
    the origin and the legs at given joint angles, by MuJoCo's kinematics."""

    def __init__(self, body: Body):
        model, data = body.model, body.data
        self.model, self.data, self.torso = model, data, model.body("torso").id
        data.qpos[:] = model.qpos0
        data.qpos[body.rootx : body.rootz + 1] = 0.0
        data.qpos[body.root_quat] = (1.0, 0.0, 0.0, 0.0)
        # only the legs' angles change from here on (kinematics reads qpos, never writes it)
        self.qpos, self.legs, self.feet = data.qpos, body.leg_qpos, body.feet
        self.com, self.feet_xy = data.subtree_com, data.geom_xpos

    def __call__(self, joint_angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self.qpos[self.legs] = joint_angles
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        return self.com[self.torso, :2].copy(), self.feet_xy[self.feet, :2]


def derive(
    model: mujoco.MjModel,
    margin: float = MARGIN,
    plan: Layout = HEXAPOD_LEGS,
    slide: str = poses.DEFAULT_SLIDE,
) -> StaticsTable:
    """The statics-derived table of ``model`` (the hexapod) with each leg on its own."""
    stance = _Stance(Body(model, mujoco.MjData(model), plan))
    n_legs = plan.n_legs
    n_states, n_actions = plan.n_states, plan.n_actions
    rest = np.full(n_states, -np.inf)
    along = np.full((n_states, n_actions), -np.inf)
    shape, margin_of = plan.legs[0].shape, plan.support_margin
    targets = {pose: shape.pose_targets(pose) for pose in table.Pose}
    schedules: dict[tuple, np.ndarray] = {}  # a leg's move, by its start, end and slide
    for state in range(n_states):
        legs = table.decode(state, n_legs)
        down = [leg for leg, pose in enumerate(legs) if not pose.up]
        angles = np.concatenate([targets[pose] for pose in legs])
        com, feet = stance(angles)
        rest[state] = margin_of(com, feet[down])
        for action in range(n_actions):
            leg, start, end = plan.leg_moves[state][action]
            sliding = plan.moves[state][action] is table.Move.SLIDE
            support = [other for other in down if other != leg or sliding]
            if len(support) < 3:
                continue  # -inf: no polygon without the moving leg
            if (start, end, sliding) not in schedules:
                design = slide_of(state, action, slide, plan.moves)
                schedule = poses.ease_schedule(start, end, SAMPLES, design, shape)
                schedules[start, end, sliding] = schedule
            worst = margin_of(com, feet[support])  # the action's start: the state at rest
            moved, joints = angles.copy(), plan.joint_slices[leg]
            for point in schedules[start, end, sliding]:
                moved[joints] = point
                com_t, feet_t = stance(moved)
                worst = min(worst, margin_of(com_t, feet_t[support]))
            along[state, action] = worst
    standing = rest >= margin
    falls = standing[:, None] & (along < margin)
    return StaticsTable(margin, rest, along, standing, falls, plan.trans)
