"""The ``mjwalker`` command line: ``solve``, ``learn``, ``check``, ``walk``, ``video``, ``view``,
``fidelity`` and ``demo``.

It parses options and prints reports; the work is done by the package (:mod:`mjwalker.app.learning`,
:mod:`mjwalker.physics.trials`, :mod:`mjwalker.clients.render`, ...). Every command prints a human
report by
default and JSON with ``--json``. Bad input ends the command with exit code 2 and one line on
stderr naming the problem and the fix.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from mjwalker.app import arguments
from mjwalker.app.arguments import EXIT_USAGE
from mjwalker.bodies import registry
from mjwalker.bodies.hexapod import HEXAPOD
from mjwalker.clients import live, plots
from mjwalker.core import figures, files, signals, validate
from mjwalker.core.errors import MjwalkerError
from mjwalker.lab import cartoon, solvers, table
from mjwalker.lab.settings import (
    EVALUATION_STEPS,
    GAMMA,
    SIM_Q_SETTINGS,
    WALK_START,
    QSettings,
    VideoSettings,
)

EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE


def _emit(args: argparse.Namespace, payload: dict[str, Any], report: Callable[[], str]) -> None:
    print(json.dumps(payload, indent=2) if args.json else report())


def _policy_table(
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


def _gait_report(gait: solvers.Gait) -> str:
    # A gait learnt in the sim has no reward matrix to rate it by (nan): its walk says how it does.
    rate = f", {gait.reward_per_step:.3f} reward/step" if np.isfinite(gait.reward_per_step) else ""
    return (
        f"gait cycle ({len(gait.cycle)} steps{rate}): "
        + " -> ".join(map(str, gait.cycle))
        + "\n"
        + cartoon.strip(gait.cycle + gait.cycle[:1], gait.actions)
    )


CURVE_WINDOW = 100  # steps the learning curves average over


def _check_plot(args: argparse.Namespace) -> None:
    """Refuse a bad --plot name before the work starts."""
    if args.plot:
        figures.check_png(args.plot)


def _plot(args: argparse.Namespace, draw: Callable[[], Any]) -> None:
    """Write ``draw()``'s figure to ``--plot``, when given."""
    if args.plot:
        figures.save(draw(), args.plot)


def _policy_grid(policy: Any, value: Any, start: int, rew: Any, title: str) -> Any:
    return plots.policy_grid(policy, value, start=start, rew=rew, title=title)


def _learning_plot(
    q: Any, result: solvers.QLearningResult | None, title: str, **reference: Any
) -> Any:
    curve, steps = (None, None) if result is None else (result.reward_rate(CURVE_WINDOW), result)
    return plots.learning(
        q,
        curve,
        window=CURVE_WINDOW,
        title=title,
        steps=None if steps is None else steps.curve_steps(),
        **reference,
    )


def cmd_solve(args: argparse.Namespace) -> int:
    _check_plot(args)
    rew = table.rewards(args.reward)
    mdp = solvers.MDP.checked(table.TRANS, rew, args.gamma)
    policy, value = mdp.solve()
    gait = mdp.gait(policy, args.start)
    payload = {
        "policy": policy.tolist(),
        "value": value.tolist(),
        "gamma": args.gamma,
        "reward": str(args.reward),
        "cycle": gait.cycle,
        "cycle_actions": gait.actions,
        "reward_per_step": gait.reward_per_step,
    }
    title = f"policy iteration, reward {args.reward}, gamma {args.gamma}"
    _plot(args, lambda: _policy_grid(policy, value, args.start, rew, title))
    _emit(
        args,
        payload,
        lambda: (
            f"{title}\n{_policy_table(policy, value)}\n\n{_gait_report(gait)}"
            + (f"\nwrote {args.plot}" if args.plot else "")
        ),
    )
    return 0


def _progress(total: int, description: str, enabled: bool) -> Any:
    from tqdm import tqdm

    # disable=None: tqdm draws only on a terminal, so pipes and CI logs stay clean.
    return tqdm(
        total=total,
        desc=description,
        unit="step",
        disable=None if enabled else True,
        file=sys.stderr,
        leave=False,
    )


