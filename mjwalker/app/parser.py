"""The command line's parser: one-line errors that suggest the nearest option, choice or
command, and each command's options in the help's groups (:data:`GROUPS`). The commands' options
are in :mod:`mjwalker.app.arguments`.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from mjwalker.core import validate
from mjwalker.lab import settings
from mjwalker.lab.settings import QSettings, SimSettings, VideoSettings, ViewSettings

EXIT_USAGE = 2


class Parser(argparse.ArgumentParser):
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
        ("learning", ["gamma", "seed", "bodies", "threads", "engine", "device", "skip"]),
        ("learning", [item.name for item in settings.options_of(QSettings)]),
        ("output", ["out", "plot", "json", "csv", "out_dir"]),
        ("output", [item.name for item in settings.options_of(VideoSettings)]),
        ("output", [item.name for item in settings.options_of(ViewSettings)]),
    ]
    name = option.removeprefix("--").replace("-", "_")
    return next((title for title, names in families if name in names), "lab")


class Given(argparse.Action):
    """Stores the option's value, and its name in ``args.given``: the options the command line
    gave, whatever their values (see :func:`given`)."""

    def __call__(self, parser: Any, namespace: Any, values: Any, option: Any = None) -> None:
        setattr(namespace, self.dest, values)
        namespace.given = [*getattr(namespace, "given", []), self.option_strings[0]]


def given(args: argparse.Namespace, options: list[str]) -> list[str]:
    """Those of ``options`` that the command line gave, in their order there."""
    shown = getattr(args, "given", [])
    return [option for option in dict.fromkeys(shown) if option in options]
