"""The ``mjwalker`` command line's argument parser: every command's options, checked by the
package's own checks (:mod:`mjwalker.core.validate`, :mod:`mjwalker.lab.settings`), with one-line
errors (exit code 2). The commands themselves are in :mod:`mjwalker.app.cli`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import Field, fields
from typing import Any, TypeVar

from mjwalker.app import sweeping
from mjwalker.bodies import registry
from mjwalker.core import validate
from mjwalker.core.errors import MjwalkerError
from mjwalker.core.versions import version_line
from mjwalker.course import sandbox, scoring
from mjwalker.lab import settings, table
from mjwalker.lab.settings import (
    GAMMA,
    WALK_START,
    QSettings,
    Settings,
    SimSettings,
    VideoSettings,
    ViewSettings,
)

EXIT_USAGE = 2
MAX_LEARNING_BODIES = 1000  # learn --bodies
Commands = Any  # argparse's subparsers action


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (usage stays available through --help)."""

    grouped = True  # a command's options go into the help's groups; mjwalker's own do not

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def add_argument(self, *names: Any, **options: Any) -> argparse.Action:
        """As argparse's, an option going into its group of the help (:func:`group_of`)."""
        title = group_of(names[0]) if self.grouped and names and names[0].startswith("--") else None
        if title is None:
            return super().add_argument(*names, **options)
        return self.group(title).add_argument(*names, **options)

    def group(self, title: str) -> Any:
        """The argument group ``title`` of this command's help, made the first time."""
        groups = self.__dict__.setdefault("_groups", {})
        if title not in groups:
            groups[title] = self.add_argument_group(title, GROUPS[title])
        return groups[title]

    def parse_args(self, args: Any = None, namespace: Any = None) -> argparse.Namespace:  # type: ignore[override]
        """As argparse's, but an unknown option is named by the command it was given to, with
        the nearest of that command's options."""
        self._check_first(sys.argv[1:] if args is None else list(args))
        parsed, unknown = self.parse_known_args(args, namespace)
        if unknown:
            command = self._command(parsed)
            option = unknown[0].split("=", 1)[0]
            if not option.startswith("-"):
                command.error(f"unrecognized arguments: {' '.join(unknown)}")
            known = [name for action in command._actions for name in action.option_strings]
            command.error(f"unknown option {option}{validate.did_you_mean(option, known)}")
        return parsed

    def _check_first(self, args: list[str]) -> None:
        """An unknown option before the command (``mjwalker --vesion``) is named, with the
        nearest of mjwalker's own, rather than reported as a missing command."""
        known = [name for action in self._actions for name in action.option_strings]
        if args and args[0].startswith("-") and args[0] not in known:
            self.error(f"unknown option {args[0]}{validate.did_you_mean(args[0], known)}")

    def _command(self, parsed: argparse.Namespace) -> argparse.ArgumentParser:
        """The parser of the command ``parsed`` runs (this one if it has no commands)."""
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                return action.choices[getattr(parsed, action.dest)]
        return self

    def _check_value(self, action: argparse.Action, value: Any) -> None:
        """As argparse's, but a misspelt choice or command gets the nearest one suggested."""
        choices = action.choices
        if isinstance(value, str) and choices is not None and value not in choices:
            near = validate.did_you_mean(value, choices)
            if near and isinstance(action, argparse._SubParsersAction):
                raise argparse.ArgumentError(None, f"unknown command {value!r}{near}")
            if near:
                raise argparse.ArgumentError(
                    action, f"invalid choice: {value!r}{near} (choose from {', '.join(choices)})"
                )
        super()._check_value(action, value)


GROUPS = {
    "lab": "the lab: what to act out or learn on, from where",
    "learning": "how it learns",
    "body": "which body",
    "physics": "the sim's physics and reward",
    "output": "what it writes and shows",
}