def _stop_if_interrupted(args: argparse.Namespace, result: solvers.QLearningResult) -> None:
    """After Ctrl-C: save what was learnt (with --out) and stop."""
    if not result.interrupted:
        return
    saved = ""
    if args.out:
        files.write_policy(
            args.out, result.policy, result.Q, env=args.env, steps=result.steps, interrupted=True
        )
        saved = f"; saved what was learnt to {args.out}"
    raise KeyboardInterrupt(f"after {result.steps} of {args.steps} steps{saved}")


def _save_policy(
    args: argparse.Namespace, policy: Any, q: Any, steps: int, **by: str | None
) -> None:
    """Write what was learnt to ``--out``, when given, with how it was learnt (``by``: the
    method in the sim, the reward on the table)."""
    if args.out:
        method, reward = by.get("method"), by.get("reward")
        files.write_policy(
            args.out,
            policy,
            q,
            env=args.env,
            **({"method": method} if method else {}),
            steps=steps,
            gamma=args.gamma,
            **({"reward": reward} if reward else {}),
        )


def _learn_table(args: argparse.Namespace, q: QSettings) -> int:
    from mjwalker.app import learning

    with _progress(q.steps, "Q-learning", q.steps >= 100_000) as bar:
        learnt = learning.learn_on_table(
            args.reward,
            settings=q,
            gamma=args.gamma,
            seed=args.seed,
            start=args.start,
            on_progress=bar.update,
            stop_on_interrupt=True,
        )
    result = learnt.result
    _stop_if_interrupted(args, result)
    payload = learnt.summary()
    _save_policy(args, result.policy, result.Q, result.steps, reward=str(args.reward))
    _plot(
        args,
        lambda: _learning_plot(
            result.Q,
            result,
            f"Q-learning on the table, reward {args.reward}: eta {q.eta}, "
            f"gamma {args.gamma}, epsilon {q.epsilon}, seed {args.seed}",
            optimal_rate=learnt.optimal_gait.reward_per_step,
        ),
    )

    def report() -> str:
        verdict = (
            "optimal"
            if learnt.value_gap < 1e-6
            else f"short of optimal by up to {learnt.value_gap:.3f} in value"
        )
        lines = [
            f"Q-learning on the {args.env}: {result.steps} steps in {learnt.wall_s:.2f} s "
            f"(eta {q.eta}, gamma {args.gamma}, epsilon {q.epsilon}, seed {args.seed})",
            _policy_table(result.policy, learnt.value),
            "",
            _gait_report(learnt.gait),
            "",
            f"policy iteration's gait: {learnt.optimal_gait.reward_per_step:.3f} reward/step; "
            f"the learned policy is {verdict}",
        ]
        lines.extend(f"wrote {path}" for path in (args.out, args.plot) if path)
        return "\n".join(lines)

    _emit(args, payload, report)
    return 0


def _learn_sim(args: argparse.Namespace, q: QSettings) -> int:
    from mjwalker.app import learning

    with _progress(q.steps, "Q-learning in the sim", args.method == "q") as bar:
        learnt = learning.learn_in_sim(
            args.method,
            gamma=args.gamma,
            q_settings=q,
            seed=args.seed,
            start=args.start,
            settings=arguments.sim_settings(args),
            on_progress=bar.update,
            stop_on_interrupt=True,
            bodies=args.bodies,
            nthread=args.threads,
        )
    if learnt.method == "q":
        _stop_if_interrupted(args, learnt.result)
    walked, reference = learnt.walked, learnt.reference
    payload = learnt.summary()
    _save_policy(args, learnt.policy, learnt.Q, learnt.steps, method=args.method)
    _plot(
        args,
        lambda: _learning_plot(
            learnt.Q,
            learnt.result,
            f"model identification in the sim, gamma {args.gamma}"
            if learnt.method == "model"
            else f"Q-learning in the sim, gamma {args.gamma}, seed {args.seed}",
            unit="m",
            optimal_rate=reference.distance / reference.steps,
            optimal_label="the table's walk gait",
        ),
    )

    def report() -> str:
        how = "model identification" if args.method == "model" else "Q-learning"
        bodies = f" of {learnt.bodies} bodies" if learnt.bodies > 1 else ""
        lines = [
            f"{how} in the sim: {learnt.steps} sim transitions{bodies} in {learnt.wall_s:.2f} s",
            _policy_table(learnt.policy, leg_names=registry.get(args.body).leg_names),
            "",
            _gait_report(learnt.gait),
            "",
            f"learnt: {learning.gait_line(learnt.gait, walked)}",
            f"walked continuously for {EVALUATION_STEPS} actions from state {WALK_START}; the "
            f"table's walk gait: {reference.speed:.3f} m/s, cost of transport "
            f"{reference.cost_of_transport:.2f} (speed ratio {learnt.speed_ratio:.2f})",
        ]
        if learnt.model is not None:
            changed = payload["differences"]["transitions"]
            lines.append(f"identified transitions differing from the table: {len(changed)}")
            for move, stats in payload["differences"]["rewards_by_move"].items():
                lines.append(
                    f"  {move:<13} reward {stats['min']:+.3f} .. {stats['max']:+.3f} "
                    f"(mean {stats['mean']:+.3f})"
                )
        lines.extend(f"wrote {path}" for path in (args.out, args.plot) if path)
        return "\n".join(lines)

    _emit(args, payload, report)
    return 0


