"""Leg poses as geometry, without MuJoCo: joint targets, easing, and reading angles back as states.

A leg's pose is set as a *leg angle* ``th`` (hip-to-foot line from the vertical, positive forward)
and a *knee bend* ``a``: with thigh and shin both ``LINK_LENGTH`` long, the joint targets
``hip = th + a`` and ``knee = -2a`` put the foot on that line, ``2 L cos(a)`` from the hip.
Back/forward poses have ``th = -/+ LEG_ANGLE``. An up leg has ``a = UP_BEND``; a down leg bends
just enough to keep the hip ``STAND_HEIGHT`` above its foot's centre (``down_bend``, from
``DOWN_BEND`` at ``th = +-LEG_ANGLE`` to 0.38 rad at ``th = 0``), so the torso glides level through
a stroke instead of vaulting over a stiff leg.

``discretise(joint_angles)`` maps any joint configuration to one of the 16 states: a leg is
*forward* when ``th > 0`` and *up* when ``a > UP_THRESHOLD``. :mod:`mjwalker.physics.sim` drives the
MuJoCo body with these targets and :mod:`mjwalker.lab.cartoon` draws the same geometry.

A body's legs are :data:`Leg` shapes: :class:`LinkedLeg` is this geometry (the biped's and the
hexapod's legs), :class:`MappedLeg` a leg a pose map gives as four joint vectors. Both give a
pose's targets, ease between poses (:func:`ease_schedule`) and read angles back as a pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from mjwalker.lab import table

LINK_LENGTH = 0.25  # m, thigh and shin alike (models/walker.xml)
FOOT_RADIUS = 0.03  # m (models/walker.xml)
LEG_ANGLE = 0.35  # rad, |th| of the back and forward poses
DOWN_BEND = 0.15  # rad, knee bend a of a down leg at th = +-LEG_ANGLE
UP_BEND = 0.8  # rad, knee bend a of an up leg: the foot rises about 0.13 m
UP_THRESHOLD = 0.55  # rad, a leg bent more than this is up (a down leg bends at most 0.38 rad)
# m, height of the hip over the centre of a down leg's foot (the foot's bottom is FOOT_RADIUS lower)
STAND_HEIGHT = 2 * LINK_LENGTH * math.cos(DOWN_BEND) * math.cos(LEG_ANGLE)


def down_bend(leg_angle: float) -> float:
    """The knee bend that keeps a down leg's hip at STAND_HEIGHT at this leg angle."""
    return math.acos(STAND_HEIGHT / (2 * LINK_LENGTH * math.cos(leg_angle)))


def knee_bend(leg_angle: float, up: float) -> float:
    """The knee bend ``a`` at a leg angle and an up-ness between 0 (down) and 1 (up)."""
    return down_bend(leg_angle) + up * (UP_BEND - down_bend(leg_angle))


def joint_targets(leg_angle: float, up: float) -> tuple[float, float]:
    """``(hip, knee)`` targets for a leg angle and an up-ness between 0 (down) and 1 (up)."""
    bend = knee_bend(leg_angle, up)
    return leg_angle + bend, -2.0 * bend


def pose_geometry(pose: int) -> tuple[float, float]:
    """``(leg angle, up-ness)`` of a pose."""
    pose = table.Pose(pose)
    return (LEG_ANGLE if pose.forward else -LEG_ANGLE), float(pose.up)


def pose_targets(pose: int) -> tuple[float, float]:
    """``(hip, knee)`` joint targets of a pose."""
    return joint_targets(*pose_geometry(pose))


def ease(fraction: np.ndarray) -> np.ndarray:
    """The cosine ramp from 0 to 1 over ``fraction`` 0..1 of an ease."""
    return 0.5 - 0.5 * np.cos(np.pi * fraction)


@dataclass(frozen=True)
class SlideDesign:
    """How a slide (a down leg sweeping while the other leg is down too) moves the sweeping leg.

    Both feet on the floor and the legs a closed chain: as the sweep changes the distance
    between the feet, one foot must slide over the floor. Which one is the design's choice:
    ``lift`` is the up-ness added through the sweep, ramped in and out over ``ramp`` of the ease
    (< 0 lengthens the leg, which presses its foot into the floor and takes the load; > 0 lifts
    it clear), and the leg sweeps only between ``sweep_start`` and ``sweep_end`` of the ease.
    """

    lift: float
    sweep_start: float = 0.0
    sweep_end: float = 1.0
    ramp: float = 0.15


SLIDE_DESIGNS: dict[str, SlideDesign] = {
    # The plain ease: the sweeping foot carries almost no load until it passes under the hip,
    # then catches the floor at the sweep's fastest and throws the body (docs/physics.md: The
    # slides).
    "sweep": SlideDesign(0.0),
    # The sweeping leg pushes like a stance leg and the other foot is dragged along.
    "press": SlideDesign(-0.1),
    # The sweeping foot is lifted a few mm, swept once clear, and lowered after the sweep.
    "skim": SlideDesign(0.1, 0.15, 0.85),
}
DEFAULT_SLIDE = "skim"