def group_of(option: str) -> str:
    """The help's group of an ``option``: its settings family's, or the lab's."""
    families = [
        ("body", ["body"]),
        ("physics", [item.name for item in settings.options_of(SimSettings)]),
        ("learning", ["gamma", "seed", "bodies", "threads", "engine", "device"]),
        ("learning", [item.name for item in settings.options_of(QSettings)]),
        ("output", ["out", "plot", "json", "csv", "out_dir"]),
        ("output", [item.name for item in settings.options_of(VideoSettings)]),
        ("output", [item.name for item in settings.options_of(ViewSettings)]),
    ]
    name = option.removeprefix("--").replace("-", "_")
    return next((title for title, names in families if name in names), "lab")


class _Given(argparse.Action):
    """Stores the option's value, and its name in ``args.given``: the options the command line
    gave, whatever their values (see :func:`given`)."""

    def __call__(self, parser: Any, namespace: Any, values: Any, option: Any = None) -> None:
        setattr(namespace, self.dest, values)
        namespace.given = [*getattr(namespace, "given", []), self.option_strings[0]]


def given(args: argparse.Namespace, options: list[str]) -> list[str]:
    """Those of ``options`` that the command line gave, in their order there."""
    shown = getattr(args, "given", [])
    return [option for option in dict.fromkeys(shown) if option in options]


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


def _parse(item: Field) -> Callable[[str], Any]:
    """The argparse type of a settings field: parsed as its ``kind``, checked by its ``check``."""
    kind, check = item.metadata["kind"], item.metadata["check"]
    if item.name == "body":
        return lambda text: _checked(_known_body, text)
    if kind is str:
        return lambda text: _checked(check, text)
    return _number(kind, check)


def _option(name: str) -> str:
    return f"--{name.replace('_', '-')}"


def _shown(value: Any) -> str:
    return (
        "the model" if value is None else f"{value:g}" if isinstance(value, float) else str(value)
    )


def _add_settings(
    parser: argparse.ArgumentParser,
    family: type[Settings],
    *,
    defaults: dict[str, Any] | None = None,
    helps: dict[str, str] | None = None,
) -> None:
    """One option per field of a settings family (``--action-time``, ...), each checked by its
    field's check; ``defaults`` and ``helps`` replace a field's own."""
    helps = {"body": _body_help(), **(helps or {})} if family is SimSettings else helps
    for item in settings.options_of(family):
        default = (defaults or {}).get(item.name, item.default)
        what = (helps or {}).get(item.name, item.metadata["help"])
        parser.add_argument(
            _option(item.name),
            type=_parse(item),
            action=_Given,
            default=default,
            help=what if "(default" in what else f"{what} (default: {_shown(default)})",
        )


def _known_body(text: str) -> str:
    """``text`` if the registry knows it as a body's name or reads it as a pose map."""
    registry.get(validate.body(text))
    return text


def _body_help() -> str:
    return (
        f"the body: {', '.join(registry.table_bodies())}, or a pose map FILE.toml "
        "(docs/bodies.md: Your own body)"
    )


def _add_q_settings(
    parser: argparse.ArgumentParser, steps_help: str | None = None, sim_only: bool = False
) -> None:
    """Q-learning's options: unset (None) unless given, the preset of the env filling them in;
    ``sim_only``: the command learns in the sim only, and its help shows the sim's preset."""

    def shown(value: Any) -> str:
        return "constant" if value is None else f"{value:g}"

    helps = {}
    for item in fields(QSettings):
        what = steps_help if item.name == "steps" and steps_help else item.metadata["help"]
        on_table, in_sim = (shown(getattr(q, item.name)) for q in settings.Q_PRESETS.values())
        default = in_sim if sim_only else f"{on_table} on the table, {in_sim} in the sim"
        helps[item.name] = f"{what} (default: {default})"
    _add_settings(parser, QSettings, defaults=dict.fromkeys(helps), helps=helps)


F = TypeVar("F", bound=Settings)


def settings_of(args: argparse.Namespace, family: type[F], **more: Any) -> F:
    """The settings of ``family`` the options give, and ``more`` (those without options)."""
    given = {item.name: getattr(args, item.name) for item in settings.options_of(family)}
    return family(**given, **more)