def cmd_learn(args: argparse.Namespace) -> int:

    _check_plot(args)
    if args.env == "table" and args.method == "model":
        raise validate.InvalidArgumentError("--method model learns from the sim: add --env sim")
    if args.env == "sim" and args.reward is not None:  # once ignored without a word
        raise validate.InvalidArgumentError(
            "--reward is the table's: in the sim the reward is metres walked minus "
            "--fall-penalty (drop --reward, or learn with --env table)"
        )
    if args.bodies > 1 and (args.env, args.method) != ("sim", "q"):
        raise validate.InvalidArgumentError(
            "--bodies is for Q-learning in the sim: add --env sim (and --method q)"
        )
    args.reward = table.DEFAULT_REWARD if args.reward is None else args.reward
    q = arguments.q_settings(args, args.env)
    args.steps = q.steps
    if args.out:
        files.check_output(args.out)  # before learning, not after
    return _learn_sim(args, q) if args.env == "sim" else _learn_table(args, q)


def _policy_from(args: argparse.Namespace) -> tuple[np.ndarray, str]:
    """The policy a command runs: read from ``--policy FILE`` or solved from ``--reward``."""
    if args.policy:
        return files.read_policy(args.policy), f"policy {args.policy}"
    policy, _ = solvers.policy_iteration(table.TRANS, table.rewards(args.reward), GAMMA)
    return policy, f"policy iteration on reward {args.reward}"


def _make_sim(args: argparse.Namespace) -> Any:
    from mjwalker.physics.sim import WalkerSim

    return WalkerSim(settings=arguments.sim_settings(args), seed=args.seed)


def cmd_check(args: argparse.Namespace) -> int:
    from mjwalker.physics import trials

    walker = _make_sim(args)
    rows = trials.check(walker)
    agree = trials.agreement(rows)
    payload = {
        "agree": agree,
        "total": len(rows),
        "action_time": walker.action_time,
        "rows": [row.summary() for row in rows],
        "settings": asdict(walker.settings),
    }

    def report() -> str:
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
                f"action, sideways at most {max(abs(row.torso_y) for row in rows) * 1e3:.1f} mm, "
                f"yaw at most {max(abs(row.yaw) for row in rows):.4f} rad"
            )
        return "\n".join(lines)

    _emit(args, payload, report)
    return 0


def _walk_report(walked: Any) -> str:
    return (
        f"{walked.agree}/{walked.steps} agree, {walked.falls} falls, "
        f"{walked.distance:.2f} m at {walked.speed:.3f} m/s "
        f"({walked.distance_per_push:.3f} m per forward push); cost of transport "
        f"{walked.cost_of_transport:.2f}, {walked.flight_fraction:.1%} in the air, peak torso "
        f"acceleration {walked.peak:.1f} m/s^2"
    )


