"""The ``mjwalker`` command line: ``solve``, ``learn``, ``check``, ``walk``, ``video`` and ``demo``.

It parses options and prints reports; the work is done by the package (:mod:`mjwalker.learning`,
:mod:`mjwalker.trials`, :mod:`mjwalker.render`, ...). Every command prints a human report by
default and JSON with ``--json``. Bad input ends the command with exit code 2 and one line on
stderr naming the problem and the fix.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import numpy as np

from mjwalker import cartoon, files, solvers, table, validate
from mjwalker.errors import MjwalkerError

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (usage stays available through --help)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _number(kind: Callable[[str], Any], check: Callable[[Any], Any]) -> Callable[[str], Any]:
    """An argparse type that parses with ``kind`` and validates with the shared validation layer."""

    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a {kind.__name__}: {text!r}") from None
        try:
            return check(value)
        except MjwalkerError as error:
            raise argparse.ArgumentTypeError(str(error)) from None

    return parse


def _add_reward(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--reward",
        default=table.DEFAULT_REWARD,
        metavar="PRESET|FILE",
        help=f"reward preset ({', '.join(table.REWARDS)}) or a .json/.csv file of 16 rows of 4 "
        f"numbers (default: {table.DEFAULT_REWARD})",
    )


def _add_gamma(parser: argparse.ArgumentParser, default: float = 0.9) -> None:
    parser.add_argument(
        "--gamma",
        type=_number(float, validate.gamma),
        default=default,
        help=f"discount factor in (0, 1) (default: {default})",
    )


def _add_sim_settings(parser: argparse.ArgumentParser) -> None:
    """One option per field of :class:`mjwalker.sim.SimSettings` (``--action-time``, ...)."""
    from mjwalker.sim import SimSettings

    for setting in fields(SimSettings):
        parser.add_argument(
            f"--{setting.name.replace('_', '-')}",
            type=_number(float, setting.metadata["check"]),
            default=setting.default,
            help=f"{setting.metadata['help']} (default: {setting.default})",
        )


def _sim_settings(args: argparse.Namespace) -> Any:
    """The :class:`mjwalker.sim.SimSettings` the options give."""
    from mjwalker.sim import SimSettings

    return SimSettings(
        **{setting.name: getattr(args, setting.name) for setting in fields(SimSettings)}
    )


def _add_policy_source(parser: argparse.ArgumentParser, verb: str) -> None:
    source = parser.add_mutually_exclusive_group()
    source.add_argument(
        "--reward",
        default=table.DEFAULT_REWARD,
        metavar="PRESET|FILE",
        help=f"solve this reward on the table and {verb} its policy (default: walk)",
    )
    source.add_argument("--policy", metavar="FILE", help="a policy JSON (from learn --out)")


def _add_json(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON instead of a report")


def _emit(args: argparse.Namespace, payload: dict[str, Any], report: Callable[[], str]) -> None:
    print(json.dumps(payload, indent=2) if args.json else report())


def _policy_table(policy: Sequence[int], value: Sequence[float] | None = None) -> str:
    lines = [
        "state  right          left           action  move"
        + ("           value" if value is not None else "")
    ]
    for state, action in enumerate(policy):
        right, left = table.decode(state)
        line = (
            f"{state:>5}  {right.label:<13}  {left.label:<13}  {action:>6}  "
            f"{table.classify(state, action).value:<13}"
        )
        if value is not None:
            line += f"  {value[state]:>6.3f}"
        lines.append(line)
    return "\n".join(lines)


def _gait_report(gait: solvers.Gait) -> str:
    return (
        f"gait cycle ({len(gait.cycle)} steps, {gait.reward_per_step:.3f} reward/step): "
        + " -> ".join(map(str, gait.cycle))
        + "\n"
        + cartoon.strip(gait.cycle + gait.cycle[:1], gait.actions)
    )


def cmd_solve(args: argparse.Namespace) -> int:
    rew = table.rewards(args.reward)
    policy, value = solvers.policy_iteration(table.TRANS, rew, args.gamma)
    gait = solvers.gait_cycle(policy, table.TRANS, args.start, rew)
    payload = {
        "policy": policy.tolist(),
        "value": value.tolist(),
        "gamma": args.gamma,
        "reward": str(args.reward),
        "cycle": gait.cycle,
        "cycle_actions": gait.actions,
        "reward_per_step": gait.reward_per_step,
    }
    _emit(
        args,
        payload,
        lambda: (
            f"policy iteration, reward {args.reward}, gamma {args.gamma}\n"
            f"{_policy_table(policy, value)}\n\n{_gait_report(gait)}"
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


def _learn_table(args: argparse.Namespace, q: solvers.QSettings) -> int:
    from mjwalker import learning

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
    payload = {
        "env": args.env,
        "steps": result.steps,
        "policy": result.policy.tolist(),
        "Q": result.Q.tolist(),
        "eta": q.eta,
        "gamma": args.gamma,
        "epsilon": q.epsilon,
        "seed": args.seed,
        "cycle": learnt.gait.cycle,
        "reward_per_step": learnt.gait.reward_per_step,
        "optimal_reward_per_step": learnt.optimal_gait.reward_per_step,
        "value_gap": learnt.value_gap,
        "wall_s": learnt.wall_s,
    }
    if args.out:
        files.write_policy(
            args.out,
            result.policy,
            result.Q,
            env=args.env,
            steps=result.steps,
            gamma=args.gamma,
            reward=str(args.reward),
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
        if args.out:
            lines.append(f"wrote {args.out}")
        return "\n".join(lines)

    _emit(args, payload, report)
    return 0


def _learn_sim(args: argparse.Namespace, q: solvers.QSettings) -> int:
    from mjwalker import learning, trials

    with _progress(q.steps, "Q-learning in the sim", args.method == "q") as bar:
        learnt = learning.learn_in_sim(
            args.method,
            gamma=args.gamma,
            q_settings=q,
            seed=args.seed,
            start=args.start,
            settings=_sim_settings(args),
            on_progress=bar.update,
            stop_on_interrupt=True,
        )
    if learnt.method == "q":
        _stop_if_interrupted(args, learnt.result)
    walked, reference = learnt.walked, learnt.reference
    payload = {
        "env": "sim",
        "method": args.method,
        "steps": learnt.transitions,  # the same count as "transitions", kept for compatibility
        "transitions": learnt.transitions,
        "wall_s": learnt.wall_s,
        "policy": learnt.policy.tolist(),
        "Q": learnt.Q.tolist(),
        "gamma": args.gamma,
        "seed": args.seed,
        "cycle": learnt.gait.cycle,
        "speed": walked.speed,
        "falls": walked.falls,
        "table_walk_speed": reference.speed,
        "speed_ratio": learnt.speed_ratio,
    }
    if learnt.model is not None:
        payload["differences"] = learnt.model.differences()
    else:
        payload.update(eta=q.eta, epsilon=q.epsilon, epsilon_final=q.epsilon_final, q0=q.q0)
    payload["settings"] = asdict(learnt.settings)
    if args.out:
        files.write_policy(
            args.out,
            learnt.policy,
            learnt.Q,
            env="sim",
            method=args.method,
            steps=learnt.transitions,
            gamma=args.gamma,
        )

    def report() -> str:
        how = "model identification" if args.method == "model" else "Q-learning"
        lines = [
            f"{how} in the sim: {learnt.transitions} sim transitions in {learnt.wall_s:.2f} s",
            _policy_table(learnt.policy),
            "",
            _gait_report(learnt.gait),
            "",
            f"walked continuously for {trials.EVALUATION_TRANSITIONS} actions from state "
            f"{trials.EVALUATION_START}: "
            f"{walked.speed:.3f} m/s, {walked.falls} falls; the table's walk gait: "
            f"{reference.speed:.3f} m/s (ratio {learnt.speed_ratio:.2f})",
        ]
        if learnt.model is not None:
            changed = payload["differences"]["transitions"]
            lines.append(f"identified transitions differing from the table: {len(changed)}")
            for move, stats in payload["differences"]["rewards_by_move"].items():
                lines.append(
                    f"  {move:<13} reward {stats['min']:+.3f} .. {stats['max']:+.3f} "
                    f"(mean {stats['mean']:+.3f})"
                )
        if args.out:
            lines.append(f"wrote {args.out}")
        return "\n".join(lines)

    _emit(args, payload, report)
    return 0


def cmd_learn(args: argparse.Namespace) -> int:
    from mjwalker import learning

    if args.env == "table" and args.method == "model":
        raise validate.InvalidArgumentError("--method model learns from the sim: add --env sim")
    q = learning.q_settings(
        args.env,
        steps=args.steps,
        eta=args.eta,
        epsilon=args.epsilon,
        epsilon_final=args.epsilon_final,
        q0=args.q0,
    )
    args.steps = q.steps
    return _learn_sim(args, q) if args.env == "sim" else _learn_table(args, q)


def _policy_from(args: argparse.Namespace) -> tuple[np.ndarray, str]:
    """The policy a command runs: read from ``--policy FILE`` or solved from ``--reward``."""
    if args.policy:
        return files.read_policy(args.policy), f"policy {args.policy}"
    policy, _ = solvers.policy_iteration(table.TRANS, table.rewards(args.reward), 0.9)
    return policy, f"policy iteration on reward {args.reward}"


def _make_sim(args: argparse.Namespace) -> Any:
    from mjwalker.sim import WalkerSim

    return WalkerSim(settings=_sim_settings(args))


def cmd_check(args: argparse.Namespace) -> int:
    from mjwalker import trials

    sim = _make_sim(args)
    rows = trials.check(sim)
    agree = trials.agreement(rows)
    payload = {
        "agree": agree,
        "total": len(rows),
        "action_time": sim.action_time,
        "rows": [row.summary() for row in rows],
        "settings": asdict(sim.settings),
    }

    def report() -> str:
        lines = [
            f"sim vs table, every (state, action) from rest, action_time {sim.action_time} s",
            "state  action  move           expected  sim      dx  fell",
        ]
        for row in rows:
            mark = "" if row.sim == row.expected else "  <- differs"
            lines.append(
                f"{row.state:>5}  {row.action:>6}  {row.move.value:<13}  {row.expected:>8}  "
                f"{row.sim:>3}  {row.dx:+.3f}  {'yes' if row.fell else 'no':>4}{mark}"
            )
        lines.append(f"{agree}/{len(rows)} transitions agree with the table")
        return "\n".join(lines)

    _emit(args, payload, report)
    return 0


def _walk_report(walked: Any) -> str:
    return (
        f"{walked.agree}/{walked.transitions} agree, {walked.falls} falls, "
        f"{walked.distance:.2f} m at {walked.speed:.3f} m/s "
        f"({walked.distance_per_push:.3f} m per forward push)"
    )


def cmd_walk(args: argparse.Namespace) -> int:
    from mjwalker import trials

    policy, source = _policy_from(args)
    sim = _make_sim(args)
    walked = trials.walk_cycles(sim, policy, args.cycles, args.start)
    payload = {
        key: value
        for key, value in walked.summary().items()
        if key not in ("states", "actions", "dx")
    }
    payload.update(policy=policy.tolist(), source=source, action_time=sim.action_time)
    payload["settings"] = asdict(sim.settings)
    _emit(
        args,
        payload,
        lambda: (
            f"{source}, walked in the sim for {walked.transitions} actions "
            f"from state {args.start}\n"
            f"{walked.agree}/{walked.transitions} transitions agree with the table, "
            f"{walked.falls} falls\n"
            f"{walked.distance:.2f} m in {walked.sim_time:.2f} s of sim time: "
            f"{walked.speed:.3f} m/s, {walked.distance_per_push:.3f} m per forward push"
        ),
    )
    return 0


def cmd_video(args: argparse.Namespace) -> int:
    from mjwalker import render

    policy, source = _policy_from(args)
    with _progress(round(args.seconds * args.fps), "rendering", True) as bar:
        recorded = render.record_walk(
            policy,
            args.out,
            seconds=args.seconds,
            width=args.width,
            height=args.height,
            fps=args.fps,
            camera=args.camera,
            settings=_sim_settings(args),
            on_frame=lambda: bar.update(1),
        )
    _emit(
        args,
        recorded,
        lambda: (
            f"{source}: wrote {recorded['path']} "
            f"({recorded['frames']} frames at {recorded['fps']} fps, "
            f"{recorded['width']}x{recorded['height']}; the robot walked "
            f"{recorded['distance']:.2f} m in {recorded['transitions']} actions)"
        ),
    )
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    from mjwalker import learning, render, trials
    from mjwalker.sim import WalkerSim

    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    policy = trials.table_walk_policy()
    gait = solvers.gait_cycle(policy, table.TRANS, 0, table.REWARDS[table.DEFAULT_REWARD])
    print("1. Policy iteration on the abstract table (reward 'walk', gamma 0.9):")
    print(_gait_report(gait))
    on_table = learning.learn_on_table(seed=0)
    print(
        f"\n2. Q-learning on the table, {on_table.result.steps} steps, seed 0 "
        f"({on_table.wall_s:.2f} s): "
        f"gait of {len(on_table.gait.cycle)} steps at {on_table.gait.reward_per_step:.3f} "
        f"reward/step (policy iteration: {on_table.optimal_gait.reward_per_step:.3f})"
    )
    walker = WalkerSim()
    rows = trials.check(walker)
    pushes = [row.dx for row in rows if row.move is table.Move.FORWARD_PUSH]
    print(
        f"\n3. The MuJoCo body, every (state, action) from rest: {trials.agreement(rows)}/"
        f"{len(rows)} agree with the table; forward pushes move the torso {min(pushes):.2f} m"
    )
    walked = trials.walk_cycles(walker, policy, 20, 1)
    print(
        f"\n4. The policy-iteration gait walked in physics for {walked.transitions} actions: "
        + _walk_report(walked)
    )
    policy_path = out_dir / "policy.json"
    learnt = on_table.result
    files.write_policy(policy_path, learnt.policy, learnt.Q, env="table", steps=learnt.steps)

    model = learning.learn_in_sim("model")
    print(
        f"\n5. Learning in physics by model identification: {model.transitions} sim "
        f"transitions, {model.wall_s:.2f} s; its gait walks {model.walked.speed:.3f} m/s "
        f"({model.speed_ratio:.0%} of the table gait's speed)"
    )
    in_sim = learning.learn_in_sim("q", seed=0, reference=model.reference)
    print(
        f"   Q-learning in the sim, {in_sim.transitions} transitions, seed 0 "
        f"({in_sim.wall_s:.1f} s): its gait walks {in_sim.walked.speed:.3f} m/s "
        f"({in_sim.speed_ratio:.0%}), {in_sim.walked.falls} falls"
    )
    sim_policy_path = out_dir / "sim_policy.json"
    files.write_policy(
        sim_policy_path, in_sim.policy, in_sim.Q, env="sim", steps=in_sim.transitions
    )

    video_path = out_dir / "walk.mp4"
    recorded = render.record_walk(model.policy, video_path, seconds=4.0, width=480, height=360)
    print(
        f"\n6. Filmed 4 s of the gait learnt by model identification, offscreen: "
        f"{recorded['frames']} frames, "
        f"{recorded['distance']:.2f} m walked"
    )
    strip_path = cartoon.save_strip(gait.cycle + gait.cycle[:1], out_dir / "gait.png", gait.actions)
    print(f"\nwrote {policy_path} (learned policy and Q table)")
    print(f"wrote {strip_path} (cartoon strip of the gait)")
    print(f"wrote {sim_policy_path} (policy and Q table learnt in the sim)")
    print(f"wrote {video_path} (video of the learnt gait walking in MuJoCo)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="mjwalker", description="Teach a two-legged robot to walk with tabular RL."
    )
    commands = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=_Parser
    )

    solve = commands.add_parser("solve", help="policy iteration on the abstract table")
    _add_reward(solve)
    _add_gamma(solve)
    solve.add_argument(
        "--start",
        type=_number(int, validate.state),
        default=0,
        help="start state of the shown gait (default: 0)",
    )
    _add_json(solve)
    solve.set_defaults(run=cmd_solve)

    learn = commands.add_parser("learn", help="Q-learning through the lab's go() interface")
    learn.add_argument(
        "--env",
        choices=["table", "sim"],
        default="table",
        help="learn against the abstract table or the MuJoCo sim (default: table)",
    )
    learn.add_argument(
        "--method",
        choices=["q", "model"],
        default="q",
        help="q: Q-learning; model: identify the sim's tables and solve them "
        "(sim only) (default: q)",
    )
    _add_reward(learn)
    learn.add_argument(
        "--steps",
        type=_number(int, validate.steps),
        default=None,
        help="actions to take (default: 10000 on the table, 3000 in the sim)",
    )
    learn.add_argument(
        "--eta",
        type=_number(float, validate.eta),
        default=None,
        help="learning rate in (0, 1] (default: 0.5 on the table, 0.3 in the sim)",
    )
    _add_gamma(learn)
    learn.add_argument(
        "--epsilon",
        type=_number(float, validate.epsilon),
        default=None,
        help="exploration rate in [0, 1] (default: 0.3 on the table, 0.1 in the sim)",
    )
    learn.add_argument(
        "--epsilon-final",
        type=_number(float, validate.epsilon),
        default=None,
        help="let epsilon fall linearly to this over the run "
        "(default: constant on the table, 0 in the sim)",
    )
    learn.add_argument(
        "--q0",
        type=_number(float, lambda q: validate.real(q, "q0", -1e6, 1e6)),
        default=None,
        help="initial Q values; optimism explores (default: 0 on the table, 1 in the sim)",
    )
    learn.add_argument(
        "--seed",
        type=_number(int, validate.seed),
        default=None,
        help="random seed (default: fresh entropy)",
    )
    learn.add_argument(
        "--start", type=_number(int, validate.state), default=0, help="start state (default: 0)"
    )
    learn.add_argument("--out", metavar="FILE", help="save the policy and Q table as JSON")
    _add_sim_settings(learn)
    _add_json(learn)
    learn.set_defaults(run=cmd_learn)

    check = commands.add_parser("check", help="every (state, action) in the sim vs the table")
    _add_sim_settings(check)
    _add_json(check)
    check.set_defaults(run=cmd_check)

    walk = commands.add_parser("walk", help="run a policy in the sim, continuously")
    _add_policy_source(walk, "walk")
    walk.add_argument(
        "--cycles",
        type=_number(int, validate.positive_int_arg("cycles")),
        default=20,
        help="gait cycles to walk (default: 20)",
    )
    walk.add_argument(
        "--start", type=_number(int, validate.state), default=1, help="start state (default: 1)"
    )
    _add_sim_settings(walk)
    _add_json(walk)
    walk.set_defaults(run=cmd_walk)

    video = commands.add_parser("video", help="render a gait offscreen to MP4 or GIF")
    _add_policy_source(video, "film")
    video.add_argument(
        "--seconds",
        type=_number(float, validate.duration_arg("seconds", 3600)),
        default=10.0,
        help="sim seconds to film (default: 10)",
    )
    video.add_argument(
        "--out", default="walk.mp4", help="output file, .mp4 or .gif (default: walk.mp4)"
    )
    for name, default, what in (
        ("width", 640, "frame width in pixels"),
        ("height", 480, "frame height in pixels"),
        ("fps", 30, "frames per second of sim time"),
    ):
        video.add_argument(
            f"--{name}",
            type=_number(int, validate.positive_int_arg(name)),
            default=default,
            help=f"{what} (default: {default})",
        )
    video.add_argument("--camera", default="side", help="camera name (default: side)")
    _add_sim_settings(video)
    _add_json(video)
    video.set_defaults(run=cmd_video)

    demo = commands.add_parser("demo", help="the whole story in under a minute")
    demo.add_argument(
        "--out-dir", default="mjwalker-out", help="where to write (default: mjwalker-out)"
    )
    demo.set_defaults(run=cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    from mjwalker.render import use_egl_by_default

    use_egl_by_default()  # before anything imports mujoco
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except MjwalkerError as error:
        print(f"mjwalker {args.command}: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as stop:
        detail = f" {stop}" if str(stop) else ""
        print(f"mjwalker {args.command}: interrupted{detail}", file=sys.stderr)
        return EXIT_INTERRUPTED
