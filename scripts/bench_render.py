"""Offscreen rendering speed: mjwalker's lean settings against MuJoCo's default Renderer.

Both renderers draw the same walking sim state by state, side by side in one run, at the same
size; the script prints frames per second and their ratio (target: lean >= 5x default).
Usage: python scripts/bench_render.py [--frames 60] [--width 640] [--height 480]
"""

import argparse
import os
import statistics
import time

os.environ.setdefault("MUJOCO_GL", "egl")

from mjwalker import render, sim, solvers, table


def frames_per_second(screen, walker, policy, frames: int) -> float:
    walker.reset(1)
    started = time.perf_counter()
    for i in range(frames):
        if i % 4 == 0:
            walker.go(int(policy[walker.state]))
        screen.update_scene(walker.data, camera="side")
        screen.render()
    return frames / (time.perf_counter() - started)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    policy = solvers.policy_iteration(table.TRANS, table.REWARDS["walk"], 0.9).policy
    default_walker, lean_walker = sim.WalkerSim(), sim.WalkerSim()
    with (
        render.renderer(default_walker.model, args.width, args.height, lean=False) as default,
        render.renderer(lean_walker.model, args.width, args.height) as lean,
    ):
        default_fps, lean_fps = [], []
        for _ in range(args.repeats):  # interleaved, so both see the same machine load
            default_fps.append(frames_per_second(default, default_walker, policy, args.frames))
            lean_fps.append(frames_per_second(lean, lean_walker, policy, args.frames))
    d, s = statistics.median(default_fps), statistics.median(lean_fps)
    print(f"{args.width}x{args.height}, median of {args.repeats} runs of {args.frames} frames")
    print(f"default Renderer settings: {d:7.1f} frames/s")
    print(f"lean settings:             {s:7.1f} frames/s")
    print(f"ratio lean/default:        {s / d:7.2f}x (target >= 5x)")


if __name__ == "__main__":
    main()