def cmd_walk(args: argparse.Namespace) -> int:
    from mjwalker.physics import trials

    policy, source = _policy_from(args)
    walker = _make_sim(args)
    walked = trials.walk_cycles(walker, policy, args.cycles, args.start)
    payload = {
        key: value
        for key, value in walked.summary().items()
        if key not in ("states", "actions", "dx", "energy", "flight", "peak_accel", "slip")
    }
    payload.update(policy=policy.tolist(), source=source, action_time=walker.action_time)
    payload["settings"] = asdict(walker.settings)
    _emit(
        args,
        payload,
        lambda: (
            f"{source}, walked in the sim for {walked.steps} actions "
            f"from state {args.start}\n"
            f"{walked.agree}/{walked.steps} transitions agree with the table, "
            f"{walked.falls} falls\n"
            f"{walked.distance:.2f} m in {walked.sim_time:.2f} s of sim time: "
            f"{walked.speed:.3f} m/s, {walked.distance_per_push:.3f} m per forward push\n"
            f"cost of transport {walked.cost_of_transport:.2f} ({sum(walked.energy):.1f} J), "
            f"{walked.flight_fraction:.1%} of the time in the air, peak torso acceleration "
            f"{walked.peak:.1f} m/s^2" + _free_body_line(walker, walked)
        ),
    )
    return 0


def _free_body_line(walker: Any, walked: Any) -> str:
    """The free body's figures of a walk (nothing for the biped on its rail)."""
    if not walker.layout.free:
        return ""
    return (
        f"\nfree body: {walked.sideways * 1e3:+.1f} mm sideways "
        f"({abs(walked.sideways) / max(walked.distance, 1e-9):.2%} of the distance), yaw "
        f"{walked.yaw:+.4f} rad, tilt at most {walked.tilt_max:.3f} rad after an action"
    )


def _refuse_learn_only(args: argparse.Namespace) -> None:
    """Without --learn, the options only --learn takes are a mistake."""
    given = arguments.q_options_given(args)
    if given:
        raise validate.InvalidArgumentError(f"{', '.join(given)}: only with --learn")


def _wrote(recorded: dict, what: str) -> str:
    """A line for a video written: where, its frames and size, and ``what`` it shows."""
    return (
        f"wrote {recorded['path']} ({recorded['frames']} frames at {recorded['fps']} fps, "
        f"{recorded['width']}x{recorded['height']}; {what})"
    )


def _frames(args: argparse.Namespace) -> dict[str, Any]:
    """The video options that say how each frame is made."""
    frames = {name: getattr(args, name) for name in ("width", "height", "fps", "camera")}
    if frames["camera"] == VideoSettings().camera:  # the default: the body's own
        frames["camera"] = registry.get(args.body).camera
    return frames


def _video_learning(args: argparse.Namespace) -> int:
    from mjwalker.clients import render

    q = arguments.q_settings(args, "sim")
    with _progress(q.steps, "learning", True) as bar:
        recorded = render.record_learning(
            args.out,
            q_settings=q,
            gamma=GAMMA if args.gamma is None else args.gamma,
            seed=args.seed,
            settings=arguments.sim_settings(args),
            walk_seconds=render.FINAL_WALK if args.seconds is None else args.seconds,
            **_frames(args),
            on_action=lambda: bar.update(1),
        )
    what = (
        f"{recorded['steps']} actions learnt, {recorded['shown']} of them shown; the learnt "
        f"gait, {recorded['gait']}, walked {recorded['distance']:.2f} m at the end"
    )
    _emit(
        args, recorded, lambda: f"a time-lapse of Q-learning in the sim: {_wrote(recorded, what)}"
    )
    return 0


def cmd_video(args: argparse.Namespace) -> int:
    from mjwalker.clients import render

    if args.learn:
        return _video_learning(args)
    _refuse_learn_only(args)
    args.seconds = VideoSettings().seconds if args.seconds is None else args.seconds
    policy, source = _policy_from(args)
    with _progress(round(args.seconds * args.fps), "rendering", True) as bar:
        recorded = render.record_walk(
            policy,
            args.out,
            seconds=args.seconds,
            **_frames(args),
            settings=arguments.sim_settings(args),
            seed=args.seed,
            on_frame=lambda: bar.update(1),
        )
    what = f"the robot walked {recorded['distance']:.2f} m in {recorded['steps']} actions"
    _emit(args, recorded, lambda: f"{source}: {_wrote(recorded, what)}")
    return 0


