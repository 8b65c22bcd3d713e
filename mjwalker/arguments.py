"""The ``mjwalker`` command line's argument parser: every command's options, checked by the
package's own checks (:mod:`mjwalker.validate`, :mod:`mjwalker.settings`), with one-line errors
(exit code 2). The commands themselves are in :mod:`mjwalker.cli`.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import fields
from typing import Any

from mjwalker import table, validate
from mjwalker.errors import MjwalkerError
from mjwalker.settings import SimSettings

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (usage stays available through --help)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _checked(check: Callable[[Any], Any], value: Any) -> Any:
    """``check(value)``, its error an argparse one (a one-line usage error, exit code 2)."""
    try:
        return check(value)
    except MjwalkerError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _number(kind: Callable[[str], Any], check: Callable[[Any], Any]) -> Callable[[str], Any]:
    """An argparse type that parses with ``kind`` and validates with the shared validation layer."""

    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            what = "an integer" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"not {what}: {validate._describe(text)}") from None
        return _checked(check, value)

    return parse


def _output(what: str = "file") -> Callable[[str], str]:
    """An argparse type for an output's name: ``--out ''`` is refused, not skipped."""
    return lambda text: _checked(lambda name: validate.output_name(name, "the name", what), text)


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
    """One option per field of :class:`mjwalker.settings.SimSettings` (``--action-time``, ...)."""

    for setting in fields(SimSettings):
        parser.add_argument(
            f"--{setting.name.replace('_', '-')}",
            type=_number(float, setting.metadata["check"]),
            default=setting.default,
            help=f"{setting.metadata['help']} (default: "
            f"{'the model' if setting.default is None else setting.default})",
        )


# Q-learning's options: (parse, check, what), their defaults from mjwalker.learning per --env.
Q_OPTIONS = {
    "steps": (
        int,
        validate.steps,
        f"actions to take, at most {validate.MAX_STEPS} on the table and "
        f"{validate.MAX_SIM_STEPS} in the sim",
    ),
    "eta": (float, validate.eta, "learning rate in (0, 1]"),
    "epsilon": (float, validate.epsilon, "exploration rate in [0, 1]"),
    "epsilon_final": (float, validate.epsilon, "let epsilon fall linearly to this over the run"),
    "q0": (
        float,
        lambda q: validate.real(q, "q0", -1e6, 1e6),
        "initial Q values; optimism explores",
    ),
}


def _add_q_settings(parser: argparse.ArgumentParser, steps_help: str | None = None) -> None:
    from mjwalker import learning

    def shown(value: float | None) -> str:
        return "constant" if value is None else f"{value:g}"

    for name, (kind, check, what) in Q_OPTIONS.items():
        if name == "steps" and steps_help is not None:
            what = steps_help
        on_table = shown(getattr(learning.q_settings("table"), name))
        in_sim = shown(getattr(learning.q_settings("sim"), name))
        parser.add_argument(
            f"--{name.replace('_', '-')}",
            type=_number(kind, check),
            default=None,
            help=f"{what} (default: {on_table} on the table, {in_sim} in the sim)",
        )


def _add_policy_source(parser: argparse.ArgumentParser, verb: str) -> Any:
    source = parser.add_mutually_exclusive_group()
    source.add_argument(
        "--reward",
        default=table.DEFAULT_REWARD,
        metavar="PRESET|FILE",
        help=f"solve this reward on the table and {verb} its policy (default: walk)",
    )
    source.add_argument("--policy", metavar="FILE", help="a policy JSON (from learn --out)")
    return source


