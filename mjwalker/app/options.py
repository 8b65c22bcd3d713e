"""The options several commands share (``--reward``, ``--gamma``, the sim's settings, ...), each
parsed by an argparse type that the package's own checks validate (:mod:`mjwalker.core.validate`,
:mod:`mjwalker.lab.settings`), so that a bad value is a one-line usage error (exit code 2).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import Field, fields
from typing import Any

from mjwalker.app.parser import Given
from mjwalker.bodies import registry
from mjwalker.core import validate
from mjwalker.core.errors import MjwalkerError
from mjwalker.lab import settings, table
from mjwalker.lab.settings import GAMMA, QSettings, Settings, SimSettings

Commands = Any  # argparse's subparsers action


def checked(check: Callable[[Any], Any], value: Any) -> Any:
    """``check(value)``, its error an argparse one (a one-line usage error, exit code 2)."""
    try:
        return check(value)
    except MjwalkerError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def number(kind: Callable[[str], Any], check: Callable[[Any], Any]) -> Callable[[str], Any]:
    """An argparse type that parses with ``kind`` and validates with the shared validation layer."""

    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            what = "an integer" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"not {what}: {validate._describe(text)}") from None
        return checked(check, value)

    return parse


def output(what: str = "file") -> Callable[[str], str]:
    """An argparse type for an output's name: ``--out ''`` is refused, not skipped."""
    return lambda text: checked(lambda name: validate.output_name(name, "the name", what), text)


def _parse(item: Field) -> Callable[[str], Any]:
    """The argparse type of a settings field: parsed as its ``kind``, checked by its ``check``."""
    kind, check = item.metadata["kind"], item.metadata["check"]
    if item.name == "body":
        return lambda text: checked(_known_body, text)
    if kind is str:
        return lambda text: checked(check, text)
    return number(kind, check)


def option(name: str) -> str:
    """The option of a settings field: ``--action-time`` for ``action_time``."""
    return f"--{name.replace('_', '-')}"


def _shown(value: Any) -> str:
    return (
        "the model" if value is None else f"{value:g}" if isinstance(value, float) else str(value)
    )


def add_settings(
    parser: argparse.ArgumentParser,
    family: type[Settings],
    *,
    defaults: dict[str, Any] | None = None,
    helps: dict[str, str] | None = None,
) -> None:
    """One option per field of a settings family (``--action-time``, ...), each checked by its
    field's check; ``defaults`` and ``helps`` replace a field's own."""
    helps = {"body": body_help(), **(helps or {})} if family is SimSettings else helps
    for item in settings.options_of(family):
        default = (defaults or {}).get(item.name, item.default)
        what = (helps or {}).get(item.name, item.metadata["help"])
        parser.add_argument(
            option(item.name),
            type=_parse(item),
            action=Given,
            default=default,
            help=what if "(default" in what else f"{what} (default: {_shown(default)})",
        )


def _known_body(text: str) -> str:
    """``text`` if the registry knows it as a body's name or reads it as a pose map."""
    registry.get(validate.body(text))
    return text


def body_help() -> str:
    return (
        f"the body: {', '.join(registry.table_bodies())}, or a pose map FILE.toml "
        "(docs/bodies.md: Your own body)"
    )


def add_q_settings(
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
    add_settings(parser, QSettings, defaults=dict.fromkeys(helps), helps=helps)


def add_reward(
    parser: argparse.ArgumentParser,
    default: str | None = table.DEFAULT_REWARD,
    what: str = f"reward preset ({', '.join(table.REWARDS)}) or a .json/.csv file of 16 rows of "
    f"4 numbers (default: {table.DEFAULT_REWARD})",
) -> None:
    parser.add_argument("--reward", default=default, metavar="PRESET|FILE", help=what)


def add_gamma(parser: argparse.ArgumentParser, default: float | None = GAMMA) -> None:
    parser.add_argument(
        "--gamma",
        type=number(float, validate.gamma),
        default=default,
        help=f"discount factor in (0, 1) (default: {GAMMA})",
    )


def add_start(parser: argparse.ArgumentParser, default: int | None, what: str) -> None:
    parser.add_argument(
        "--start", type=number(int, validate.state), default=default, help=f"{what}"
    )


def policy_command(
    commands: Commands, name: str, what: str, verb: str = "walk", learn: str = ""
) -> argparse.ArgumentParser:
    """A command that acts out a policy (its help: ``what``; ``verb``: what it does with the
    policy), and where the policy comes from: --reward (solved), --policy (a file) or, where
    ``learn`` says what it does, --learn (learnt while filming or watching), one at most."""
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


def add_learn_settings(parser: argparse.ArgumentParser, steps_help: str, json: bool = True) -> None:
    """What --learn learns with: --gamma and Q-learning's options, unset unless given (the sim's
    preset fills them in; ``steps_help`` says what --steps counts); then the sim's options
    (:func:`add_sim`), its seed drawing --learn's exploration too."""
    add_gamma(parser, None)
    add_q_settings(parser, steps_help=steps_help, sim_only=True)
    add_sim(parser, json, seed="with --learn, exploration; and the sim's --joint-noise")


def add_plot(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument("--plot", type=output(), metavar="FILE.png", help=f"draw {what} into a PNG")


def add_seed(
    parser: argparse.ArgumentParser,
    what: str = "exploration, and the sim's --joint-noise",
) -> None:
    parser.add_argument(
        "--seed",
        type=number(int, validate.seed),
        default=None,
        help=f"random seed: {what} (default: fresh entropy)",
    )


def add_json(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON instead of a report")


def add_out_dir(parser: argparse.ArgumentParser, default: str) -> None:
    parser.add_argument(
        "--out-dir",
        type=output("folder"),
        default=default,
        help=f"where to write (default: {default})",
    )


def add_sim(
    parser: argparse.ArgumentParser,
    json: bool = True,
    seed: str = "the sim's --joint-noise, the reading of each state",
) -> None:
    """The sim's settings, the seed (``seed`` says what it draws), and --json for commands that
    have it."""
    add_settings(parser, SimSettings)
    add_seed(parser, seed)
    if json:
        add_json(parser)


def add_threads(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--threads",
        type=number(int, lambda n: validate.integer(n, "threads", 1, 256)),
        action=Given,
        default=None,
        help="threads stepping the bodies (default: the machine's cores); results do not "
        "depend on it",
    )


def add_engine(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument(
        "--engine",
        choices=["c", "warp"],
        action=Given,
        default="c",
        help=f"{what}: c, MuJoCo's C engine, the reference; or warp, MuJoCo Warp, within "
        'docs/warp.md\'s tolerances of it (pip install "mjwalker[gpu]") (default: c)',
    )
    parser.add_argument(
        "--device",
        action=Given,
        default=None,
        help="with --engine warp, Warp's device: cuda (a GPU) or cpu (slower than the C engine: "
        "for checks) (default: a GPU where there is one)",
    )
