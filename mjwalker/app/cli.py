"""The ``mjwalker`` command line: ``solve``, ``learn``, ``check``, ``walk``, ``video``, ``view``,
``fidelity`` and ``demo``.

It parses options (:mod:`mjwalker.app.arguments`) and prints reports (:mod:`mjwalker.app.reports`,
:mod:`mjwalker.app.outputs`); the work is done by the package (:mod:`mjwalker.app.learning`,
:mod:`mjwalker.physics.trials`, :mod:`mjwalker.clients.render`, ...). Every command prints a human
report by default and JSON with ``--json``. Bad input ends the command with exit code 2 and one
line on stderr naming the problem and the fix.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from dataclasses import asdict
from typing import Any

import numpy as np

from mjwalker.app import arguments, demo, outputs, reports, sweeping, teaching, web
from mjwalker.app.parser import EXIT_USAGE
from mjwalker.clients import live
from mjwalker.core import files, signals, validate
from mjwalker.core.errors import MjwalkerError
from mjwalker.lab import solvers, table
from mjwalker.lab.settings import (
    GAMMA,
    WALK_START,
    QSettings,
    VideoSettings,
    fresh_seed,
)

EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE


def cmd_solve(args: argparse.Namespace) -> int:
    outputs.check_plot(args)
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
    outputs.plot(args, lambda: reports.policy_grid(policy, value, args.start, rew, title))
    outputs.emit(
        args,
        payload,
        lambda: (
            f"{title}\n{reports.policy_table(policy, value)}\n\n{reports.gait_report(gait)}"
            + (f"\nwrote {args.plot}" if args.plot else "")
        ),
    )
    return 0


def _stop_if_interrupted(args: argparse.Namespace, learnt: Any) -> None:
    """After Ctrl-C: save what was learnt (with --out) and stop."""
    result = learnt.result
    if not result.interrupted:
        return
    _save_policy(args, learnt, result.policy, result.Q)
    saved = f"; saved what was learnt to {args.out}" if args.out else ""
    raise KeyboardInterrupt(f"after {result.steps} of {args.steps} steps{saved}")


def _save_policy(args: argparse.Namespace, learnt: Any, policy: Any, q: Any) -> None:
    """Write what was learnt to ``--out``, when given, with how it was learnt
    (``learnt.record()``) and the table's reward it was learnt on, where the table's."""
    if args.out:
        reward = {} if args.reward is None else {"reward": str(args.reward)}
        files.write_policy(args.out, policy, q, **learnt.record(), **reward)


def _learn_table(args: argparse.Namespace, q: QSettings) -> int:
    from mjwalker.app import learning

    with outputs.progress(q.steps, "Q-learning", q.steps >= 100_000) as bar:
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
    _stop_if_interrupted(args, learnt)
    payload = learnt.summary()
    _save_policy(args, learnt, result.policy, result.Q)
    outputs.plot(args, lambda: reports.table_learning_plot(args, q, learnt))
    outputs.emit(args, payload, lambda: reports.table_learning_report(args, q, learnt))
    return 0


def _table_reward(args: argparse.Namespace) -> Any:
    """The table's reward matrix that rewards learning in the sim, where --reward gives one."""
    return None if args.reward is None else table.rewards(args.reward)


def _learn_sim(args: argparse.Namespace, q: QSettings) -> int:
    from mjwalker.app import learning

    with outputs.progress(q.steps, "Q-learning in the sim", args.method == "q") as bar:
        learnt = learning.learn_in_sim(
            args.method,
            gamma=args.gamma,
            q_settings=q,
            seed=args.seed,
            start=args.start,
            settings=arguments.sim_settings(args, _table_reward(args)),
            on_progress=bar.update,
            stop_on_interrupt=True,
            bodies=args.bodies,
            nthread=args.threads,
            **_engine_of(args),
        )
    if learnt.method == "q":
        _stop_if_interrupted(args, learnt)
    payload = learnt.summary()
    _save_policy(args, learnt, learnt.policy, learnt.Q)
    outputs.plot(args, lambda: reports.sim_learning_plot(args, learnt))
    outputs.emit(args, payload, lambda: reports.sim_learning_report(args, learnt, payload))
    return 0


def _engine_of(args: argparse.Namespace) -> dict:
    """--engine and --device, for the learners (none: the C engine, as before there were two)."""
    return {} if args.engine == "c" else {"engine": args.engine, "device": args.device}