def _view_learning(args: argparse.Namespace) -> int:
    from mjwalker.clients import viewer
    from mjwalker.physics import trials

    if args.manual:
        raise validate.InvalidArgumentError("--learn and --manual drive the robot each: pick one")
    q = arguments.q_settings(args, "sim")
    _, learner, interruption = viewer.learn(
        seconds=args.seconds,
        speed=args.speed,
        start=args.start if args.start is not None else 0,
        settings=arguments.sim_settings(args),
        gamma=GAMMA if args.gamma is None else args.gamma,
        q_settings=q,
        seed=args.seed,
        report=lambda line: print(line, flush=True),
    )
    walked = trials.measure_gait(learner.greedy_policy(), learner.env.settings)
    print(live.closing_line(learner, walked.speed, WALK_START), flush=True)
    if interruption is not None:  # told what was learnt; now end as Ctrl-C ends every command
        raise interruption
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    from mjwalker.clients import viewer

    if args.learn:
        return _view_learning(args)
    _refuse_learn_only(args)
    policy, source = (None, "your keys") if args.manual else _policy_from(args)
    start = args.start if args.start is not None else (0 if args.manual else 1)
    shown = viewer.view(
        policy,
        seconds=args.seconds,
        speed=args.speed,
        start=start,
        settings=arguments.sim_settings(args),
        seed=args.seed,
        report=lambda line: print(line, flush=True),
    )
    print(
        f"{source}: {shown.steps} actions in {shown.wall_s:.1f} s, {shown.falls} falls, "
        f"{shown.distance:+.2f} m walked"
    )
    return 0


def cmd_fidelity(args: argparse.Namespace) -> int:
    from mjwalker.physics import fidelity

    out_dir = files.make_folder(args.out_dir)
    files.check_output(out_dir / "fidelity.json")
    report = fidelity.full(variations=args.variations, nthread=args.threads, body=args.body)
    payload = report.summary()
    json_path = out_dir / "fidelity.json"
    files.write_json(json_path, payload)
    map_path = fidelity.plot_map(report, out_dir / "fidelity.png")
    wrote = [f"wrote {json_path} (every figure)", f"wrote {map_path} (the fidelity map)"]
    _emit(args, payload, lambda: "\n".join([*fidelity.summary_lines(report), "", *wrote]))
    return 0


# The demo's lengths and sizes, chosen to keep it under a minute.
DEMO_SEED = 0
DEMO_CYCLES = 20  # gait cycles the table's gait walks in physics
DEMO_FILM = VideoSettings(seconds=6.4, width=480, height=360)  # 8 actions of the learnt gait
DEMO_LAPSE = replace(SIM_Q_SETTINGS, steps=300)  # the time-lapse's Q-learning
DEMO_LAPSE_FILM = VideoSettings(seconds=4.8, width=400, height=300)  # its closing walk
DEMO_LAPSE_FIRST = 4  # actions the time-lapse shows at 1x before it samples


def _demo_table() -> tuple[Any, Any]:
    """Steps 1 and 2: policy iteration and Q-learning on the table."""
    from mjwalker.app import learning
    from mjwalker.physics import trials

    policy = trials.table_walk_policy()
    gait = solvers.gait_cycle(policy, table.TRANS, 0, table.REWARDS[table.DEFAULT_REWARD])
    print(f"1. Policy iteration on the abstract table (reward 'walk', gamma {GAMMA}):")
    print(_gait_report(gait))
    on_table = learning.learn_on_table(seed=DEMO_SEED)
    print(
        f"\n2. Q-learning on the table, {on_table.result.steps} steps, seed {DEMO_SEED} "
        f"({on_table.wall_s:.2f} s): "
        f"gait of {len(on_table.gait.cycle)} steps at {on_table.gait.reward_per_step:.3f} "
        f"reward/step (policy iteration: {on_table.optimal_gait.reward_per_step:.3f})"
    )
    return policy, on_table


