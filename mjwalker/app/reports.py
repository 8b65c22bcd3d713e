"""The command line's human reports: policies, gaits, checks, walks and learning, as text, and
the plots of a policy and of learning."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

import numpy as np

from mjwalker.bodies import registry
from mjwalker.clients import plots
from mjwalker.lab import cartoon, gaits, solvers, table
from mjwalker.lab.settings import WALK_START, QSettings

CURVE_WINDOW = 100  # steps the learning curves average over


def policy_table(
    policy: Sequence[int],
    value: Sequence[float] | None = None,
    leg_names: Sequence[str] = table.LEG_NAMES,
) -> str:
    """One line per state: each table leg's pose (columns named by the body's ``leg_names``:
    the biped's legs, the hexapod's tripods), the action, its move and the state's value."""
    legs = "".join(f"{name:<15}" for name in leg_names)
    lines = [f"state  {legs}action  move" + ("           value" if value is not None else "")]
    n_legs = len(leg_names)
    for state, action in enumerate(policy):
        cells = "".join(f"{pose.label:<13}  " for pose in table.decode(state, n_legs))
        line = f"{state:>5}  {cells}{action:>6}  {table.classify(state, action, n_legs).value:<13}"
        if value is not None:
            line += f"  {value[state]:>6.3f}"
        lines.append(line)
    return "\n".join(lines)


def gait_report(gait: solvers.Gait) -> str:
    """The gait's cycle of states, its reward per step when rated, and its cartoon strip."""
    # A gait learnt in the sim has no reward matrix to rate it by (nan): its walk says how it does.
    rate = f", {gait.reward_per_step:.3f} reward/step" if np.isfinite(gait.reward_per_step) else ""
    return (
        f"gait cycle ({len(gait.cycle)} steps{rate}): "
        + " -> ".join(map(str, gait.cycle))
        + "\n"
        + cartoon.strip(gait.cycle + gait.cycle[:1], gait.actions)
    )


def walk_report(walked: Any) -> str:
    """A walk's agreement, falls, distance, speed, cost of transport and peaks, in one line."""
    return (
        f"{walked.agree}/{walked.steps} agree, {walked.falls} falls, "
        f"{walked.distance:.2f} m at {walked.speed:.3f} m/s "
        f"({walked.distance_per_push:.3f} m per forward push); "
        f"{gaits.transport_text(walked.cost_of_transport)}, "
        f"{walked.flight_fraction:.1%} in the air, peak torso "
        f"acceleration {walked.peak:.1f} m/s^2"
    )


def free_body_line(walker: Any, walked: Any) -> str:
    """The free body's figures of a walk (nothing for the biped on its rail)."""
    if not walker.layout.free:
        return ""
    return (
        f"\nfree body: {walked.sideways * 1e3:+.1f} mm sideways "
        f"({abs(walked.sideways) / max(walked.distance, 1e-9):.2%} of the distance), yaw "
        f"{walked.yaw:+.4f} rad, tilt at most {walked.tilt_max:.3f} rad after an action"
    )


def walk_lines(source: str, start: int, walker: Any, walked: Any) -> str:
    """``mjwalker walk``'s report: the policy walked, its agreement, distance and figures."""
    return (
        f"{source}, walked in the sim for {walked.steps} actions "
        f"from state {start}\n"
        f"{walked.agree}/{walked.steps} transitions agree with the table, "
        f"{walked.falls} falls\n"
        f"{walked.distance:.2f} m in {walked.sim_time:.2f} s of sim time: "
        f"{walked.speed:.3f} m/s, {walked.distance_per_push:.3f} m per forward push\n"
        f"{gaits.transport_text(walked.cost_of_transport)} ({sum(walked.energy):.1f} J), "
        f"{walked.flight_fraction:.1%} of the time in the air, peak torso acceleration "
        f"{walked.peak:.1f} m/s^2" + free_body_line(walker, walked)
    )


def check_report(walker: Any, rows: list, agree: int) -> str:
    """``mjwalker check``'s report: every (state, action) from rest against the table."""
    lines = [
        f"sim vs table, every (state, action) from rest, action_time {walker.action_time} s",
        "state  action  move           expected  sim      dx  fell     J  in air  peak m/s^2",
    ]
    for row in rows:
        mark = "" if row.agrees else "  <- differs"
        lines.append(
            f"{row.state:>5}  {row.action:>6}  {row.move.value:<13}  {row.expected:>8}  "
            f"{row.next_state:>3}  {row.dx:+.3f}  {'yes' if row.fell else 'no':>4}  "
            f"{row.energy:4.1f}  {row.flight:6.1%}  {row.peak_accel:10.1f}{mark}"
        )
    lines.append(f"{agree}/{len(rows)} transitions agree with the table")
    if walker.layout.free:
        lines.append(
            f"free body: tilt at most {max(row.tilt for row in rows):.3f} rad after an "
            f"action, sideways at most {max(abs(row.y_position) for row in rows) * 1e3:.1f} mm, "
            f"yaw at most {max(abs(row.yaw) for row in rows):.4f} rad"
        )
    return "\n".join(lines)