def sim_settings(args: argparse.Namespace, table_reward: Any = None) -> SimSettings:
    """The :class:`mjwalker.lab.settings.SimSettings` the options give, rewarded with the
    ``table_reward`` matrix where one is given (``learn --env sim --reward``). The commands act
    on the lab's 16 states, so ``--body hexapod_legs`` (4096 states) is for the API and
    ``scripts/hexapod_stage2.py``."""
    chosen = settings_of(args, SimSettings, table_reward=table_reward)
    table_body(chosen.body)
    return chosen


def table_body(body: str) -> str:
    """``body`` if it is a body of the lab's two table legs (16 states), which the commands take;
    a pose map file is read and checked here."""
    plan = registry.get(body)
    if plan.n_legs != 2:
        raise validate.InvalidArgumentError(
            f"--body {body} has {plan.n_states} states: the commands take the lab's 16, so use "
            f"{' or '.join(registry.table_bodies())} (stage 2 is python scripts/hexapod_stage2.py)"
        )
    return body


def q_settings(args: argparse.Namespace, env: str) -> QSettings:
    """The Q-learning settings the options give, on ``env``'s preset ("table" or "sim"); in the
    sim, at most ``validate.MAX_SIM_STEPS`` steps."""
    given = {item.name: getattr(args, item.name) for item in fields(QSettings)}
    q = settings.q_settings(env, **given)
    if env == "sim":
        validate.steps(q.steps, validate.MAX_SIM_STEPS)
    return q


def q_options_given(args: argparse.Namespace) -> list[str]:
    """The Q-learning options (and --gamma) given on the command line."""
    names = ["gamma", *(item.name for item in fields(QSettings))]
    return [_option(name) for name in names if getattr(args, name) is not None]


def refuse_learn_only(args: argparse.Namespace) -> None:
    """Without --learn, the options only --learn takes are a mistake."""
    given = q_options_given(args)
    if given:
        raise validate.InvalidArgumentError(f"{', '.join(given)}: only with --learn")


SIM_ONLY = [
    *(_option(item.name) for item in settings.options_of(SimSettings)),
    "--bodies",
    "--threads",
    "--engine",
    "--device",
]


def check_learn(args: argparse.Namespace) -> None:
    """Refuse ``learn`` options that do not go together."""
    if args.env == "table" and args.method == "model":
        raise validate.InvalidArgumentError("--method model learns from the sim: add --env sim")
    sim_only = given(args, SIM_ONLY)
    if args.env == "table" and sim_only:  # once ignored without a word
        are = "is a sim option" if len(sim_only) == 1 else "are sim options"
        raise validate.InvalidArgumentError(
            f"{', '.join(sim_only)} {are}, unused on the table: add --env sim, or drop "
            f"{'it' if len(sim_only) == 1 else 'them'}"
        )
    if args.bodies > 1 and args.method != "q":
        raise validate.InvalidArgumentError(
            "--bodies is for Q-learning in the sim: drop --method model, or --bodies"
        )
    if args.engine == "warp" and args.bodies < 2:
        raise validate.InvalidArgumentError(
            "--engine warp steps a batch of bodies: add --bodies N (2 or more)"
        )
    check_engine(args)


def check_engine(args: argparse.Namespace) -> None:
    """Refuse ``--device`` without ``--engine warp``; with it, the engine must be installed and
    the device one Warp can use (each a one-line error)."""
    if args.engine != "warp":
        if args.device is not None:
            raise validate.InvalidArgumentError(
                "--device is for the Warp engine: add --engine warp"
            )
        return
    from mjwalker.warp import INSTALL, available  # the gpu extra; needs no warp to ask

    if not available():
        raise validate.InvalidArgumentError(INSTALL)
    from mjwalker.warp import engine

    engine.device_of(args.device)  # "cuda" where Warp finds no GPU: one line


def frames(args: argparse.Namespace) -> dict[str, Any]:
    """The video options that say how each frame is made."""
    frames = {name: getattr(args, name) for name in ("width", "height", "fps", "camera")}
    if frames["camera"] == VideoSettings().camera:  # the default: the body's own
        frames["camera"] = registry.get(args.body).camera
    return frames


def _add_reward(
    parser: argparse.ArgumentParser,
    default: str | None = table.DEFAULT_REWARD,
    what: str = f"reward preset ({', '.join(table.REWARDS)}) or a .json/.csv file of 16 rows of "
    f"4 numbers (default: {table.DEFAULT_REWARD})",
) -> None:
    parser.add_argument("--reward", default=default, metavar="PRESET|FILE", help=what)


