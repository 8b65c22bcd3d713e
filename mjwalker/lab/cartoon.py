"""The lab's cartoon.py and animate.py, done again: stick figures of the abstract robot.

``figure(state)`` is a text stick figure for the terminal, ``strip(states)`` a row of them, and
``save_strip(states, path)`` draws the same row as a PNG with matplotlib. The robot faces right
(+x): a forward foot is drawn right of the hip. ``R`` marks the right foot and ``L`` the left.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mjwalker.core import figures, validate
from mjwalker.lab import poses, table

_WIDTH = 9
_HIP = 4  # column of the hip in the text figure
_TORSO = "[==>]"  # the arrow shows the way the robot faces
_GROUND = "=" * _WIDTH


def _leg_cells(pose: table.Pose) -> tuple[list[tuple[int, int, str]], tuple[int, int]]:
    """The (row, column, char) cells of one leg's line, and the cell of its foot."""
    side = 1 if pose.forward else -1
    stroke = "\\" if pose.forward else "/"
    thigh = (1, _HIP + side, stroke)
    if pose.up:  # knee bent, foot tucked under the knee and off the ground
        return [thigh], (2, _HIP + side)
    return [thigh, (2, _HIP + 2 * side, stroke)], (3, _HIP + 3 * side)


def figure(state: int) -> list[str]:
    """A 5-line text stick figure of ``state``, ``_WIDTH`` characters wide."""
    leg_poses = table.decode(state)
    canvas = [[" "] * _WIDTH for _ in range(4)]
    start = _HIP - len(_TORSO) // 2
    canvas[0][start : start + len(_TORSO)] = _TORSO
    feet: dict[tuple[int, int], str] = {}
    for name, pose in zip(table.LEG_NAMES, leg_poses, strict=True):
        lines, foot = _leg_cells(pose)
        for row, column, char in lines:
            canvas[row][column] = char
        feet[foot] = feet.get(foot, "") + name[0].upper()
    for (row, column), letters in feet.items():
        if len(letters) == 2 and column < _HIP:
            column -= 1  # two feet in one place: write "RL", growing away from the hip
        canvas[row][column : column + len(letters)] = letters
    return ["".join(row) for row in canvas] + [_GROUND]


def describe(state: int) -> str:
    right, left = table.decode(state)
    return f"state {state}: right {right.label}, left {left.label}"


def strip(states: Sequence[int], actions: Sequence[int] | None = None, per_row: int = 8) -> str:
    """Text stick figures of a state sequence side by side, each captioned with its state and the
    move the next action makes (when ``actions`` is given)."""
    states = [validate.state(s) for s in states]
    blocks = []
    for start in range(0, len(states), per_row):
        chunk = range(start, min(start + per_row, len(states)))
        rows = [" ".join(figure(states[i])[line] for i in chunk) for line in range(5)]
        rows.append(" ".join(f"s={states[i]:<{_WIDTH - 2}}" for i in chunk))
        if actions is not None:
            captions = []
            for i in chunk:
                caption = (
                    f"a{actions[i]} {_short(states[i], actions[i])}" if i < len(actions) else ""
                )
                captions.append(f"{caption:<{_WIDTH}}")
            rows.append(" ".join(captions))
        blocks.append("\n".join(row.rstrip() for row in rows))
    return "\n\n".join(blocks)


_SHORT_MOVES = {
    table.Move.FORWARD_PUSH: "push",
    table.Move.BACKWARD_PUSH: "back!",
    table.Move.FALL: "fall!",
    table.Move.SLIDE: "slide",
    table.Move.LIFT: "lift",
    table.Move.LOWER: "lower",
    table.Move.SWING: "swing",
}


def _short(state: int, action: int) -> str:
    return _SHORT_MOVES[table.classify(state, action)]


# The PNG strip draws the body's own pose geometry (mjwalker.lab.poses), in leg lengths: thigh and
# shin are each half a leg.
LEG_COLOURS = {"right": "#d62728", "left": "#1f77b4"}


def _leg_points(pose: table.Pose, hip_z: float) -> list[tuple[float, float]]:
    hip, knee_angle = poses.pose_targets(pose)
    thigh = hip  # the thigh's angle from the vertical; the shin's is hip + knee
    shin = hip + knee_angle
    knee = (0.5 * math.sin(thigh), hip_z - 0.5 * math.cos(thigh))
    foot = (knee[0] + 0.5 * math.sin(shin), knee[1] - 0.5 * math.cos(shin))
    return [(0.0, hip_z), knee, foot]


def draw(ax, state: int, title: str | None = None) -> None:
    """Draw the stick figure of ``state`` on matplotlib axes ``ax``."""
    from matplotlib.patches import Rectangle

    leg_poses = table.decode(validate.state(state))
    stance = [p for p in leg_poses if not p.up] or list(leg_poses)  # both up: resting on bent legs
    hip_z = max(-_leg_points(p, 0.0)[-1][1] for p in stance)
    ax.axhline(0.0, color="0.3", linewidth=2)
    ax.add_patch(Rectangle((-0.25, hip_z), 0.5, 0.18, color="0.55"))
    for name, pose in zip(table.LEG_NAMES, leg_poses, strict=True):
        xs, zs = zip(*_leg_points(pose, hip_z), strict=True)
        ax.plot(xs, zs, "-o", color=LEG_COLOURS[name], linewidth=3, markersize=3, label=name)
    if title:
        ax.set_title(title, fontsize=9)
    ax.set(xlim=(-0.8, 0.8), ylim=(-0.05, 1.35), aspect="equal")
    ax.axis("off")


def image(state: int, width: int = 240, height: int = 240) -> np.ndarray:
    """The stick figure of ``state`` with its description, as a ``(height, width, 3)`` image."""
    fig = figures.figure(width / 80, height / 80, dpi=80)
    draw(fig.add_axes((0.0, 0.0, 1.0, 0.88)), state)
    fig.suptitle(describe(state), fontsize=8)
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def save_strip(
    states: Sequence[int], path: str | Path, actions: Sequence[int] | None = None
) -> Path:
    """Draw the state sequence as a row of stick figures and write it as a PNG (atomically)."""
    states = [validate.state(s) for s in states]
    fig = figures.figure(1.3 * len(states), 2.2)
    axes = fig.subplots(1, len(states), squeeze=False)[0]
    for i, (ax, state) in enumerate(zip(axes, states, strict=True)):
        title = f"s={state}"
        if actions is not None and i < len(actions):
            title += f"\na{actions[i]} {_short(state, actions[i])}"
        draw(ax, state, title)
    fig.legend(
        *axes[0].get_legend_handles_labels(), loc="lower center", ncol=2, fontsize=7, frameon=False
    )
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    return figures.write_png(fig, path)