def table_learning_report(args: argparse.Namespace, q: QSettings, learnt: Any) -> str:
    """``mjwalker learn``'s report of Q-learning on the table, against policy iteration."""
    result = learnt.result
    verdict = (
        "optimal"
        if learnt.value_gap < 1e-6
        else f"short of optimal by up to {learnt.value_gap:.3f} in value"
    )
    lines = [
        f"Q-learning on the {args.env}: {result.steps} steps in {learnt.wall_s:.2f} s "
        f"(eta {q.eta}, gamma {args.gamma}, epsilon {q.epsilon}, seed {args.seed})",
        policy_table(result.policy, learnt.value),
        "",
        gait_report(learnt.gait),
        "",
        f"policy iteration's gait: {learnt.optimal_gait.reward_per_step:.3f} reward/step; "
        f"the learned policy is {verdict}",
    ]
    lines.extend(f"wrote {path}" for path in (args.out, args.plot) if path)
    return "\n".join(lines)


def sim_learning_report(args: argparse.Namespace, learnt: Any, payload: dict) -> str:
    """``mjwalker learn --env sim``'s report: what was learnt, walked against the table's gait,
    and the identified model's differences from the table."""
    from mjwalker.app import learning

    reference = learnt.reference
    how = "model identification" if args.method == "model" else "Q-learning"
    bodies = f" of {learnt.bodies} bodies" if learnt.bodies > 1 else ""
    lines = [
        f"{how} in the sim: {learnt.steps} sim transitions{bodies} in {learnt.wall_s:.2f} s, "
        f"seed {args.seed}"
        + ("" if args.reward is None else f", rewarded by the table's reward {args.reward}"),
        policy_table(learnt.policy, leg_names=registry.get(args.body).leg_names),
        "",
        gait_report(learnt.gait),
        "",
        f"learnt: {learning.gait_line(learnt.gait, learnt.walked)}",
        f"walked continuously for {learnt.walked.steps} actions from state {WALK_START}; the "
        f"table's walk gait: {reference.speed:.3f} m/s, "
        f"{gaits.transport_text(reference.cost_of_transport)} "
        f"(speed ratio {learnt.speed_ratio:.2f})",
    ]
    if learnt.model is not None:
        lines.extend(_model_differences(payload["differences"]))
    lines.extend(f"wrote {path}" for path in (args.out, args.plot) if path)
    return "\n".join(lines)


def _model_differences(differences: dict) -> list[str]:
    """How an identified model differs from the table: its transitions, its rewards by move."""
    lines = [f"identified transitions differing from the table: {len(differences['transitions'])}"]
    for move, stats in differences["rewards_by_move"].items():
        lines.append(
            f"  {move:<13} reward {stats['min']:+.3f} .. {stats['max']:+.3f} "
            f"(mean {stats['mean']:+.3f})"
        )
    return lines


def wrote(recorded: dict, what: str) -> str:
    """A line for a video written: where, its frames and size, and ``what`` it shows."""
    return (
        f"wrote {recorded['path']} ({recorded['frames']} frames at {recorded['fps']} fps, "
        f"{recorded['width']}x{recorded['height']}; {what})"
    )


def policy_grid(policy: Any, value: Any, start: int, rew: Any, title: str) -> Any:
    """The policy's grid of states, actions and values, its gait from ``start`` marked."""
    return plots.policy_grid(policy, value, start=start, rew=rew, title=title)


def learning_plot(
    q: Any, result: solvers.QLearningResult | None, title: str, **reference: Any
) -> Any:
    """The learnt Q table and, for Q-learning, its learning curve against ``reference``."""
    curve, steps = (None, None) if result is None else (result.reward_rate(CURVE_WINDOW), result)
    return plots.learning(
        q,
        curve,
        window=CURVE_WINDOW,
        title=title,
        steps=None if steps is None else steps.curve_steps(),
        **reference,
    )


def table_learning_plot(args: argparse.Namespace, q: QSettings, learnt: Any) -> Any:
    """Q-learning on the table: its curve against policy iteration's gait, and its Q table."""
    result = learnt.result
    return learning_plot(
        result.Q,
        result,
        f"Q-learning on the table, reward {args.reward}: eta {q.eta}, "
        f"gamma {args.gamma}, epsilon {q.epsilon}, seed {args.seed}",
        optimal_rate=learnt.optimal_gait.reward_per_step,
    )


def sim_learning_plot(args: argparse.Namespace, learnt: Any) -> Any:
    """Learning in the sim: its curve against the table's walk gait, and its Q table."""
    reference = learnt.reference
    return learning_plot(
        learnt.Q,
        learnt.result,
        f"model identification in the sim, gamma {args.gamma}"
        if learnt.method == "model"
        else f"Q-learning in the sim, gamma {args.gamma}, seed {args.seed}",
        unit="m",
        optimal_rate=reference.distance / reference.steps,
        optimal_label="the table's walk gait",
    )
