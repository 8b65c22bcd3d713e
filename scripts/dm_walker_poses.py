"""Design DeepMind's planar walker's poses, and measure each design with the lab's instruments.

    python scripts/dm_walker_poses.py                  # the shipped design (models/dm_walker.toml)
    python scripts/dm_walker_poses.py --design lab     # the biped's +-0.35 rad leg angles
    python scripts/dm_walker_poses.py --design high    # the shipped stroke, a 0.15 m lift
    python scripts/dm_walker_poses.py --back -0.08 --forward 0.04 --lift 0.1   # any design

A design places each pose's ankle relative to the hip (x forward; the down poses 0.9347 m below
it, the up poses ``lift`` higher and ``up_shift`` further forward), solves the two-link leg for
it (hip to knee 0.45 m, knee to ankle 0.50 m) and keeps the foot flat (ankle = -(hip + knee)).
It writes the pose map beside the shipped one's settings, then reports the 64-pair check, the
crouch's rest (states 5, 6, 9, 10: pitch and whether it holds for 2 s), each move's worst flight
and peak, and 20 cycles of the table's walk. docs/bodies.md: Your own body, DeepMind's planar
walker.
"""

from __future__ import annotations

import argparse
import math
import re
import tempfile
from pathlib import Path

import mujoco

from mjwalker.bodies.layout import model_dir
from mjwalker.physics import trials
from mjwalker.physics.sim import WalkerSim

THIGH, SHIN = 0.45, 0.50  # m, hip to knee and knee to ankle (dm_control's suite/walker.xml)
DEPTH = 0.9347  # m, a down foot's ankle below the hip: the shipped design's standing height
LAB_ANGLE = 0.35  # rad, the biped's leg angle
DESIGNS = {  # (back x, forward x, lift, up_shift), m
    "shipped": (-0.06, 0.0, 0.095, 0.03),
    "lab": (-DEPTH * math.tan(LAB_ANGLE), DEPTH * math.tan(LAB_ANGLE), 0.095, 0.0),
    "high": (-0.06, 0.0, 0.15, 0.0),
}
CROUCH = (5, 6, 9, 10)


def leg_angles(x: float, depth: float) -> list[float]:
    """(hip, knee, ankle), rad, that put the ankle ``x`` ahead of the hip and ``depth`` below it,
    the knee folded back and the foot flat."""
    cos_knee = (x * x + depth * depth - THIGH**2 - SHIN**2) / (2 * THIGH * SHIN)
    knee = -math.acos(max(-1.0, min(1.0, cos_knee)))
    hip = math.atan2(x, depth) - math.atan2(SHIN * math.sin(knee), THIGH + SHIN * math.cos(knee))
    return [round(hip, 4), round(knee, 4), round(-(hip + knee), 4)]


def pose_map(back: float, forward: float, lift: float, up_shift: float, folder: Path) -> Path:
    """The shipped pose map with this design's poses, written into ``folder``."""
    poses = {
        "down_back": leg_angles(back, DEPTH),
        "up_back": leg_angles(back + up_shift, DEPTH - lift),
        "up_forward": leg_angles(forward + up_shift, DEPTH - lift),
        "down_forward": leg_angles(forward, DEPTH),
    }
    text = (model_dir() / "dm_walker.toml").read_text()
    for pose, angles in poses.items():
        text = re.sub(rf"^{pose} = \[.*\]$", f"{pose} = {angles}", text, flags=re.M)
    path = folder / f"dm_walker_{back:+.3f}_{forward:+.3f}_{lift:.3f}_{up_shift:+.3f}.toml"
    path.write_text(text)
    return path


def crouch_rest(walker: WalkerSim, state: int, seconds: float = 2.0) -> tuple[float, float]:
    """The torso's pitch at rest in ``state`` and its largest over ``seconds`` more, rad."""
    walker.reset(state)
    pitch, largest = walker.body.reading().pitch, 0.0
    for _ in range(20):
        mujoco.mj_step(walker.model, walker.data, round(seconds / 20 / walker.model.opt.timestep))
        largest = max(largest, abs(walker.body.orientation()[1]))
    return pitch, largest


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design", choices=DESIGNS, default="shipped")
    for name in ("back", "forward", "lift", "up-shift"):
        parser.add_argument(f"--{name}", type=float, help="m (default: the design's)")
    args = parser.parse_args()
    design = dict(zip(("back", "forward", "lift", "up_shift"), DESIGNS[args.design], strict=True))
    design |= {k: v for k, v in vars(args).items() if k in design and v is not None}
    print("design (m):", ", ".join(f"{k} {v:+.4f}" for k, v in design.items()))
    with tempfile.TemporaryDirectory() as folder:
        walker = WalkerSim(body=str(pose_map(**design, folder=Path(folder))), seed=0)
        for state in CROUCH:
            pitch, largest = crouch_rest(walker, state)
            print(f"crouch {state}: pitch {pitch:+.3f} rad at rest, at most {largest:.3f} in 2 s")
        rows = trials.check(walker)
        standing = sum(not row.fell and not row.fallen for row in rows)
        print(
            f"check: {trials.agreement(rows)}/64 agree, falls as the table's: "
            f"{trials.falls_as_table(rows)}, {standing}/64 end standing"
        )
        moves = [row for row in rows if not row.fell]
        worst = max(moves, key=lambda row: row.peak_accel)
        airborne = max(moves, key=lambda row: row.flight)
        print(
            f"moves that do not fall: peak {worst.peak_accel:.1f} m/s^2 at "
            f"{worst.state, worst.action} (dx {worst.dx:+.3f} m), flight {airborne.flight:.1%} at "
            f"{airborne.state, airborne.action}"
        )
        walked = trials.walk_cycles(walker, trials.table_walk_policy(), 20, start=1)
        print(
            f"walk: {walked.agree}/{walked.steps} agree, {walked.falls} falls, "
            f"{walked.distance:.3f} m, {walked.distance_per_push:.4f} m per push"
        )


if __name__ == "__main__":
    main()