def _add_plot(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument(
        "--plot", type=_output(), metavar="FILE.png", help=f"draw {what} into a PNG"
    )


def _add_seed(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--seed",
        type=_number(int, validate.seed),
        default=None,
        help="random seed: exploration, and the sim's --joint-noise (default: fresh entropy)",
    )


def _add_json(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON instead of a report")


def sim_settings(args: argparse.Namespace) -> Any:
    """The :class:`mjwalker.settings.SimSettings` the options give."""

    return SimSettings(**{field.name: getattr(args, field.name) for field in fields(SimSettings)})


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
    _add_plot(solve, "the 16 states with the policy's actions and values")
    _add_json(solve)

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
    _add_gamma(learn)
    _add_q_settings(learn)
    _add_seed(learn)
    learn.add_argument(
        "--start", type=_number(int, validate.state), default=0, help="start state (default: 0)"
    )
    learn.add_argument(
        "--out", type=_output(), metavar="FILE", help="save the policy and Q table as JSON"
    )
    _add_sim_settings(learn)
    _add_plot(learn, "the learning curve and the Q table")
    _add_json(learn)

    check = commands.add_parser("check", help="every (state, action) in the sim vs the table")
    _add_sim_settings(check)
    _add_seed(check)
    _add_json(check)

    walk = commands.add_parser("walk", help="run a policy in the sim, continuously")
    _add_policy_source(walk, "walk")
    walk.add_argument(
        "--cycles",
        type=_number(int, validate.positive_int_arg("cycles", validate.MAX_CYCLES)),
        default=20,
        help=f"gait cycles to walk, at most {validate.MAX_CYCLES} (default: 20)",
    )
    walk.add_argument(
        "--start", type=_number(int, validate.state), default=1, help="start state (default: 1)"
    )
    _add_sim_settings(walk)
    _add_seed(walk)
    _add_json(walk)

    video = commands.add_parser("video", help="render a gait offscreen to MP4 or GIF")
    _add_policy_source(video, "film").add_argument(
        "--learn",
        action="store_true",
        help="a time-lapse of Q-learning in the sim (as learn --env sim learns): the first "
        "actions at 1x, then every 2nd, 4th, ... action, then the learnt gait walking at 1x",
    )
    video.add_argument(
        "--seconds",
        type=_number(float, validate.duration_arg("seconds", validate.MAX_SECONDS)),
        default=None,
        help=f"sim seconds to film, at most {validate.MAX_SECONDS:g} (default: 10; with "
        "--learn: of the learnt gait walking at the end, default 6.4)",
    )
    video.add_argument(
        "--out",
        type=_output(),
        default="walk.mp4",
        help="output file, .mp4 or .gif, or a device or FIFO (MP4) (default: walk.mp4)",
    )
    for name, default, high, what in (
        ("width", 640, 1280, "frame width in pixels (MP4: rounded up to even)"),
        ("height", 480, 720, "frame height in pixels (MP4: rounded up to even)"),
        ("fps", 30, validate.MAX_FPS, "frames per second of sim time"),
    ):
        video.add_argument(
            f"--{name}",
            type=_number(int, validate.positive_int_arg(name, high)),
            default=default,
            help=f"{what}, at most {high} (default: {default})",
        )
    video.add_argument("--camera", default="side", help="camera name (default: side)")
    _add_gamma(video)
    _add_q_settings(video, steps_help="with --learn: actions to learn (epsilon falls over them)")
    _add_sim_settings(video)
    _add_seed(video)
    _add_json(video)

    view = commands.add_parser("view", help="watch or drive the robot in MuJoCo's viewer")
    _add_policy_source(view, "walk").add_argument(
        "--learn",
        action="store_true",
        help="watch Q-learning in the sim, live, as learn --env sim learns (its reward: metres "
        "walked minus --fall-penalty); keys change epsilon, alpha, gamma and the speed, skip "
        "ahead, pause and reset (see the README)",
    )
    view.add_argument(
        "--manual",
        action="store_true",
        help="drive it yourself: arrow keys Right/Down/Left/Up take actions 0/1/2/3, "
        "Enter resets; each transition is printed",
    )
    view.add_argument(
        "--seconds",
        type=_number(float, validate.duration_arg("seconds", validate.MAX_VIEW_SECONDS)),
        default=None,
        help="close the viewer after this many seconds (default: when you close it)",
    )
    view.add_argument(
        "--speed",
        type=_number(float, validate.speed),
        default=1.0,
        help="sim time per second of wall time (default: 1, real time)",
    )
    view.add_argument(
        "--start",
        type=_number(int, validate.state),
        default=None,
        help="start state (default: 1 for a policy, 0 with --manual or --learn)",
    )
    _add_gamma(view)
    _add_q_settings(
        view,
        steps_help="with --learn: actions over which epsilon falls to --epsilon-final (learning "
        "goes on until the window closes)",
    )
    _add_seed(view)
    _add_sim_settings(view)

    fidelity = commands.add_parser(
        "fidelity", help="measure the body as a physicist would: stroke, flight, slip, margins"
    )
    fidelity.add_argument(
        "--variations",
        type=_number(int, lambda n: validate.integer(n, "variations", 0, 1000)),
        default=20,
        help="random physics variations to walk (default: 20; 100 for the robustness target)",
    )
    fidelity.add_argument(
        "--out-dir",
        type=_output("folder"),
        default="fidelity-out",
        help="where to write (default: fidelity-out)",
    )
    _add_json(fidelity)

    demo = commands.add_parser("demo", help="the whole story in under a minute")
    demo.add_argument(
        "--out-dir",
        type=_output("folder"),
        default="mjwalker-out",
        help="where to write (default: mjwalker-out)",
    )
    return parser
