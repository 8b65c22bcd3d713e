"""The docs' pictures of every body and the hexapod's walk (docs/*.png), rendered offscreen.

    MUJOCO_GL=egl python scripts/pictures.py            # writes docs/*.png (about 20 s)
    MUJOCO_GL=egl python scripts/pictures.py --out DIR

- ``BODY.png`` for each body of the table (``biped.png``, ``hexapod.png``, ``dm_walker.png``, ...):
  mid-walk (the table's gait, twelve actions in), from the body's own camera;
- ``hexapod_walk.png``: the hexapod's table walk (160 actions, --walk-actions) as it goes: sideways
  drift, yaw and tilt at every physics step against the distance walked, with the targets.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

from mjwalker.bodies import registry
from mjwalker.clients import render
from mjwalker.core import figures
from mjwalker.lab.settings import WALK_START
from mjwalker.physics import trials
from mjwalker.physics.sim import WalkerSim

DOCS = Path(__file__).resolve().parent.parent / "docs"
SIZE = (640, 400)  # px
MID_WALK = 12  # actions of the table's gait before the picture: state 4, one tripod swinging
WALK_ACTIONS = 160  # the hexapod walk's


def picture(body: str, path: Path) -> Path:
    import imageio.v3 as iio

    walker = WalkerSim(body=body, seed=0)
    policy = trials.table_walk_policy()
    state = walker.reset(WALK_START)
    for _ in range(MID_WALK):
        state, _ = walker.go(int(policy[state]))
    renderer = render.ThreadRenderer(walker.model, *SIZE, registry.get(body).camera)
    try:
        frame = renderer.render(walker.data)
    finally:
        renderer.close()
    iio.imwrite(path, frame)
    return path


def walk_figure(path: Path, actions: int = WALK_ACTIONS) -> Path:
    walker = WalkerSim(body="hexapod", seed=0)
    rows: list[tuple[float, float, float, float]] = []

    def watch() -> None:
        _, _, yaw, tilt = walker.body.orientation()
        rows.append((walker.body.x_position(), walker.body.y_position(), yaw, tilt))

    walker.watch(watch, 10 * walker.model.opt.timestep)
    walked = trials.walk(walker, trials.table_walk_policy(), actions, WALK_START)
    walker.watch(None)
    x, y, yaw, tilt = np.array(rows).T
    fig = figures.figure(9.0, 6.0)
    axes = fig.subplots(3, 1, sharex=True)
    axes[0].plot(x, y * 1e3, color="#1f77b4")
    axes[0].fill_between(x, -10 * x, 10 * x, color="0.9", label="target: 1% of the distance")
    axes[0].set_ylabel("sideways (mm)")
    axes[1].plot(x, yaw * 1e3, color="#2ca02c")
    axes[1].fill_between(x, -2 * x, 2 * x, color="0.9", label="target: 0.02 rad per 10 m")
    axes[1].set_ylabel("yaw (mrad)")
    axes[2].plot(x, tilt, color="#d62728", linewidth=0.6)
    axes[2].axhline(0.05, color="0.5", linestyle=":", label="target: 0.05 rad")
    axes[2].set(ylabel="tilt (rad)", xlabel="distance walked (m)")
    for ax in axes:
        ax.legend(loc="upper left", fontsize=7)
    fig.suptitle(
        f"the hexapod's tripod walk, {actions} actions: {walked.distance:.2f} m at "
        f"{walked.speed:.3f} m/s, {walked.falls} falls",
        fontsize=10,
    )
    fig.tight_layout()
    return figures.write_png(fig, path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DOCS, help="folder (default: docs/)")
    parser.add_argument(
        "--walk-actions", type=int, default=WALK_ACTIONS, help="the hexapod walk's (default: 160)"
    )
    args = parser.parse_args(argv)
    if args.walk_actions < 1:
        parser.error(f"--walk-actions must be at least 1, got {args.walk_actions}")
    args.out.mkdir(parents=True, exist_ok=True)
    for path in (
        *(picture(body, args.out / f"{body}.png") for body in registry.table_bodies()),
        walk_figure(args.out / "hexapod_walk.png", args.walk_actions),
    ):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