def _demo_body(policy: Any) -> None:
    """Steps 3 and 4: the 64 pairs from rest and the table's gait walked in physics."""
    from mjwalker.physics import trials
    from mjwalker.physics.sim import WalkerSim

    walker = WalkerSim()
    rows = trials.check(walker)
    pushes = [row.dx for row in rows if row.move is table.Move.FORWARD_PUSH]
    print(
        f"\n3. The MuJoCo body, every (state, action) from rest: {trials.agreement(rows)}/"
        f"{len(rows)} agree with the table; forward pushes move the torso {min(pushes):.2f} m"
    )
    walked = trials.walk_cycles(walker, policy, DEMO_CYCLES, WALK_START)
    print(
        f"\n4. The policy-iteration gait walked in physics for {walked.steps} actions: "
        + _walk_report(walked)
    )


def _demo_learning_in_physics() -> tuple[Any, Any]:
    """Step 5: model identification and Q-learning in the sim."""
    from mjwalker.app import learning

    model = learning.learn_in_sim("model")
    print(
        f"\n5. Learning in physics by model identification ({model.steps} sim transitions, "
        f"{model.wall_s:.2f} s) learns {learning.gait_line(model.gait, model.walked)}; "
        f"{model.speed_ratio:.0%} of the table gait's speed"
    )
    in_sim = learning.learn_in_sim("q", seed=DEMO_SEED, reference=model.reference)
    print(
        f"   Q-learning in the sim ({in_sim.steps} transitions, seed {DEMO_SEED}, "
        f"{in_sim.wall_s:.1f} s) learns {learning.gait_line(in_sim.gait, in_sim.walked)}; "
        f"{in_sim.speed_ratio:.0%} of the table gait's speed"
    )
    return model, in_sim


def _demo_films(out_dir: Path, table_policy: Any, model: Any) -> tuple[Path, Path, Path]:
    """Steps 6 and 7: the table's gait and the gait learnt in physics filmed, each named, and a
    time-lapse of Q-learning."""
    from mjwalker.clients import render
    from mjwalker.lab import gaits

    film, lapse_film = DEMO_FILM, DEMO_LAPSE_FILM
    video_path, learnt_path = out_dir / "walk.mp4", out_dir / "learnt.mp4"
    table_gait = solvers.gait_cycle(table_policy, table.TRANS, WALK_START)
    print(f"\n6. Filmed offscreen, {film.seconds:g} s each:")
    for policy, gait, path, whose in (
        (table_policy, table_gait, video_path, "the table's gait (policy iteration)"),
        (
            model.policy,
            model.gait,
            learnt_path,
            "the gait learnt in physics (model identification)",
        ),
    ):
        recorded = render.record_walk(
            policy, path, seconds=film.seconds, width=film.width, height=film.height
        )
        print(
            f"   {path.name}: {whose}, {gaits.story(gait)}: {recorded['steps']} actions, "
            f"{recorded['frames']} frames, {recorded['distance']:.2f} m walked"
        )
    lapse_path = out_dir / "learning.mp4"
    lapse = render.record_learning(
        lapse_path,
        q_settings=DEMO_LAPSE,
        seed=DEMO_SEED,
        first=DEMO_LAPSE_FIRST,
        walk_seconds=lapse_film.seconds,
        width=lapse_film.width,
        height=lapse_film.height,
    )
    print(
        f"\n7. A time-lapse of Q-learning in the sim, {lapse['steps']} actions, seed "
        f"{DEMO_SEED}: the first at 1x, then every 2nd, 4th, ... ({lapse['shown']} shown), "
        f"then the learnt gait, {lapse['gait']}, walking: {lapse['frames']} frames"
    )
    return video_path, learnt_path, lapse_path


def _demo_hexapod(out_dir: Path, policy: Any) -> Path:
    """Step 8: beyond the rail, the table's gait walked and filmed on the free hexapod."""
    from mjwalker.clients import render
    from mjwalker.lab.settings import SimSettings
    from mjwalker.physics import trials
    from mjwalker.physics.sim import WalkerSim

    walker = WalkerSim(body="hexapod")
    walked = trials.walk_cycles(walker, policy, DEMO_CYCLES, WALK_START)
    print(
        "\n8. Beyond the rail: the free hexapod, its tripods the table's two legs, walks the "
        f"policy-iteration gait for {walked.steps} actions: "
        + _walk_report(walked)
        + _free_body_line(walker, walked)
    )
    film, path = DEMO_FILM, out_dir / "hexapod.mp4"
    render.record_walk(
        policy,
        path,
        seconds=film.seconds,
        width=film.width,
        height=film.height,
        camera=HEXAPOD.camera,
        settings=SimSettings(body="hexapod"),
    )
    return path


