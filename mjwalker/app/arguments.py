"""The ``mjwalker`` command line's argument parser: every command's options (the shared ones
are in :mod:`mjwalker.app.options`), checked by the package's own checks, with one-line errors
(exit code 2, :mod:`mjwalker.app.parser`); and the settings the parsed options give. The
commands themselves are in :mod:`mjwalker.app.cli`.
"""

from __future__ import annotations

import argparse
from dataclasses import fields
from typing import Any, TypeVar

from mjwalker.app.options import (
    Commands,
    add_engine,
    add_gamma,
    add_json,
    add_learn_settings,
    add_out_dir,
    add_plot,
    add_q_settings,
    add_reward,
    add_seed,
    add_settings,
    add_sim,
    add_start,
    add_threads,
    body_help,
    checked,
    number,
    option,
    output,
    policy_command,
)
from mjwalker.app.parser import Given, Parser, given
from mjwalker.bodies import registry
from mjwalker.clients.live import SKIP_ACTIONS
from mjwalker.core import validate
from mjwalker.core.versions import version_line
from mjwalker.course import sandbox, scoring
from mjwalker.lab import settings, table
from mjwalker.lab.settings import (
    WALK_START,
    QSettings,
    Settings,
    SimSettings,
    VideoSettings,
    ViewSettings,
)

MAX_LEARNING_BODIES = 1000  # learn --bodies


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
    return [option(name) for name in names if getattr(args, name) is not None]


def refuse_learn_only(args: argparse.Namespace) -> None:
    """Without --learn, the options only --learn takes are a mistake."""
    learn_only = q_options_given(args) + given(args, ["--skip"])
    if learn_only:
        raise validate.InvalidArgumentError(f"{', '.join(learn_only)}: only with --learn")