def _add_gamma(parser: argparse.ArgumentParser, default: float | None = GAMMA) -> None:
    parser.add_argument(
        "--gamma",
        type=_number(float, validate.gamma),
        default=default,
        help=f"discount factor in (0, 1) (default: {GAMMA})",
    )


def _add_start(parser: argparse.ArgumentParser, default: int | None, what: str) -> None:
    parser.add_argument(
        "--start", type=_number(int, validate.state), default=default, help=f"{what}"
    )


def _policy_command(
    commands: Commands, name: str, what: str, verb: str, learn: str = ""
) -> argparse.ArgumentParser:
    """A command that acts out a policy (its help: ``what``), and where the policy comes from:
    --reward (solved), --policy (a file) or, where ``learn`` says what it does, --learn (learnt
    while filming or watching), one at most."""
    parser = commands.add_parser(name, help=what)
    source = parser.group("lab").add_mutually_exclusive_group()
    source.add_argument(
        "--reward",
        default=table.DEFAULT_REWARD,
        metavar="PRESET|FILE",
        help=f"solve this reward on the table and {verb} its policy (default: walk)",
    )
    source.add_argument("--policy", metavar="FILE", help="a policy JSON (from learn --out)")
    if learn:
        source.add_argument("--learn", action="store_true", help=learn)
    return parser


def _add_learn_settings(parser: argparse.ArgumentParser, steps_help: str) -> None:
    """What --learn learns with: --gamma and Q-learning's options, unset unless given (the sim's
    preset fills them in); ``steps_help`` says what --steps counts."""
    _add_gamma(parser, None)
    _add_q_settings(parser, steps_help=steps_help, sim_only=True)