def cmd_learn(args: argparse.Namespace) -> int:
    outputs.check_plot(args)
    arguments.check_learn(args)
    if args.env == "table":  # in the sim, None is the sim's own reward
        args.reward = table.DEFAULT_REWARD if args.reward is None else args.reward
    args.seed = fresh_seed() if args.seed is None else args.seed  # told, and recorded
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

    outputs.emit(args, payload, lambda: reports.check_report(walker, rows, agree))
    return 0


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
    outputs.emit(args, payload, lambda: reports.walk_lines(source, args.start, walker, walked))
    return 0


def _video_learning(args: argparse.Namespace) -> int:
    from mjwalker.clients import render

    q = arguments.q_settings(args, "sim")
    with outputs.progress(q.steps, "learning", True) as bar:
        recorded = render.record_learning(
            args.out,
            q_settings=q,
            gamma=GAMMA if args.gamma is None else args.gamma,
            seed=args.seed,
            settings=arguments.sim_settings(args),
            walk_seconds=render.FINAL_WALK if args.seconds is None else args.seconds,
            **arguments.frames(args),
            on_action=lambda: bar.update(1),
        )
    what = (
        f"{recorded['steps']} actions learnt, {recorded['shown']} of them shown; the learnt "
        f"gait, {recorded['gait']}, walked {recorded['distance']:.2f} m at the end"
    )
    outputs.emit(
        args,
        recorded,
        lambda: f"a time-lapse of Q-learning in the sim: {reports.wrote(recorded, what)}",
    )
    return 0


def cmd_video(args: argparse.Namespace) -> int:
    from mjwalker.clients import render

    if args.learn:
        return _video_learning(args)
    arguments.refuse_learn_only(args)
    args.seconds = VideoSettings().seconds if args.seconds is None else args.seconds
    policy, source = _policy_from(args)
    with outputs.progress(round(args.seconds * args.fps), "rendering", True) as bar:
        recorded = render.record_walk(
            policy,
            args.out,
            seconds=args.seconds,
            **arguments.frames(args),
            settings=arguments.sim_settings(args),
            seed=args.seed,
            on_frame=lambda: bar.update(1),
        )
    what = f"the robot walked {recorded['distance']:.2f} m in {recorded['steps']} actions"
    outputs.emit(args, recorded, lambda: f"{source}: {reports.wrote(recorded, what)}")
    return 0


def _view_learning(args: argparse.Namespace) -> int:
    from mjwalker.clients import learning_viewer
    from mjwalker.physics import trials

    if args.manual:
        raise validate.InvalidArgumentError("--learn and --manual drive the robot each: pick one")
    q = arguments.q_settings(args, "sim")
    _, learner, interruption = learning_viewer.learn(
        seconds=args.seconds,
        speed=args.speed,
        start=args.start if args.start is not None else 0,
        settings=arguments.sim_settings(args),
        gamma=GAMMA if args.gamma is None else args.gamma,
        q_settings=q,
        seed=args.seed,
        skip=args.skip,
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
    arguments.refuse_learn_only(args)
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
    from mjwalker.app import fidelity_report
    from mjwalker.physics import variations

    arguments.check_engine(args)
    runner = {}
    if args.engine == "warp":
        from mjwalker.warp import gaits

        runner = {"runner": gaits.runner(args.device)}
    out_dir = files.make_folder(args.out_dir)
    files.check_output(out_dir / "fidelity.json")
    report = variations.full(
        variations=args.variations, nthread=args.threads, body=args.body, **runner
    )
    payload = report.summary()
    json_path = out_dir / "fidelity.json"
    files.write_json(json_path, payload)
    map_path = fidelity_report.plot_map(report, out_dir / "fidelity.png")
    wrote = [f"wrote {json_path} (every figure)", f"wrote {map_path} (the fidelity map)"]
    outputs.emit(
        args, payload, lambda: "\n".join([*fidelity_report.summary_lines(report), "", *wrote])
    )
    return 0


COMMANDS = {
    "solve": cmd_solve,
    "learn": cmd_learn,
    "check": cmd_check,
    "walk": cmd_walk,
    "video": cmd_video,
    "view": cmd_view,
    "fidelity": cmd_fidelity,
    "demo": demo.cmd_demo,
    "sweep": sweeping.cmd_sweep,
    "assignment": teaching.cmd_assignment,
    "grade": teaching.cmd_grade,
    "web": web.cmd_web,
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