def leg_pose(hip: float, knee: float) -> table.Pose:
    """The pose a leg's ``(hip, knee)`` joint angles read as."""
    bend = -knee / 2.0
    leg_angle = hip - bend
    up = bend > UP_THRESHOLD
    if leg_angle > 0:
        return table.Pose.UP_FORWARD if up else table.Pose.DOWN_FORWARD
    return table.Pose.UP_BACK if up else table.Pose.DOWN_BACK


def discretise(joint_angles: np.ndarray | list[float]) -> int:
    """The table state of ``[right_hip, right_knee, left_hip, left_knee]`` joint angles (rad);
    a body's own is :meth:`mjwalker.bodies.layout.Layout.discretise`."""
    angles = np.asarray(joint_angles, dtype=float).reshape(-1, 2)
    return table.encode([leg_pose(hip, knee) for hip, knee in angles])


# -- legs as the table sees them -------------------------------------------------------------------


class LinkedLeg:
    """The project's two-link leg (this module's geometry): a pose is a leg angle and an
    up-ness, its joints ``(hip, knee)``."""

    n_joints = 2

    def pose_geometry(self, pose: int) -> tuple[float, float]:
        return pose_geometry(pose)

    def joint_targets(self, leg_angle: float, up: float) -> tuple[float, float]:
        return joint_targets(leg_angle, up)

    def pose_targets(self, pose: int) -> tuple[float, ...]:
        return pose_targets(pose)

    def pose_of(self, angles: np.ndarray) -> table.Pose:
        return leg_pose(angles[0], angles[1])

    def __reduce__(self) -> str:
        return "LINKED_LEG"  # the one instance, also after a pickle (layouts compare equal)


LINKED_LEG = LinkedLeg()


@dataclass(frozen=True)
class MappedLeg:
    """A leg whose four poses a pose map gives as joint angles (``targets[pose]``, rad, one per
    joint). Between them a pose is ``(forward, up)`` in 0..1 and its targets the bilinear blend
    of the four; an angle reading is the pose whose targets lie nearest."""

    targets: tuple[tuple[float, ...], ...]  # poses 0..3 (table.Pose), each one angle per joint

    @property
    def n_joints(self) -> int:
        return len(self.targets[0])

    def pose_geometry(self, pose: int) -> tuple[float, float]:
        pose = table.Pose(pose)
        return float(pose.forward), float(pose.up)

    def joint_targets(self, forward: float, up: float) -> tuple[float, ...]:
        t = np.asarray(self.targets)
        back = (1 - up) * t[table.Pose.DOWN_BACK] + up * t[table.Pose.UP_BACK]
        ahead = (1 - up) * t[table.Pose.DOWN_FORWARD] + up * t[table.Pose.UP_FORWARD]
        return tuple(((1 - forward) * back + forward * ahead).tolist())

    def pose_targets(self, pose: int) -> tuple[float, ...]:
        return self.targets[pose]

    def pose_of(self, angles: np.ndarray) -> table.Pose:
        distance = ((np.asarray(self.targets) - np.asarray(angles)) ** 2).sum(axis=1)
        return table.Pose(int(np.argmin(distance)))


Leg = LinkedLeg | MappedLeg


@cache
def ease_schedule(
    start_pose: int,
    end_pose: int,
    chunks: int,
    slide: SlideDesign | None = None,
    leg: Leg | None = None,
) -> np.ndarray:
    """``(chunks, n_joints)`` joint targets easing ``leg`` (default: the project's two-link leg)
    from one pose to another along a cosine ramp in its pose coordinates; ``slide``: as that
    design moves a sliding leg."""
    leg = LINKED_LEG if leg is None else leg
    (th0, up0), (th1, up1) = leg.pose_geometry(start_pose), leg.pose_geometry(end_pose)
    if slide is None or slide == SLIDE_DESIGNS["sweep"]:
        weights = 0.5 - 0.5 * np.cos(np.pi * np.arange(1, chunks + 1) / chunks)
        rows = [leg.joint_targets(th0 + (th1 - th0) * w, up0 + (up1 - up0) * w) for w in weights]
    else:
        fraction = np.arange(1, chunks + 1) / chunks
        sweeping = (fraction - slide.sweep_start) / (slide.sweep_end - slide.sweep_start)
        sweep = ease(np.clip(sweeping, 0, 1))
        ramp = ease(np.clip(np.minimum(fraction, 1.0 - fraction) / slide.ramp, 0, 1))
        rows = [
            leg.joint_targets(th0 + (th1 - th0) * w, up0 + (up1 - up0) * w + slide.lift * r)
            for w, r in zip(sweep, ramp, strict=True)
        ]
    schedule = np.array(rows)
    schedule.setflags(write=False)
    return schedule