def _demo_pictures(out_dir: Path, policy: Any, on_table: Any) -> tuple[Path, Path, Path]:
    """The gait's cartoon strip, the policy grid and Q-learning's curve and Q table."""
    rew = table.REWARDS[table.DEFAULT_REWARD]
    mdp = solvers.MDP.checked(table.TRANS, rew, GAMMA)
    gait = mdp.gait(policy, 0)
    strip = cartoon.save_strip(gait.cycle + gait.cycle[:1], out_dir / "gait.png", gait.actions)
    value = mdp.evaluate(policy)
    title = f"policy iteration, reward walk, gamma {GAMMA}"
    grid = figures.save(_policy_grid(policy, value, 0, rew, title), out_dir / "policy_grid.png")
    learnt = on_table.result
    curve = _learning_plot(
        learnt.Q,
        learnt,
        f"Q-learning on the table, reward walk, {learnt.steps} steps, seed {DEMO_SEED}",
        optimal_rate=on_table.optimal_gait.reward_per_step,
    )
    return strip, grid, figures.save(curve, out_dir / "learning.png")


def cmd_demo(args: argparse.Namespace) -> int:
    out_dir = files.make_folder(args.out_dir)
    files.check_output(out_dir / "policy.json")
    policy, on_table = _demo_table()
    _demo_body(policy)
    learnt = on_table.result
    policy_path = out_dir / "policy.json"
    files.write_policy(policy_path, learnt.policy, learnt.Q, env="table", steps=learnt.steps)
    model, in_sim = _demo_learning_in_physics()
    sim_policy_path = out_dir / "sim_policy.json"
    files.write_policy(sim_policy_path, in_sim.policy, in_sim.Q, env="sim", steps=in_sim.steps)
    video_path, learnt_path, lapse_path = _demo_films(out_dir, policy, model)
    strip_path, grid_path, learning_path = _demo_pictures(out_dir, policy, on_table)
    hexapod_path = _demo_hexapod(out_dir, policy)
    print(f"\nwrote {policy_path} (learned policy and Q table)")
    print(f"wrote {strip_path} (cartoon strip of the gait)")
    print(f"wrote {grid_path} (the 16 states with the policy's actions and values, gait marked)")
    print(f"wrote {learning_path} (Q-learning's learning curve and Q table)")
    print(f"wrote {sim_policy_path} (policy and Q table learnt in the sim)")
    print(f"wrote {video_path} (video of the table's gait walking in MuJoCo)")
    print(f"wrote {learnt_path} (video of the gait learnt in physics walking in MuJoCo)")
    print(f"wrote {lapse_path} (time-lapse of Q-learning in MuJoCo, as view --learn shows it)")
    print(f"wrote {hexapod_path} (video of the hexapod walking the table's gait, in 3D)")
    return 0


COMMANDS = {
    "solve": cmd_solve,
    "learn": cmd_learn,
    "check": cmd_check,
    "walk": cmd_walk,
    "video": cmd_video,
    "view": cmd_view,
    "fidelity": cmd_fidelity,
    "demo": cmd_demo,
}


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    # Before anything imports mujoco (building the parser does): the viewer's window wants GLFW,
    # everything else renders offscreen.
    if argv[:1] == ["view"]:
        from mjwalker.clients.viewer import use_glfw

        use_glfw()
    else:
        from mjwalker.clients.render import use_egl_by_default

        use_egl_by_default()
    args = arguments.build_parser().parse_args(argv)
    try:
        with signals.handled():  # SIGTERM and SIGHUP end the command as Ctrl-C does
            return COMMANDS[args.command](args)
    except MjwalkerError as error:
        print(f"mjwalker {args.command}: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as stop:
        detail = f" {stop}" if str(stop) and not isinstance(stop, signals.Terminated) else ""
        how = "interrupted" if signals.name() == "SIGINT" else f"stopped by {signals.name()}"
        print(f"mjwalker {args.command}: {how}{detail}", file=sys.stderr)
        return signals.exit_code()
    except BrokenPipeError:  # e.g. piped into head: the reader left
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
