"""Pictures of policies and learning: the lab's 4x4 grid of states, learning curves, Q tables.

``policy_grid(policy, value)`` draws the 16 states as the lab's Figure 1 does, a stick robot per
state (:func:`mjwalker.lab.cartoon.draw`), each captioned with the policy's action, the move it
makes
and the state's value, the gait cycle the policy settles into highlighted. ``learning(q, curve)``
draws a learning curve beside the Q table as a heatmap. Both return a matplotlib ``Figure`` (Agg,
no display needed), which :func:`mjwalker.core.figures.save` writes as a PNG atomically.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mjwalker.core import figures, validate
from mjwalker.lab import cartoon, solvers, table

GAIT_COLOUR = "#fff1bf"  # background of the states on the gait cycle
GAIT_EDGE = "#d9a400"


def policy_grid(
    policy: Sequence[int],
    value: Sequence[float] | None = None,
    *,
    start: int = 0,
    rew: object = None,
    title: str | None = None,
):
    """The 16 states as a 4x4 grid of stick robots (rows: left leg pose, columns: right leg
    pose, so ``state = column + 4 * row``), each with its action, move and value; the states of
    the gait cycle reached from ``start`` are highlighted and numbered in walking order."""
    policy = validate.policy(policy)
    gait = solvers.gait_cycle(policy, table.TRANS, validate.state(start), rew)
    order = {state: i for i, state in enumerate(gait.cycle)}
    figure = figures.figure(8.0, 9.6)
    axes = figure.subplots(table.N_POSES, table.N_POSES)
    for state in range(table.N_STATES):
        right, left = table.decode(state)
        ax = axes[int(left), int(right)]
        action = int(policy[state])
        cartoon.draw(ax, state)
        on_gait = state in order
        if on_gait:
            _mark_on_gait(ax, f"{order[state] + 1}/{len(gait.cycle)}")
        caption = f"state {state} → {table.TRANS[state][action]}"
        detail = f"a{action} {table.classify(state, action).value}"
        if value is not None:
            detail += f", V {float(value[state]):.2f}"
        ax.set_title(f"{caption}\n{detail}", fontsize=8.5, fontweight="bold" if on_gait else None)
    _label_poses(axes)
    heading = title or "policy"
    cycle = " → ".join(map(str, gait.cycle))
    rate = "" if np.isnan(gait.reward_per_step) else f", {gait.reward_per_step:.3f} reward/step"
    figure.suptitle(
        f"{heading}\ngait cycle from state {start} ({len(gait.cycle)} steps{rate}): {cycle}",
        fontsize=11,
        y=0.995,
    )
    figure.subplots_adjust(left=0.07, right=0.99, bottom=0.02, top=0.855, hspace=0.45, wspace=0.1)
    return figure


def _mark_on_gait(ax, place: str) -> None:
    """Highlight a state of the gait cycle and write its place in walking order ("3/8")."""
    from matplotlib.patches import Rectangle

    ax.add_patch(
        Rectangle(
            (0, 0),
            1,
            1,
            transform=ax.transAxes,
            facecolor=GAIT_COLOUR,
            edgecolor=GAIT_EDGE,
            linewidth=2,
            zorder=-1,
            clip_on=False,
        )
    )
    ax.text(
        0.04,
        0.94,
        place,
        transform=ax.transAxes,
        fontsize=9,
        fontweight="bold",
        color="#8a6a00",
        va="top",
    )


def _label_poses(axes) -> None:
    """The right leg's pose over each column, the left leg's beside each row."""
    for pose in table.Pose:
        axes[0, int(pose)].annotate(
            f"right {pose.label}",
            (0.5, 1.38),
            xycoords="axes fraction",
            ha="center",
            fontsize=9,
            color=cartoon.LEG_COLOURS["right"],
        )
        axes[int(pose), 0].annotate(
            f"left {pose.label}",
            (-0.12, 0.5),
            xycoords="axes fraction",
            ha="right",
            va="center",
            rotation=90,
            fontsize=9,
            color=cartoon.LEG_COLOURS["left"],
        )


def learning(
    q: np.ndarray,
    curve: Sequence[float] | None = None,
    *,
    window: int = 100,
    optimal_rate: float | None = None,
    optimal_label: str = "optimal gait",
    title: str | None = None,
    unit: str = "reward",
    steps: Sequence[int] | None = None,
):
    """A learning curve (``curve``: reward per step, averaged over the last ``window`` steps,
    e.g. ``QLearningResult.reward_rate()``, at ``steps``, e.g. ``QLearningResult.curve_steps()``;
    default: one point per step) beside the Q table as a heatmap, the greedy action of each state
    framed. Without a curve, the Q table alone."""
    q = validate.matrix(q, "Q table", (table.N_STATES, table.N_ACTIONS))
    panels = 1 if curve is None else 2
    figure = figures.figure(5.2 * panels + 0.8, 6.2)
    grid = figure.add_gridspec(1, panels, width_ratios=[1.5, 1][-panels:])
    if curve is not None:
        ax = figure.add_subplot(grid[0, 0])
        _draw_curve(ax, curve, steps, window, unit)
        if optimal_rate is not None:
            _draw_reference(ax, optimal_rate, optimal_label)
    _draw_q_table(figure, figure.add_subplot(grid[0, panels - 1]), q)
    if title:
        figure.suptitle(title, fontsize=11)
    figure.tight_layout()
    return figure


def _draw_curve(ax, curve, steps, window: int, unit: str) -> None:
    curve = np.asarray(curve, dtype=float)
    at = np.arange(1, len(curve) + 1) if steps is None else np.asarray(steps)
    ax.plot(at, curve, color="#1f77b4", linewidth=1.2)
    ax.set(
        xlabel="step",
        ylabel=f"{unit} per step (last {window} steps)",
        title="learning curve",
        xlim=(1, max(int(at[-1]) if len(at) else 0, 2)),
    )
    ax.grid(alpha=0.3)


def _draw_reference(ax, rate: float, label: str) -> None:
    """A level line at the reward rate of a reference gait, labelled."""
    ax.axhline(rate, color="#2ca02c", linestyle="--", linewidth=1)
    ax.annotate(
        f"{label}: {rate:.3f}",
        (0.98, rate),
        xycoords=("axes fraction", "data"),
        ha="right",
        va="top",
        fontsize=9,
        color="#2ca02c",
    )


def _draw_q_table(figure, ax, q: np.ndarray) -> None:
    """The Q table as a heatmap with its values, the greedy action of each state framed."""
    from matplotlib.patches import Rectangle

    limit = float(np.max(np.abs(q))) or 1.0
    image = ax.imshow(q, cmap="RdBu", vmin=-limit, vmax=limit, aspect="auto")
    greedy = solvers.greedy(q)
    for state in range(table.N_STATES):
        for action in range(table.N_ACTIONS):
            ax.text(
                action,
                state,
                f"{q[state, action]:.2f}",
                ha="center",
                va="center",
                fontsize=7.5,
                color="white" if abs(q[state, action]) > 0.6 * limit else "black",
            )
        ax.add_patch(
            Rectangle(
                (greedy[state] - 0.5, state - 0.5), 1, 1, fill=False, edgecolor="black", linewidth=2
            )
        )
    ax.set_xticks(range(table.N_ACTIONS), [f"a{a}\n{n}" for a, n in enumerate(table.ACTION_NAMES)])
    ax.tick_params(axis="x", labelsize=7)
    ax.set_yticks(range(table.N_STATES))
    ax.set(ylabel="state", title="Q(s, a); framed: the greedy action")
    figure.colorbar(image, ax=ax, fraction=0.05, pad=0.03)