def _add_plot(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument(
        "--plot", type=_output(), metavar="FILE.png", help=f"draw {what} into a PNG"
    )


def _add_seed(
    parser: argparse.ArgumentParser,
    what: str = "exploration, and the sim's --joint-noise",
) -> None:
    parser.add_argument(
        "--seed",
        type=_number(int, validate.seed),
        default=None,
        help=f"random seed: {what} (default: fresh entropy)",
    )


def _add_json(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON instead of a report")


def _add_sim(
    parser: argparse.ArgumentParser, json: bool = True, seed: str = "the sim's --joint-noise"
) -> None:
    """The sim's settings, the seed (``seed`` says what it draws), and --json for commands that
    have it."""
    _add_settings(parser, SimSettings)
    _add_seed(parser, seed)
    if json:
        _add_json(parser)


def _add_threads(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--threads",
        type=_number(int, lambda n: validate.integer(n, "threads", 1, 256)),
        action=_Given,
        default=None,
        help="threads stepping the bodies (default: the machine's cores); results do not "
        "depend on it",
    )


def _add_engine(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument(
        "--engine",
        choices=["c", "warp"],
        action=_Given,
        default="c",
        help=f"{what}: c, MuJoCo's C engine, the reference; or warp, MuJoCo Warp, within "
        'docs/warp.md\'s tolerances of it (pip install "mjwalker[gpu]") (default: c)',
    )
    parser.add_argument(
        "--device",
        action=_Given,
        default=None,
        help="with --engine warp, Warp's device: cuda (a GPU) or cpu (slower than the C engine: "
        "for checks) (default: a GPU where there is one)",
    )


def _add_out_dir(parser: argparse.ArgumentParser, default: str) -> None:
    parser.add_argument(
        "--out-dir",
        type=_output("folder"),
        default=default,
        help=f"where to write (default: {default})",
    )


def _solve(commands: Commands) -> None:
    solve = commands.add_parser("solve", help="policy iteration on the abstract table")
    _add_reward(solve)
    _add_gamma(solve)
    _add_start(solve, 0, "start state of the shown gait (default: 0)")
    _add_plot(solve, "the 16 states with the policy's actions and values")
    _add_json(solve)


def _learn(commands: Commands) -> None:
    learn = commands.add_parser("learn", help="Q-learning through the lab's go() interface")
    learn.add_argument(
        "--env",
        choices=list(settings.Q_PRESETS),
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
    _add_reward(
        learn,
        None,
        f"reward preset ({', '.join(table.REWARDS)}) or a .json/.csv file of 16 rows of 4 "
        "numbers, R[s, a] (default: "
        f"{table.DEFAULT_REWARD} on the table; in the sim, metres walked minus --fall-penalty). "
        "Given with --env sim, each transition gets R[s, a] of the pair the sim observed (the "
        "state it read before the action, the action): a fall gets R of its pair, and "
        "--fall-penalty and the weights are not used",
    )
    _add_gamma(learn)
    _add_q_settings(learn)
    _add_seed(learn)
    _add_start(learn, 0, "start state (default: 0)")
    learn.add_argument(
        "--out", type=_output(), metavar="FILE", help="save the policy and Q table as JSON"
    )
    learn.add_argument(
        "--bodies",
        type=_number(int, lambda n: validate.integer(n, "bodies", 1, MAX_LEARNING_BODIES)),
        action=_Given,
        default=1,
        help="sim bodies exploring into the one Q table, --steps transitions in all, each "
        "round's in body order (--env sim, Q-learning) (default: 1)",
    )
    _add_threads(learn)
    _add_engine(learn, "the bodies' physics (--bodies N)")
    _add_settings(learn, SimSettings)
    _add_plot(learn, "the learning curve and the Q table")
    _add_json(learn)


def _check(commands: Commands) -> None:
    check = commands.add_parser("check", help="every (state, action) in the sim vs the table")
    _add_sim(check, seed="the sim's --joint-noise, the reading of each state")


def _walk(commands: Commands) -> None:
    walk = _policy_command(commands, "walk", "run a policy in the sim, continuously", "walk")
    walk.add_argument(
        "--cycles",
        type=_number(int, validate.positive_int_arg("cycles", validate.MAX_CYCLES)),
        default=20,
        help=f"gait cycles to walk, at most {validate.MAX_CYCLES} (default: 20)",
    )
    _add_start(walk, WALK_START, f"start state (default: {WALK_START})")
    _add_sim(walk, seed="the sim's --joint-noise, the reading of each state")


def _video(commands: Commands) -> None:
    video = _policy_command(
        commands,
        "video",
        "render a gait offscreen to MP4 or GIF",
        "film",
        learn="a time-lapse of Q-learning in the sim (as learn --env sim learns): the first "
        "actions at 1x, then every 2nd, 4th, ... action, then the learnt gait walking at 1x",
    )
    video.add_argument(
        "--out",
        type=_output(),
        default="walk.mp4",
        help="output file, .mp4 or .gif, or a device or FIFO (MP4) (default: walk.mp4)",
    )
    seconds = fields(VideoSettings)[0]
    _add_settings(
        video,
        VideoSettings,
        defaults={"seconds": None},
        helps={
            "seconds": f"{seconds.metadata['help']} (default: {seconds.default:g}; with "
            "--learn: of the learnt gait walking at the end, default 6.4)"
        },
    )
    _add_learn_settings(video, "with --learn: actions to learn (epsilon falls over them)")
    _add_sim(video, seed="with --learn, exploration; and the sim's --joint-noise")


def _view(commands: Commands) -> None:
    view = _policy_command(
        commands,
        "view",
        "watch or drive the robot in MuJoCo's viewer",
        "walk",
        learn="watch Q-learning in the sim, live, as learn --env sim learns (its reward: metres "
        "walked minus --fall-penalty); keys change epsilon, alpha, gamma and the speed, skip "
        "ahead, pause and reset (see docs/cli.md: MuJoCo's viewer)",
    )
    view.add_argument(
        "--manual",
        action="store_true",
        help="drive it yourself: arrow keys Right/Down/Left/Up take actions 0/1/2/3, "
        "Enter resets; each transition is printed",
    )
    _add_settings(view, ViewSettings)
    _add_start(
        view, None, f"start state (default: {WALK_START} for a policy, 0 with --manual or --learn)"
    )
    _add_learn_settings(
        view,
        "with --learn: actions over which epsilon falls to --epsilon-final (learning goes on "
        "until the window closes)",
    )
    _add_sim(view, json=False, seed="with --learn, exploration; and the sim's --joint-noise")


def _fidelity(commands: Commands) -> None:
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
        "--body",
        type=lambda text: _checked(table_body, text),
        default=SimSettings().body,
        help=f"{_body_help()} (default: biped)",
    )
    _add_threads(fidelity)
    _add_engine(fidelity, "the physics of the variations")
    _add_out_dir(fidelity, "fidelity-out")
    _add_json(fidelity)


def _demo(commands: Commands) -> None:
    demo = commands.add_parser("demo", help="the whole story in under a minute")
    _add_out_dir(demo, "mjwalker-out")


def _assignment(commands: Commands) -> None:
    parser = commands.add_parser(
        "assignment",
        help="write a student's kit: the lab's notebook without its answers, stubs and checks",
        description="Write the student's kit into DIR (new or empty): lab.ipynb with TODO cells, "
        "student.py (the functions the grader calls, as stubs), test_student.py and a README.",
    )
    parser.add_argument("folder", metavar="DIR", help="where to write the kit")
    parser.add_argument(
        "--solutions",
        action="store_true",
        help="also write solution.py, the reference's answers (for the teacher, not the class)",
    )


def _grade(commands: Commands) -> None:
    questions = ", ".join(f"{name} ({worth:g})" for name, worth in scoring.WORTH.items())
    parser = commands.add_parser(
        "grade",
        help="grade students' notebooks, modules or policy files against the reference",
        description="Grade each SUBMISSION (a student.py, a notebook whose cells tagged 'student' "
        "hold the functions, a policy JSON, or a folder with one of them and optionally "
        f"policy.json) on the table and in physics. Questions: {questions}. The student's code "
        "runs in child processes, each with a time limit, never in this one.",
    )
    parser.add_argument("submissions", nargs="+", metavar="SUBMISSION")
    parser.add_argument(
        "--time-limit",
        type=_number(float, validate.duration_arg("time limit", sandbox.MAX_TIME_LIMIT)),
        default=sandbox.TIME_LIMIT,
        metavar="S",
        help="seconds each question may run the student's code (default: %(default)g)",
    )
    parser.add_argument(
        "--hidden-seed",
        type=_number(int, validate.seed),
        default=scoring.HIDDEN_SEED,
        metavar="N",
        help="the seed of the hidden rewards policy iteration is graded on (set your own)",
    )
    parser.add_argument(
        "--csv", type=_output(), metavar="FILE", help="write one row per submission"
    )
    parser.add_argument(
        "--json", type=_output(), metavar="FILE", help="write every score and reason"
    )


def _web(commands: Commands) -> None:
    parser = commands.add_parser(
        "web",
        help="the lab in a browser: serve web/ on 127.0.0.1, or --export its data",
        description="Serve the page in web/ (its data and node_modules: npm ci --prefix web) as "
        "static files on 127.0.0.1 and print the URL; Ctrl-C ends it. With --export DIR, write "
        "what the page's physics runs on (lab.json, each body's BODY.xml and BODY.mjb) instead.",
    )
    parser.add_argument(
        "--export", metavar="DIR", type=_output("folder"), help="write the page's data into DIR"
    )
    parser.add_argument(
        "--port",
        type=_number(int, lambda value: validate.integer(value, "port", 0, 65535)),
        default=8000,
        help="the port on 127.0.0.1 (default: 8000; 0: any free one)",
    )
    parser.add_argument(
        "--root",
        metavar="DIR",
        help="the page's folder (default: the checkout's web/, else ./web)",
    )


COMMANDS = (
    _solve, _learn, _check, _walk, _video, _view, _fidelity, _demo, sweeping.add_parser,
    _assignment, _grade, _web,
)  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command; it imports no physics, so --help answers at once."""
    parser = _Parser(
        prog="mjwalker", description="Teach a two-legged robot to walk with tabular RL."
    )
    parser.grouped = False
    parser.add_argument("--version", action="version", version=version_line())
    commands = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=_Parser
    )
    for add in COMMANDS:
        add(commands)
    return parser
