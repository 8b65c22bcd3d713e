"""What a body is, as data: :class:`Layout`, one definition per body that every layer reads.

A layout names the body's scene, its physical legs (each a set of joints with a foot and a pose
map, :class:`Leg`), which of them each leg of the table moves (the hexapod's tripods move three),
its root (the biped's planar rail, a planar root that can pitch, or a free joint), its camera,
its fall rule (:class:`FallRule`) and, where it has them, its statics. Everything the sim reads
by name (the sensors on the feet, the torso and the joints) is derived from it, once.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache
from importlib.resources import files
from pathlib import Path
from typing import Literal

import numpy as np

from mjwalker.core.errors import ModelNotFoundError
from mjwalker.lab import poses, table

Root = Literal["rail", "planar", "free"]
# The root joints of each kind: "rail" slides in x and z (no pitch), "planar" slides and pitches
# about y (DeepMind's planar walker), "free" is a free joint (the hexapod).
ROOT_JOINTS: dict[str, tuple[str, ...]] = {
    "rail": ("rootx", "rootz"),
    "planar": ("rootx", "rootz", "rooty"),
    "free": ("root",),
}


def model_dir() -> Path:
    """The folder with the package's scenes and pose maps: ``mjwalker/models`` in an installed
    package, or the top-level ``models/`` of a source checkout (and an editable install)."""
    installed = Path(str(files("mjwalker").joinpath("models")))
    source = Path(__file__).resolve().parents[2] / "models"
    for folder in (installed, source):
        if (folder / "scene.xml").is_file():
            return folder
    raise ModelNotFoundError(
        "cannot find models/scene.xml: reinstall mjwalker (pip install .) or run from its checkout"
    )


@dataclass(frozen=True)
class FallRule:
    """When a body is down: its torso origin below ``height`` (m), its torso touching the floor,
    or its torso tilted (rad) past ``tilt``."""

    height: float
    tilt: float

    def down(self, torso_z: float, torso_contact: bool = False, tilt: float = 0.0) -> bool:
        return torso_z < self.height or torso_contact or tilt > self.tilt


@dataclass(frozen=True)
class Leg:
    """A physical leg: its joints (each with a position servo of the same name), its foot (a
    geom, and a site of the same name for its touch sensor), the bodies whose mass
    ``leg_mass_scale`` scales, and the joint angles of its four poses."""

    name: str
    joints: tuple[str, ...]
    foot: str
    links: tuple[str, ...]
    shape: poses.Leg = poses.LINKED_LEG


def linked_leg(name: str) -> Leg:
    """The project's two-link leg named ``name``: joints NAME_hip and NAME_knee, links NAME_thigh
    and NAME_shin, foot NAME_foot."""
    joints, links = (f"{name}_hip", f"{name}_knee"), (f"{name}_thigh", f"{name}_shin")
    return Leg(name, joints, f"{name}_foot", links)


@dataclass(frozen=True)
class Layout:
    """One body: its scene, its legs, the table's legs made of them, its root, camera, fall rule
    and statics. ``compose``, where set, builds its model with ``mujoco.MjSpec`` (the hexapod
    from the biped's files, a pose map's body from the user's MJCF); ``scene`` is then the file
    it is written out as (or composed from); otherwise ``scene`` is loaded as it is."""

    name: str
    scene: str  # the MJCF scene: a file in mjwalker's models folder, or an absolute path
    legs: tuple[Leg, ...]
    groups: tuple[tuple[int, ...], ...]  # the physical legs (indices into legs) of each table leg
    leg_names: tuple[str, ...]  # the table legs', in order: "right", "left"; "tripod_a", ...
    root: Root
    camera: str  # the model's camera that films the body
    fall: FallRule
    # The viewer's tracking camera: distance (m) from the torso, azimuth and elevation (degrees);
    # by default looking along +y, the robot walking to the right.
    view: tuple[float, float, float] = (2.4, 90.0, -12.0)
    torso: str = "torso"  # the torso's body and its geom
    support_margin: Callable[[np.ndarray, np.ndarray], float] | None = None  # statics, if any
    compose: Callable[[], object] | None = field(default=None, compare=False)  # -> mujoco.MjSpec

    @property
    def scene_path(self) -> Path:
        """The scene's file: in the models folder, unless the layout names an absolute path."""
        return model_dir() / self.scene

    @property
    def free(self) -> bool:
        return self.root == "free"

    @property
    def n_legs(self) -> int:
        """Legs of the table: 2 gives the lab's 16 states and 4 actions."""
        return len(self.groups)

    @property
    def n_states(self) -> int:
        return table.n_states(self.n_legs)

    @property
    def n_actions(self) -> int:
        return 2 * self.n_legs

    @property
    def joints(self) -> list[str]:
        return [joint for leg in self.legs for joint in leg.joints]

    @property
    def leg_bodies(self) -> list[str]:
        return [link for leg in self.legs for link in leg.links]

    @property
    def feet(self) -> list[str]:
        return [leg.foot for leg in self.legs]

    @functools.cached_property  # read at every state reading: derived once per layout
    def joint_slices(self) -> tuple[slice, ...]:
        """Each physical leg's joints in :attr:`joints` (and so in a joint-angle reading)."""
        return _slices(tuple(len(leg.joints) for leg in self.legs))

    @property
    def sensors(self) -> list[str]:
        """The sensors the sim reads, by name: touch on each foot, the torso site's position and
        velocity, each leg joint's angle, speed and servo force, the torso's touch, each foot's
        velocity and spin, and a free torso's orientation and spin."""
        return [
            *(f"{foot}_touch" for foot in self.feet),
            "torso_pos",
            "torso_linvel",
            *(f"{joint}_{kind}" for kind in ("pos", "vel", "frc") for joint in self.joints),
            "torso_touch",
            *(f"{foot}_{kind}" for foot in self.feet for kind in ("linvel", "angvel")),
            *(("torso_quat", "torso_angvel") if self.free else ()),
        ]

    @property
    def elements(self) -> dict[str, list[str]]:
        """What the sim reads from a model by name; loading a model checks that it has them."""
        return {
            "joint": [*ROOT_JOINTS[self.root], *self.joints],
            "actuator": self.joints,
            "body": [self.torso],
            "geom": ["floor", self.torso, *self.feet],
            "sensor": self.sensors,
        }

    @property
    def trans(self) -> tuple[tuple[int, ...], ...]:
        return _tables(self.n_legs)[0]

    @property
    def moves(self) -> tuple[tuple[table.Move, ...], ...]:
        return _tables(self.n_legs)[1]

    @property
    def leg_moves(self) -> tuple[tuple[tuple[int, table.Pose, table.Pose], ...], ...]:
        return _tables(self.n_legs)[2]

    def leg_poses(self, table_poses: tuple[int, ...] | list[int]) -> list[int]:
        """Each physical leg's pose when the table legs are in ``table_poses``."""
        physical = [0] * len(self.legs)
        for pose, group in zip(table_poses, self.groups, strict=True):
            for leg in group:
                physical[leg] = int(pose)
        return physical

    def pose_targets(self, table_poses: tuple[int, ...] | list[int]) -> np.ndarray:
        """Every leg joint's target (in :attr:`joints` order) with the table legs in
        ``table_poses``."""
        physical = self.leg_poses(table_poses)
        return np.concatenate(
            [leg.shape.pose_targets(pose) for leg, pose in zip(self.legs, physical, strict=True)]
        )

    def physical_poses(self, joint_angles: np.ndarray) -> list[table.Pose]:
        """The pose each physical leg's joint angles read as."""
        return [
            leg.shape.pose_of(joint_angles[part])
            for leg, part in zip(self.legs, self.joint_slices, strict=True)
        ]

    def discretise(self, joint_angles: np.ndarray) -> int:
        """The table state of a joint-angle reading: each table leg reads as the pose its
        physical legs agree on, or, where they split, as the pose most of them are in (the
        first leg's on a three-way split)."""
        legs = self.physical_poses(np.asarray(joint_angles, dtype=float))
        return table.encode([_majority([legs[leg] for leg in group]) for group in self.groups])

    def split(self, joint_angles: np.ndarray) -> bool:
        """Whether the physical legs of a table leg (a tripod) read as different poses."""
        legs = self.physical_poses(np.asarray(joint_angles, dtype=float))
        return any(len({legs[leg] for leg in group}) > 1 for group in self.groups)


def _majority(legs: list[table.Pose]) -> table.Pose:
    return max(legs, key=legs.count)


@cache
def _slices(sizes: tuple[int, ...]) -> tuple[slice, ...]:
    ends = np.cumsum(sizes).tolist()
    return tuple(slice(end - size, end) for size, end in zip(sizes, ends, strict=True))


@cache
def _tables(n_legs: int) -> tuple:
    """The transition table, the moves and the leg moves of ``n_legs`` table legs, made once."""
    if n_legs == 2:
        return table.TRANS, table.MOVES, table.LEG_MOVES
    states, actions = range(table.n_states(n_legs)), range(2 * n_legs)
    return (
        table.transition_table(n_legs),
        table.move_table(n_legs),
        tuple(tuple(table.leg_move(s, a, n_legs) for a in actions) for s in states),
    )