SIM_ONLY = [
    *(option(item.name) for item in settings.options_of(SimSettings)),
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


def _solve(commands: Commands) -> None:
    solve = commands.add_parser("solve", help="policy iteration on the abstract table")
    add_reward(solve)
    add_gamma(solve)
    add_start(solve, 0, "start state of the shown gait (default: 0)")
    add_plot(solve, "the 16 states with the policy's actions and values")
    add_json(solve)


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
    add_reward(
        learn,
        None,
        f"reward preset ({', '.join(table.REWARDS)}) or a .json/.csv file of 16 rows of 4 "
        "numbers, R[s, a] (default: "
        f"{table.DEFAULT_REWARD} on the table; in the sim, metres walked minus --fall-penalty). "
        "Given with --env sim, each transition gets R[s, a] of the pair the sim observed (the "
        "state it read before the action, the action): a fall gets R of its pair, and "
        "--fall-penalty and the weights are not used",
    )
    add_gamma(learn)
    add_q_settings(learn)
    add_seed(learn)
    add_start(learn, 0, "start state (default: 0)")
    learn.add_argument(
        "--out", type=output(), metavar="FILE", help="save the policy and Q table as JSON"
    )
    learn.add_argument(
        "--bodies",
        type=number(int, lambda n: validate.integer(n, "bodies", 1, MAX_LEARNING_BODIES)),
        action=Given,
        default=1,
        help="sim bodies exploring into the one Q table, --steps transitions in all, each "
        "round's in body order (--env sim, Q-learning) (default: 1)",
    )
    add_threads(learn)
    add_engine(learn, "the bodies' physics (--bodies N)")
    add_settings(learn, SimSettings)
    add_plot(learn, "the learning curve and the Q table")
    add_json(learn)


def _check(commands: Commands) -> None:
    check = commands.add_parser("check", help="every (state, action) in the sim vs the table")
    add_sim(check)


def _walk(commands: Commands) -> None:
    walk = policy_command(commands, "walk", "run a policy in the sim, continuously")
    walk.add_argument(
        "--cycles",
        type=number(int, validate.positive_int_arg("cycles", validate.MAX_CYCLES)),
        default=20,
        help=f"gait cycles to walk, at most {validate.MAX_CYCLES} (default: 20)",
    )
    add_start(walk, WALK_START, f"start state (default: {WALK_START})")
    add_sim(walk)


def _video(commands: Commands) -> None:
    video = policy_command(
        commands,
        "video",
        "render a gait offscreen to MP4 or GIF",
        "film",
        learn="a time-lapse of Q-learning in the sim (as learn --env sim learns): the first "
        "actions at 1x, then every 2nd, 4th, ... action, then the learnt gait walking at 1x",
    )
    video.add_argument(
        "--out",
        type=output(),
        default="walk.mp4",
        help="output file, .mp4 or .gif, or a device or FIFO (MP4) (default: walk.mp4)",
    )
    seconds = fields(VideoSettings)[0]
    add_settings(
        video,
        VideoSettings,
        defaults={"seconds": None},
        helps={
            "seconds": f"{seconds.metadata['help']} (default: {seconds.default:g}; with "
            "--learn: of the learnt gait walking at the end, default 6.4)"
        },
    )
    add_learn_settings(video, "with --learn: actions to learn (epsilon falls over them)")


def _view(commands: Commands) -> None:
    view = policy_command(
        commands,
        "view",
        "watch or drive the robot in MuJoCo's viewer",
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
    add_settings(view, ViewSettings)
    add_start(
        view, None, f"start state (default: {WALK_START} for a policy, 0 with --manual or --learn)"
    )
    add_learn_settings(
        view,
        "with --learn: actions over which epsilon falls to --epsilon-final (learning goes on "
        "until the window closes)",
        json=False,
    )
    view.add_argument(
        "--skip",
        type=number(int, validate.positive_int_arg("skip", validate.MAX_SIM_STEPS)),
        default=SKIP_ACTIONS,
        action=Given,
        help=f"with --learn: actions the Insert key learns without drawing them (default: "
        f"{SKIP_ACTIONS})",
    )


def _fidelity(commands: Commands) -> None:
    fidelity = commands.add_parser(
        "fidelity", help="measure the body as a physicist would: stroke, flight, slip, margins"
    )
    fidelity.add_argument(
        "--variations",
        type=number(int, lambda n: validate.integer(n, "variations", 0, 1000)),
        default=20,
        help="random physics variations to walk (default: 20; 100 for the robustness target)",
    )
    fidelity.add_argument(
        "--body",
        type=lambda text: checked(table_body, text),
        default=SimSettings().body,
        help=f"{body_help()} (default: biped)",
    )
    add_threads(fidelity)
    add_engine(fidelity, "the physics of the variations")
    add_out_dir(fidelity, "fidelity-out")
    add_json(fidelity)


def _demo(commands: Commands) -> None:
    demo = commands.add_parser("demo", help="the whole story in under a minute")
    add_out_dir(demo, "mjwalker-out")


def _sweep(commands: Commands) -> None:
    parser = commands.add_parser(
        "sweep",
        help="run a spec's grid of runs into SQLite (resumable); sweep report DB tables them",
        description="mjwalker sweep SPEC.toml [--db FILE] [--dask ADDRESS] | "
        "mjwalker sweep report DB [--csv | --json] [--plot FILE]",
    )
    parser.add_argument("target", nargs="+", metavar="SPEC.toml | report DB")
    parser.add_argument("--db", help="the results database (default: the spec's name, .db)")
    parser.add_argument(
        "--dask",
        metavar="tcp://HOST:PORT | local:N",
        help="run on a Dask scheduler, or on N worker processes started here (default: threads)",
    )
    parser.add_argument("--threads", type=int, help="the local backend's threads (default: cores)")
    shown = parser.add_mutually_exclusive_group()
    shown.add_argument("--csv", action="store_true", help="report: every row as CSV")
    shown.add_argument("--json", action="store_true", help="report: every row as JSON")
    parser.add_argument("--plot", help="report: draw each learner's speed and cost over the grid")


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
        type=number(float, validate.duration_arg("time limit", sandbox.MAX_TIME_LIMIT)),
        default=sandbox.TIME_LIMIT,
        metavar="S",
        help="seconds each question may run the student's code (default: %(default)g)",
    )
    parser.add_argument(
        "--hidden-seed",
        type=number(int, validate.seed),
        default=scoring.HIDDEN_SEED,
        metavar="N",
        help="the seed of the hidden rewards policy iteration is graded on (set your own)",
    )
    parser.add_argument("--csv", type=output(), metavar="FILE", help="write one row per submission")
    parser.add_argument(
        "--json", type=output(), metavar="FILE", help="write every score and reason"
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
        "--export", metavar="DIR", type=output("folder"), help="write the page's data into DIR"
    )
    parser.add_argument(
        "--port",
        type=number(int, lambda value: validate.integer(value, "port", 0, 65535)),
        default=8000,
        help="the port on 127.0.0.1 (default: 8000; 0: any free one)",
    )
    parser.add_argument(
        "--root",
        metavar="DIR",
        help="the page's folder (default: the checkout's web/, else ./web)",
    )


COMMANDS = (
    _solve, _learn, _check, _walk, _video, _view, _fidelity, _demo, _sweep,
    _assignment, _grade, _web,
)  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command; it imports no physics, so --help answers at once."""
    parser = Parser(
        prog="mjwalker", description="Teach a two-legged robot to walk with tabular RL."
    )
    parser.grouped = False
    parser.add_argument("--version", action="version", version=version_line())
    commands = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=Parser
    )
    for add in COMMANDS:
        add(commands)
    return parser
