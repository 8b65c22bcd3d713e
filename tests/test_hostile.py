"""The hostile battery: bad input to the CLI and the API, as one table of cases each.

Every CLI case must end with exit code 2 and one line on stderr (no traceback), leave the folder it
ran in as it was (no partial or temporary file) and leave /dev/null and /dev/full devices. Every API
case must raise the documented exception with a one-line message. Tests after the tables cover
what a table cannot: sinks, FIFOs, symlinks, signals, a full disk, threads, memory and exactness.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from mjwalker.app import cli
from mjwalker.clients import render
from mjwalker.core import files, validate
from mjwalker.core.errors import (
    ConcurrentUseError,
    InvalidArgumentError,
    InvalidFileError,
    InvalidModelError,
    ModelNotFoundError,
    OutputError,
    PhysicsError,
)
from mjwalker.lab import solvers, table
from mjwalker.physics import sim
from mjwalker.physics.measure import ARENA

LONG = "a" * 300  # longer than any file system allows a name
ROW = "[0, 0, 0, 0]"


def reward_json(last_row: str) -> str:
    return "[" + ",".join([ROW] * 15 + [last_row]) + "]"


def reward_csv(last_row: str) -> str:
    return "\n".join(["0,0,0,0"] * 15 + [last_row]) + "\n"


# Files each CLI case can name as {tmp}/NAME; written before every case.
FILES = {
    "deep.json": "[" * 100_000 + "]" * 100_000,
    "digits.json": reward_json("[0, 0, 0, " + "9" * 5000 + "]"),
    "nan.json": reward_json("[0, NaN, 0, 0]"),
    "infinity.json": reward_json("[0, 0, Infinity, 0]"),
    "minus-infinity.json": reward_json("[-Infinity, 0, 0, 0]"),
    "big.json": reward_json("[0, 1e400, 0, 0]"),
    "minus-big.json": reward_json("[0, -1e400, 0, 0]"),
    "scale.json": json.dumps([[1e307] * 4] * 16),
    "e300.json": json.dumps([[1e300] * 4] * 16),
    "empty.json": "",
    "blank.json": "  \n\n",
    "bom-only.csv": "\ufeff",
    "shape.json": "[[1, 2, 3, 4]]",
    "ragged.json": json.dumps([[0] * 4] * 15 + [[0] * 3]),
    "strings.json": json.dumps([["a"] * 4] * 16),
    "bools.json": json.dumps([[True] * 4] * 16),
    "dict.json": json.dumps({"x": 1}),
    "scalar.json": "3",
    "truncated.json": "[[1, 2,",
    "big.csv": reward_csv("0,1e400,0,0"),
    "nan.csv": reward_csv("0,nan,0,0"),
    "inf.csv": reward_csv("0,0,inf,0"),
    "digits.csv": reward_csv("0,0,0," + "9" * 5000),
    "words.csv": "a,b,c,d\n",
    "short.csv": "0,0,0,0\n" * 3,
    "wide.csv": "0,0,0,0,0\n" * 16,
    "r.txt": "0",
    "policy-nan.json": "[0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, NaN]",
    "policy-4.json": json.dumps([0] * 15 + [4]),
    "policy-17.json": json.dumps([0] * 17),
    "policy-float.json": json.dumps([0.5] * 16),
    "policy-key.json": json.dumps({"Q": []}),
    "policy-deep.json": '{"policy": ' + "[" * 50 + "]" * 50 + "}",
    "policy-digits.json": json.dumps({"policy": [0] * 15}).replace("]", ", " + "7" * 5000 + "]"),
    "binary.json": "\udcff",  # written as an invalid UTF-8 byte (see write_files)
    "large.json": "[" + "0," * 600_000 + "0]",  # over the 1 MiB limit
    "file.txt": "a regular file",
}
FOLDERS = ["folder.json", "folder"]

CLI_CASES = [
    # solve: gamma, start, reward presets and files
    ("solve --gamma 1", "gamma must be in (0, 1)"),
    ("solve --gamma 0", "gamma must be in (0, 1)"),
    ("solve --gamma -0.5", "gamma must be in (0, 1)"),
    ("solve --gamma nan", "gamma must be in (0, 1)"),
    ("solve --gamma inf", "gamma must be in (0, 1)"),
    ("solve --gamma 1e400", "gamma must be in (0, 1)"),
    ("solve --gamma x", "not a number"),
    ("solve --gamma " + "9" * 5000, "gamma must be in (0, 1)"),
    ("solve --start 16", "state must be in 0..15"),
    ("solve --start -1", "state must be in 0..15"),
    ("solve --start 1.5", "not an integer"),
    ("solve --start " + "9" * 5000, "not an integer"),
    ("solve --reward fast", "unknown reward preset"),
    ("solve --reward {tmp}/missing.json", "not found"),
    ("solve --reward {tmp}/deep.json", "deeper than 8 levels"),
    ("solve --reward {tmp}/digits.json", "beyond float range"),
    ("solve --reward {tmp}/nan.json", "NaN is not a finite number"),
    ("solve --reward {tmp}/infinity.json", "Infinity is not a finite number"),
    ("solve --reward {tmp}/minus-infinity.json", "-Infinity is not a finite number"),
    ("solve --reward {tmp}/big.json", "1e400 is beyond float range"),
    ("solve --reward {tmp}/minus-big.json", "-1e400 is beyond float range"),
    ("solve --reward {tmp}/scale.json", "scale the rewards down"),
    ("solve --reward {tmp}/e300.json --gamma 0.9999999", "scale the rewards down"),
    ("solve --reward {tmp}/empty.json", "empty"),
    ("solve --reward {tmp}/blank.json", "empty"),
    ("solve --reward {tmp}/bom-only.csv", "empty"),
    ("solve --reward {tmp}/shape.json", "shape 16x4, got 1x4"),
    ("solve --reward {tmp}/ragged.json", "16 rows of 4"),
    ("solve --reward {tmp}/strings.json", "16 rows of 4"),
    ("solve --reward {tmp}/bools.json", "16 rows of 4"),
    ("solve --reward {tmp}/dict.json", "16 rows of 4"),
    ("solve --reward {tmp}/scalar.json", "shape 16x4, got a scalar"),
    ("solve --reward {tmp}/truncated.json", "malformed JSON"),
    ("solve --reward {tmp}/big.csv", "1e400 is beyond float range"),
    ("solve --reward {tmp}/nan.csv", "nan is not a finite number"),
    ("solve --reward {tmp}/inf.csv", "inf is not a finite number"),
    ("solve --reward {tmp}/digits.csv", "beyond float range"),
    ("solve --reward {tmp}/words.csv", "not all numbers"),
    ("solve --reward {tmp}/short.csv", "shape 16x4, got 3x4"),
    ("solve --reward {tmp}/wide.csv", "shape 16x4, got 16x5"),
    ("solve --reward {tmp}/r.txt", "unknown reward preset"),
    ("solve --reward {tmp}/binary.json", "not UTF-8"),
    ("solve --reward {tmp}/large.json", "larger than 1024 KiB"),
    ("solve --reward {tmp}/folder.json", "is a folder"),
    # learn: counts, rates, outputs
    ("learn --steps 0", "steps must be in 1..100000000"),
    ("learn --steps -5", "steps must be in 1..100000000"),
    ("learn --steps 100000001", "steps must be in 1..100000000"),
    ("learn --steps 10000000000000", "steps must be in 1..100000000"),
    ("learn --steps " + "9" * 5000, "not an integer"),
    ("learn --steps 1e3", "not an integer"),
    ("learn --env sim --steps 100001", "steps must be in 1..100000,"),
    ("learn --eta 0", "eta must be in (0, 1]"),
    ("learn --eta 1.5", "eta must be in (0, 1]"),
    ("learn --epsilon -0.1", "epsilon must be in [0, 1]"),
    ("learn --epsilon-final 2", "epsilon must be in [0, 1]"),
    ("learn --q0 inf", "q0 must be in"),
    ("learn --q0 1e7", "q0 must be in"),
    ("learn --seed -1", "seed must be >= 0, got -1"),
    ("learn --seed 1.5", "not an integer"),
    ("learn --gamma 1", "gamma must be in (0, 1)"),
    ("learn --start 16", "state must be in 0..15"),
    ("learn --method model", "--env sim"),
    ("learn --env moon", "invalid choice"),
    ("learn --reward {tmp}/nan.json --steps 10", "NaN is not a finite number"),
    ("learn --steps 10 --out {tmp}", "is a folder"),
    ("learn --steps 10 --out {tmp}/folder", "is a folder"),
    ("learn --steps 10 --out {tmp}/nope/p.json", "does not exist"),
    ("learn --steps 10 --out {tmp}/" + LONG + ".json", "File name too long"),
    ("learn --steps 10 --out {tmp}/" + LONG + "/p.json", "File name too long"),
    ("learn --steps 10 --out /dev/full", "No space left on device"),
    ("learn --steps 10 --out {tmp}/file.txt/p.json", "Not a directory"),
    ("learn --steps 10 --out /proc/mjwalker-p.json", "cannot write here"),
    ("learn --env sim --action-time 0.004 --steps 10", "too short to ease a leg"),
    ("learn --env sim --action-time 11 --steps 10", "action_time must be in (0, 10]"),
    ("learn --action-time 0", "action_time must be in (0, 10]"),
    # walk
    ("walk --cycles 0", "cycles must be in 1..1000,"),
    ("walk --cycles 1001", "cycles must be in 1..1000,"),
    ("walk --cycles 100000", "cycles must be in 1..1000,"),
    ("walk --cycles " + "9" * 5000, "not an integer"),
    ("walk --action-time 0.002", "too short to ease a leg"),
    ("walk --action-time nan", "action_time must be in (0, 10]"),
    ("walk --start 16", "state must be in 0..15"),
    ("walk --policy {tmp}/missing.json", "not found"),
    ("walk --policy {tmp}/policy-deep.json", "deeper than 8 levels"),
    ("walk --policy {tmp}/policy-nan.json", "NaN is not a finite number"),
    ("walk --policy {tmp}/policy-4.json", "action must be in 0..3, got 4"),
    ("walk --policy {tmp}/policy-17.json", "16 actions"),
    ("walk --policy {tmp}/policy-float.json", "integer"),
    ("walk --policy {tmp}/policy-key.json", 'no "policy" key'),
    ("walk --policy {tmp}/policy-digits.json", "beyond float range"),
    ("walk --policy /dev/zero", "larger than 1024 KiB"),
    ("walk --policy {tmp}", "is a folder"),
    ("walk --policy {tmp}/large.json", "larger than 1024 KiB"),
    ("walk --reward walk --policy {tmp}/policy-4.json", "not allowed with argument"),
    ("walk --reward {tmp}/deep.json", "deeper than 8 levels"),
    # check
    ("check --action-time 0.004", "use at least 0.005 s"),
    ("check --action-time -1", "action_time must be in (0, 10]"),
    # video: counts, sizes, outputs
    ("video --seconds 0.01 --out {tmp}/v.mp4", "no frame"),
    ("video --seconds 0.001 --fps 1 --out {tmp}/v.gif", "no frame"),
    ("video --seconds 0 --out {tmp}/v.mp4", "seconds must be in (0, 3600]"),
    ("video --seconds 3601 --out {tmp}/v.mp4", "seconds must be in (0, 3600]"),
    ("video --seconds nan --out {tmp}/v.mp4", "seconds must be in (0, 3600]"),
    ("video --seconds 3600 --fps 240 --out {tmp}/v.mp4", "more than the limit of 108000"),
    ("video --fps 0 --out {tmp}/v.mp4", "fps must be in 1..240"),
    ("video --fps 241 --out {tmp}/v.mp4", "fps must be in 1..240"),
    ("video --width 0 --out {tmp}/v.mp4", "width must be in 1..1280"),
    ("video --width 1281 --out {tmp}/v.mp4", "width must be in 1..1280"),
    ("video --height 721 --out {tmp}/v.mp4", "height must be in 1..720"),
    ("video --width 1e3 --out {tmp}/v.mp4", "not an integer"),
    ("video --out {tmp}/v.avi", "must end in .mp4 or .gif"),
    ("video --out {tmp}/folder", "must end in .mp4 or .gif"),
    ("video --out {tmp}/folder.json", "must end in .mp4 or .gif"),
    ("video --out {tmp}/nope/v.mp4", "does not exist"),
    ("video --out {tmp}/" + LONG + ".mp4", "File name too long"),
    ("video --out {tmp}/file.txt/v.mp4", "Not a directory"),
    ("video --out /proc/mjwalker-v.gif", "cannot write here"),
    ("video --seconds 0.1 --out /dev/full", "could not write the video"),
    ("video --camera nope --seconds 0.1 --out {tmp}/v.mp4", "unknown camera"),
    ("video --policy {tmp}/policy-deep.json --out {tmp}/v.mp4", "deeper than 8 levels"),
    # plots
    ("solve --plot {tmp}/p.svg", "plot names must end in .png"),
    ("solve --plot {tmp}/nope/p.png", "does not exist"),
    ("solve --plot {tmp}/" + LONG + ".png", "File name too long"),
    ("solve --plot {tmp}/folder", "plot names must end in .png"),
    ("solve --plot /dev/full", "No space left on device"),
    ("learn --steps 10 --plot {tmp}/file.txt/p.png", "Not a directory"),
    ("learn --steps 10 --plot /proc/mjwalker-p.png", "cannot write here"),
    # view: its options are checked before any window opens
    ("view --seconds 0", "seconds must be in (0, 86400]"),
    ("view --seconds 86401", "seconds must be in (0, 86400]"),
    ("view --speed 0", "speed must be in [0.01, 100]"),
    ("view --speed 101", "speed must be in [0.01, 100]"),
    ("view --start 16", "state must be in 0..15"),
    ("view --policy {tmp}/policy-nan.json --seconds 1", "NaN is not a finite number"),
    # demo: the output folder
    ("sweep {tmp}/missing.toml", "no spec"),
    ("sweep {tmp}/big.json", "not readable TOML"),
    ("sweep one.toml two.toml", "give one spec"),
    ("sweep report {tmp}/missing.db", "no sweep database"),
    ("sweep report {tmp}/big.json", "not a sweep database"),
    ("demo --out-dir {tmp}/file.txt", "exists and is not a folder"),
    ("demo --out-dir {tmp}/file.txt/sub", "cannot create the folder"),
    ("demo --out-dir {tmp}/" + LONG, "File name too long"),
    ("demo --out-dir /proc/mjwalker-demo", "cannot create the folder"),
    # fidelity: its count and its output folder, before any measuring
    ("fidelity --variations 1001", "variations must be in 0..1000"),
    ("fidelity --variations -1", "variations must be in 0..1000"),
    ("fidelity --out-dir {tmp}/file.txt", "exists and is not a folder"),
    ("fidelity --out-dir /proc/mjwalker-fidelity", "cannot create the folder"),
    # the command line itself
    ("", "the following arguments are required"),
    ("walk-backwards", "invalid choice"),
    ("solve --bogus", "unknown option --bogus"),
    # assignment: the kit's folder, never written over; grade: what is handed in, the limits
    ("assignment {tmp}/file.txt", "exists and is not a folder"),
    ("assignment /proc/mjwalker-kit", "cannot create the folder"),
    ("grade {tmp}/missing.py", "no such file or folder"),
    ("grade {tmp}/file.txt", "a submission is a .py module, a .ipynb notebook"),
    ("grade {tmp}/big.json", "big.json"),
    ("grade student.py --time-limit 0", "time limit must be in (0, 3600]"),
    ("grade student.py --hidden-seed -1", "seed must be >= 0"),
    ("grade {tmp}/file.txt --csv /proc/class.csv", "a submission is a .py module"),
    # web: the port and the export's folder
    ("web --port 70000", "port must be in 0..65535"),
    ("web --port x", "not an integer"),
    ("web --export {tmp}/file.txt", "exists and is not a folder"),
    ("web --root {tmp}", "no page in"),
]


def write_files(folder: Path) -> None:
    for name, content in FILES.items():
        data = content.encode("utf-8", "surrogateescape")
        (folder / name).write_bytes(data)
    for name in FOLDERS:
        (folder / name).mkdir()


def listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def devices_intact() -> bool:
    return all(stat.S_ISCHR(os.stat(device).st_mode) for device in ("/dev/null", "/dev/full"))


def run_cli(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        code = cli.main(argv)
    except SystemExit as stop:
        code = stop.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(("command", "message"), CLI_CASES, ids=[c[:60] for c, _ in CLI_CASES])
def test_cli_rejects_in_one_line_and_leaves_nothing(command, message, tmp_path, capsys):
    write_files(tmp_path)
    before = listing(tmp_path)
    argv = [part.replace("{tmp}", str(tmp_path)) for part in command.split()]
    code, out, err = run_cli(argv, capsys)
    assert code == 2, (out, err)
    assert err.count("\n") == 1 and "Traceback" not in err
    assert message in err, err
    assert listing(tmp_path) == before  # no partial or temporary file
    assert devices_intact()


# -- the API --------------------------------------------------------------------------------------


class Returns:
    """An env whose go() returns ``outcome`` whatever the action."""

    n_states, n_actions = 16, 4

    def __init__(self, outcome, state=0):
        self.outcome, self.state = outcome, state

    def go(self, a):
        return self.outcome


class GymLike:
    """Just what makes an object look like a Gymnasium env."""

    action_space = None

    def step(self, action):
        return 0, 0.0, False, False, {}


WALK = table.REWARDS["walk"]
TRANS = np.array(table.TRANS)
HALF = TRANS.astype(float)
HALF[3, 2] = 0.5
MODELS = Path(__file__).resolve().parent.parent / "models"


def dm_step(**task_kwargs) -> None:
    import mjwalker.clients.dm

    env = mjwalker.clients.dm.load(**task_kwargs)
    env.reset()
    env.step(1)


def model_file(tmp: Path, name: str, xml: str) -> str:
    path = tmp / name
    path.write_text(xml)
    return str(path)


API_CASES = [
    # q_learning: what the env returns
    (
        "state -1",
        lambda t: solvers.q_learning(Returns((-1, 0.0)), 5),
        InvalidArgumentError,
        r"Returns\.go\(\d\) returned state -1: states must be integers in 0\.\.15",
    ),
    (
        "state 99",
        lambda t: solvers.q_learning(Returns((99, 0.0)), 5),
        InvalidArgumentError,
        "returned state 99",
    ),
    (
        "state 1.0",
        lambda t: solvers.q_learning(Returns((1.0, 0.0)), 5),
        InvalidArgumentError,
        "returned state 1.0",
    ),
    (
        "state True",
        lambda t: solvers.q_learning(Returns((True, 0.0)), 5),
        InvalidArgumentError,
        "returned state True",
    ),
    (
        "state '1'",
        lambda t: solvers.q_learning(Returns(("1", 0.0)), 5),
        InvalidArgumentError,
        "returned state '1'",
    ),
    (
        "reward NaN",
        lambda t: solvers.q_learning(Returns((1, float("nan"))), 5),
        InvalidArgumentError,
        "returned reward nan: rewards must be finite",
    ),
    (
        "reward inf",
        lambda t: solvers.q_learning(Returns((1, float("inf"))), 5),
        InvalidArgumentError,
        "returned reward inf",
    ),
    (
        "reward 1e308",
        lambda t: solvers.q_learning(Returns((1, 1e308)), 5),
        InvalidArgumentError,
        "at most 1e\\+305",
    ),
    (
        "reward 'x'",
        lambda t: solvers.q_learning(Returns((1, "x")), 5),
        InvalidArgumentError,
        "returned reward 'x': rewards must be numbers",
    ),
    (
        "reward None",
        lambda t: solvers.q_learning(Returns((1, None)), 5),
        InvalidArgumentError,
        "returned reward None",
    ),
    (
        "outcome (1,)",
        lambda t: solvers.q_learning(Returns((1,)), 5),
        InvalidArgumentError,
        r"must return \(state, reward\)",
    ),
    (
        "outcome None",
        lambda t: solvers.q_learning(Returns(None), 5),
        InvalidArgumentError,
        r"must return \(state, reward\)",
    ),
    (
        "start state 16",
        lambda t: solvers.q_learning(Returns((1, 0.0), state=16), 5),
        InvalidArgumentError,
        r"Returns\.state: state must be in 0\.\.15",
    ),
    (
        "gymnasium env",
        lambda t: solvers.q_learning(GymLike(), 5),
        TypeError,
        "GymLike is a Gymnasium env: .* wrap",
    ),
    (
        "real gymnasium env",
        lambda t: solvers.q_learning(__import__("gymnasium").make("mjwalker/WalkerTable-v0"), 5),
        TypeError,
        "is a Gymnasium env",
    ),
    ("no go()", lambda t: solvers.q_learning(object(), 5), TypeError, "object has no go"),
    (
        "steps 10**9",
        lambda t: solvers.q_learning(table.Environment(), 10**9),
        InvalidArgumentError,
        "steps must be in 1..100000000",
    ),
    (
        "steps 1.5",
        lambda t: solvers.q_learning(table.Environment(), 1.5),
        InvalidArgumentError,
        "steps must be an integer",
    ),
    (
        "n_states 10**6",
        lambda t: solvers.q_learning(table.Environment(), 5, n_states=10**6),
        InvalidArgumentError,
        "n_states must be in 1..4096",
    ),
    (
        "epsilon_final 2",
        lambda t: solvers.q_learning(table.Environment(), 5, epsilon_final=2),
        InvalidArgumentError,
        "epsilon must be in",
    ),
    (
        "q0 nan",
        lambda t: solvers.q_learning(table.Environment(), 5, q0=float("nan")),
        InvalidArgumentError,
        "q0 must be in",
    ),
    # policy iteration and friends: tables
    (
        "trans 0x4",
        lambda t: solvers.policy_iteration(np.zeros((0, 4)), np.zeros((0, 4)), 0.9),
        InvalidArgumentError,
        "got 0x4",
    ),
    (
        "trans 0.5",
        lambda t: solvers.policy_iteration(HALF, WALK, 0.9),
        InvalidArgumentError,
        "integer states, got 0.5 at row 3, column 2",
    ),
    (
        "trans nan",
        lambda t: solvers.policy_iteration(np.full((16, 4), np.nan), WALK, 0.9),
        InvalidArgumentError,
        "integer states, got nan",
    ),
    (
        "trans -1",
        lambda t: solvers.policy_iteration(TRANS - 1, WALK, 0.9),
        InvalidArgumentError,
        r"states in 0\.\.15, got -1",
    ),
    (
        "trans 16",
        lambda t: solvers.policy_iteration(TRANS + 1, WALK, 0.9),
        InvalidArgumentError,
        r"states in 0\.\.15, got 16",
    ),
    (
        "trans 3-D",
        lambda t: solvers.policy_iteration(np.zeros((2, 2, 2)), WALK, 0.9),
        InvalidArgumentError,
        "trans must be a matrix",
    ),
    (
        "trans strings",
        lambda t: solvers.policy_iteration([["a"]], WALK, 0.9),
        InvalidArgumentError,
        "trans must be a matrix",
    ),
    (
        "trans ragged",
        lambda t: solvers.policy_iteration([[0], [0, 1]], WALK, 0.9),
        InvalidArgumentError,
        "trans must be a matrix",
    ),
    (
        "trans 5000 states",
        lambda t: solvers.policy_iteration(np.zeros((5000, 1), int), np.zeros((5000, 1)), 0.9),
        InvalidArgumentError,
        "1..4096 rows",
    ),
    (
        "reward shape",
        lambda t: solvers.policy_iteration(TRANS, np.zeros((4, 16)), 0.9),
        InvalidArgumentError,
        "shape 16x4, got 4x16",
    ),
    (
        "reward nan",
        lambda t: solvers.policy_iteration(TRANS, np.full((16, 4), np.nan), 0.9),
        InvalidArgumentError,
        "finite numbers",
    ),
    (
        "reward 1e307",
        lambda t: solvers.policy_iteration(TRANS, WALK * 1e307, 0.9),
        InvalidArgumentError,
        "scale the rewards down",
    ),
    (
        "reward 1e300, gamma near 1",
        lambda t: solvers.policy_iteration(TRANS, WALK * 1e300, 0.9999999),
        InvalidArgumentError,
        "scale the rewards down",
    ),
    (
        "gamma 1",
        lambda t: solvers.policy_iteration(TRANS, WALK, 1.0),
        InvalidArgumentError,
        r"gamma must be in \(0, 1\)",
    ),
    (
        "evaluate policy 4",
        lambda t: solvers.evaluate([4] * 16, TRANS, WALK, 0.9),
        InvalidArgumentError,
        r"action must be in 0\.\.3",
    ),
    (
        "rollout trans 0.5",
        lambda t: solvers.rollout([0] * 16, HALF, 0, 3),
        InvalidArgumentError,
        "integer states",
    ),
    (
        "gait_cycle short policy",
        lambda t: solvers.gait_cycle([0] * 3, TRANS),
        InvalidArgumentError,
        "16 actions",
    ),
    # the sim and its model
    (
        "model without the walker",
        lambda t: sim.WalkerSim(
            model_path=model_file(
                t,
                "e.xml",
                "<mujoco><worldbody><geom name='floor' type='plane' size='1 1 1'/>"
                "</worldbody></mujoco>",
            )
        ),
        InvalidModelError,
        "not the walker model, it lacks joint rootx, joint rootz",
    ),
    (
        "broken XML",
        lambda t: sim.WalkerSim(model_path=model_file(t, "b.xml", "<mujoco><world")),
        InvalidModelError,
        "MuJoCo cannot load it: XML",
    ),
    (
        "unknown element",
        lambda t: sim.WalkerSim(
            model_path=model_file(t, "u.xml", "<mujoco><worldbody><robot/></worldbody></mujoco>")
        ),
        InvalidModelError,
        "MuJoCo cannot load it",
    ),
    (
        "missing model",
        lambda t: sim.WalkerSim(model_path=t / "none.xml"),
        ModelNotFoundError,
        "model file not found",
    ),
    (
        "model is a folder",
        lambda t: sim.WalkerSim(model_path=t),
        ModelNotFoundError,
        "model file not found",
    ),
    (
        "action_time 0.004",
        lambda t: sim.WalkerSim(action_time=0.004),
        InvalidArgumentError,
        "too short to ease a leg",
    ),
    (
        "action_time 11",
        lambda t: sim.WalkerSim(action_time=11),
        InvalidArgumentError,
        r"action_time must be in \(0, 10\]",
    ),
    ("start state 16", lambda t: sim.WalkerSim(16), InvalidArgumentError, "state must be in"),
    (
        "dm action_time 0.004",
        lambda t: dm_step(action_time=0.004),
        InvalidArgumentError,
        "too short to ease a leg",
    ),
    ("action 4", lambda t: sim.WalkerSim().go(4), InvalidArgumentError, "action must be in"),
    # outputs and inputs
    (
        "write to /dev/full",
        lambda t: files.write_json("/dev/full", {}),
        OutputError,
        "No space left on device",
    ),
    (
        "empty name",
        lambda t: files.write_json("", {}),
        InvalidArgumentError,
        "the output is empty: name the file to write",
    ),
    (
        "empty folder name",
        lambda t: files.make_folder(""),
        InvalidArgumentError,
        "the output folder is empty: name the folder to write",
    ),
    (
        "name with a NUL byte",
        lambda t: files.write_json(t / "a\0b.json", {}),
        OutputError,
        "null byte",
    ),
    (
        "name too long",
        lambda t: files.write_json(t / (LONG + ".json"), {}),
        OutputError,
        "File name too long",
    ),
    (
        "write NaN",
        lambda t: files.write_json(t / "n.json", {"x": float("nan")}),
        InvalidArgumentError,
        "NaN or infinity cannot be written as JSON",
    ),
    (
        "video of no frame",
        lambda t: render.record_walk([0] * 16, t / "v.mp4", seconds=0.001),
        InvalidArgumentError,
        "no frame",
    ),
    (
        "video too large",
        lambda t: render.record_walk([0] * 16, t / "v.mp4", width=1281),
        InvalidArgumentError,
        "larger than the offscreen buffer 1280x720",
    ),
    (
        "table env state 16",
        lambda t: table.Environment(16),
        InvalidArgumentError,
        "state must be in",
    ),
    (
        "reward file of a folder",
        lambda t: files.read_reward_file(t),
        InvalidFileError,
        "must end in .json or .csv",
    ),
]


@pytest.mark.parametrize(
    ("run", "error", "message"), [case[1:] for case in API_CASES], ids=[c[0] for c in API_CASES]
)
def test_api_raises_the_documented_error_in_one_line(run, error, message, tmp_path):
    before = listing(tmp_path)
    with pytest.raises(error, match=message) as raised:
        run(tmp_path)
    assert "\n" not in str(raised.value)
    after = [name for name in listing(tmp_path) if not name.endswith(".xml")]
    assert after == [name for name in before if not name.endswith(".xml")]


def test_every_command_meets_the_battery():
    # a command added without hostile cases would go unchecked
    battered = {command.split()[0] for command, _ in CLI_CASES if command.split()}
    assert battered >= set(cli.COMMANDS)


# -- sinks, FIFOs, symlinks and permissions --------------------------------------------------------


@pytest.mark.parametrize(
    "argv",
    [
        ["learn", "--steps", "10", "--out", "/dev/null"],
        ["solve", "--plot", "/dev/null"],
        ["video", "--seconds", "0.1", "--width", "64", "--height", "48", "--out", "/dev/null"],
        [
            "video",
            "--seconds",
            "0.1",
            "--width",
            "3",
            "--height",
            "3",
            "--out",
            "/dev/null",
            "--json",
        ],
    ],
)
def test_dev_null_is_a_sink_and_stays_a_device(argv, capsys):
    code, out, _ = run_cli(argv, capsys)
    assert code == 0 and "/dev/null" in out
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode) and devices_intact()


def read_fifo(path: Path, into: list) -> threading.Thread:
    def drain() -> None:
        with open(path, "rb") as fifo:
            into.append(fifo.read())

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    return reader


@pytest.mark.parametrize(
    ("name", "argv", "magic"),
    [
        ("p.json", ["learn", "--steps", "10"], b"{"),
        ("v.mp4", ["video", "--seconds", "0.2", "--width", "64", "--height", "48"], b"ftyp"),
        ("v.gif", ["video", "--seconds", "0.2", "--width", "64", "--height", "48"], b"GIF8"),
    ],
)
def test_fifo_outputs_are_streamed_not_replaced(name, argv, magic, tmp_path, capsys):
    fifo = tmp_path / name
    os.mkfifo(fifo)
    received: list[bytes] = []
    reader = read_fifo(fifo, received)
    code, _, err = run_cli([*argv, "--out", str(fifo)], capsys)
    reader.join(timeout=20)
    assert code == 0, err
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and listing(tmp_path) == [name]
    assert received and magic in received[0][:64]


def test_symlinked_output_writes_its_target_and_stays_a_link(tmp_path, capsys):
    target = tmp_path / "real.json"
    target.write_text("old")
    target.chmod(0o640)
    link = tmp_path / "link.json"
    link.symlink_to(target.name)
    code, _, _ = run_cli(["learn", "--steps", "10", "--out", str(link)], capsys)
    assert code == 0 and link.is_symlink() and len(json.loads(target.read_text())["policy"]) == 16
    assert target.stat().st_mode & 0o777 == 0o640
    assert listing(tmp_path) == ["link.json", "real.json"]


def test_dangling_symlink_creates_its_target(tmp_path, capsys):
    link = tmp_path / "link.json"
    link.symlink_to("new.json")
    code, _, _ = run_cli(["learn", "--steps", "10", "--out", str(link)], capsys)
    assert code == 0 and link.is_symlink() and (tmp_path / "new.json").is_file()


def test_byte_order_marks_are_read(tmp_path):
    matrix = np.arange(64, dtype=float).reshape(16, 4)
    csv_file = tmp_path / "excel.csv"
    csv_file.write_bytes("\n".join(",".join(map(str, r)) for r in matrix).encode("utf-8-sig"))
    json_file = tmp_path / "bom.json"
    json_file.write_bytes(json.dumps(matrix.tolist()).encode("utf-8-sig"))
    for path in (csv_file, json_file):
        np.testing.assert_array_equal(files.read_reward_file(path), matrix)


def test_large_integers_in_json_are_numbers_not_a_crash(tmp_path):
    path = tmp_path / "r.json"
    path.write_text(reward_json("[0, 0, 0, " + "1" * 30 + "]"))
    assert files.read_reward_file(path)[15, 3] == pytest.approx(1.111e29, rel=1e-3)


# -- a full disk -----------------------------------------------------------------------------------


def test_no_space_while_renaming_keeps_the_old_file(tmp_path, monkeypatch, capsys):
    out = tmp_path / "p.json"
    out.write_text("old")

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "replace", full)
    code, _, err = run_cli(["learn", "--steps", "10", "--out", str(out)], capsys)
    assert code == 2 and "No space left on device" in err and err.count("\n") == 1
    assert out.read_text() == "old" and listing(tmp_path) == ["p.json"]


def test_no_space_while_writing_a_gif_leaves_nothing(tmp_path, monkeypatch, capsys):
    from PIL import Image

    def half_then_full(image, handle, filename):
        handle.write(b"GIF89a")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setitem(Image.SAVE_ALL, "GIF", half_then_full)
    out = tmp_path / "v.gif"
    code, _, err = run_cli(["video", "--seconds", "0.1", "--out", str(out)], capsys)
    assert code == 2 and "No space left on device" in err and err.count("\n") == 1
    assert listing(tmp_path) == []


@contextlib.contextmanager
def tiny_file_system(folder: Path, kib: int = 64):
    """A tmpfs of ``kib`` KiB mounted on ``folder`` (root with CAP_SYS_ADMIN only)."""
    folder.mkdir()
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={kib}k", "tmpfs", str(folder)],
        capture_output=True,
        check=False,
    )
    if mounted.returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        yield folder
    finally:
        if subprocess.run(["umount", str(folder)], check=False).returncode:
            subprocess.run(["umount", "-l", str(folder)], check=False)  # busy: detach it


def fill(folder: Path) -> None:
    with contextlib.suppress(OSError), open(folder / "filler", "wb") as handle:
        while True:
            handle.write(b"\0" * 4096)
            handle.flush()


@pytest.mark.parametrize(
    "argv",
    [
        ["learn", "--steps", "10", "--out", "{disk}/p.json"],
        ["video", "--seconds", "0.2", "--width", "64", "--height", "48", "--out", "{disk}/v.gif"],
        ["video", "--seconds", "0.2", "--width", "64", "--height", "48", "--out", "{disk}/v.mp4"],
        ["demo", "--out-dir", "{disk}/demo"],
    ],
)
def test_a_really_full_disk_is_one_line(argv, tmp_path, capsys):
    with tiny_file_system(tmp_path / "disk") as disk:
        (disk / "p.json").write_text("old")
        fill(disk)
        before = listing(disk)
        code, _, err = run_cli([a.replace("{disk}", str(disk)) for a in argv], capsys)
        after = listing(disk)
        kept = (disk / "p.json").read_text()
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert after == before or after == sorted([*before, "demo"]), after  # demo's folder may be made
    assert kept == "old"


# -- signals ---------------------------------------------------------------------------------------


def start(argv: list[str], folder: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "mjwalker", *argv],
        cwd=folder,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for(condition, seconds: float = 60.0) -> None:
    deadline = time.monotonic() + seconds
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert condition()


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_signal_during_learning_saves_what_was_learnt(signum, tmp_path):
    out = tmp_path / "p.json"
    process = start(["learn", "--steps", "100000000", "--out", str(out), "--seed", "1"], tmp_path)
    # The CLI writes a progress marker only on a terminal, so wait until it has run a while:
    # signal handlers are set before learning starts, well within the import time waited for.
    time.sleep(3.0)
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 128 + signum, err
    assert err.count("\n") == 1 and signal.Signals(signum).name in err and str(out) in err
    saved = json.loads(out.read_text())
    assert saved["interrupted"] and 0 < saved["steps"] < 100_000_000
    assert listing(tmp_path) == ["p.json"]


@pytest.mark.parametrize(("signum", "name"), [(signal.SIGTERM, "v.mp4"), (signal.SIGHUP, "v.gif")])
def test_signal_during_video_leaves_no_partial_file(signum, name, tmp_path):
    argv = ["video", "--seconds", "60", "--width", "160", "--height", "120", "--out", name]
    process = start(argv, tmp_path)
    wait_for(lambda: any(p.name.startswith(f".{name}.") for p in tmp_path.iterdir()))
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 128 + signum and err.count("\n") == 1, err
    assert listing(tmp_path) == []


# -- the sim under stress --------------------------------------------------------------------------


def test_concurrent_use_of_one_sim_raises_instead_of_crashing():
    walker = sim.WalkerSim()
    errors: list[BaseException] = []
    barrier = threading.Barrier(4)

    def hammer() -> None:
        barrier.wait()
        for _ in range(20):
            try:
                walker.go(1)
                walker.reset()
            except ConcurrentUseError as error:
                errors.append(error)

    threads = [threading.Thread(target=hammer) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors and "give each thread its own WalkerSim" in str(errors[0])
    walker.reset(1)
    assert walker.go(1)[0] == 2  # still usable


def test_walking_far_is_not_blamed_on_the_timestep():
    walker = sim.WalkerSim(1)
    walker.data.qpos[walker.body.rootx] = ARENA[1] + 1.0
    with pytest.raises(PhysicsError, match="walked out of the arena") as raised:
        walker.go(1)
    assert "timestep" not in str(raised.value)


def test_the_longest_walk_allowed_stays_inside_the_arena():
    walker = sim.WalkerSim()
    policy = solvers.policy_iteration(table.TRANS, WALK, 0.9).policy
    from mjwalker.physics import trials

    walked = trials.walk(walker, policy, 80, 1)
    per_action = max(abs(dx) for dx in walked.dx)
    longest = validate.MAX_CYCLES * table.N_STATES  # actions: a cycle has at most 16 states
    assert 10 * per_action * longest < ARENA[1]


# -- exactness and memory --------------------------------------------------------------------------


def test_policy_iteration_near_gamma_one_matches_a_linear_solve():
    policy, value = solvers.policy_iteration(TRANS, WALK, 0.99999999)  # bench.py times it
    system = np.eye(16)
    system[np.arange(16), TRANS[np.arange(16), policy]] -= 0.99999999
    np.testing.assert_allclose(value, np.linalg.solve(system, WALK[np.arange(16), policy]))
    assert solvers.gait_cycle(policy, TRANS, 0, WALK).reward_per_step == pytest.approx(0.25)


@pytest.mark.parametrize("n_states", [1, 2, 16, 300])
def test_exact_values_are_those_of_one_dense_solve(n_states):
    rng = np.random.default_rng(n_states)
    for gamma in (0.5, 0.9, 0.99999999):
        trans = rng.integers(n_states, size=(n_states, 3))
        rew = rng.normal(size=(n_states, 3))
        policy = rng.integers(3, size=n_states)
        system = np.eye(n_states)
        np.subtract.at(system, (np.arange(n_states), trans[np.arange(n_states), policy]), gamma)
        dense = np.linalg.solve(system, rew[np.arange(n_states), policy])
        value = solvers.evaluate(policy, trans, rew, gamma)
        np.testing.assert_allclose(value, dense, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("gamma", [0.999999, 1 - 1e-12, float(np.nextafter(1.0, 0.0))])
def test_policy_iteration_finishes_for_gammas_next_to_one(gamma):
    for rew in (WALK, table.REWARDS["minimal"], np.random.default_rng(0).normal(size=(16, 4))):
        policy, value = solvers.policy_iteration(TRANS, rew, gamma)
        assert np.all(np.isfinite(value)) and policy.shape == (16,)


def reference_q_learning(env, steps, *, eta=0.5, gamma=0.9, epsilon=0.3, final=None, seed=0):
    """Q-learning as it was before memory was bounded: all randomness drawn up front."""
    rng = np.random.default_rng(seed)
    n_actions = env.n_actions
    rate = epsilon if final is None else np.linspace(epsilon, final, steps)
    explore = (rng.random(steps) < rate).tolist()
    random_actions = rng.integers(n_actions, size=steps).tolist()
    tie_breaks = rng.random(steps).tolist()
    q = [[0.0] * n_actions for _ in range(env.n_states)]
    state = env.state
    for t in range(steps):
        row = q[state]
        if explore[t]:
            action = random_actions[t]
        else:
            ties = [a for a in range(n_actions) if row[a] == max(row)]
            action = ties[0] if len(ties) == 1 else ties[int(tie_breaks[t] * len(ties))]
        next_state, reward = env.go(action)
        row[action] += eta * (reward + gamma * max(q[next_state]) - row[action])
        state = next_state
    return np.array(q)


class Ring:
    """Seven states, three actions (an odd count, whose random draws are rejection-sampled)."""

    n_states, n_actions = 7, 3

    def __init__(self):
        self.state = 0

    def go(self, a):
        self.state = (3 * self.state + a + 1) % 7
        return self.state, float((7 * self.state + a) % 5) - 2.0


@pytest.mark.parametrize(
    ("make", "steps", "options"),
    [
        (table.Environment, 70_000, {}),
        (table.Environment, 131_073, {"final": 0.0}),
        (Ring, 70_001, {"epsilon": 0.2, "final": 0.05}),
    ],
)
def test_bounded_memory_q_learning_gives_the_same_q_table(make, steps, options):
    final = options.pop("final", None)
    expected = reference_q_learning(make(), steps, final=final, **options)
    result = solvers.q_learning(make(), steps, seed=0, epsilon_final=final, **options)
    np.testing.assert_array_equal(result.Q, expected)


def test_long_runs_keep_a_fixed_resolution_reward_curve():
    rewards = []

    class Recording(table.Environment):
        def go(self, a):
            outcome = super().go(a)
            rewards.append(outcome[1])
            return outcome

    steps = 2 * solvers.TRACE_STEPS + 1
    result = solvers.q_learning(Recording(), steps, seed=0)
    assert result.states is None and result.rewards is None and result.steps == steps
    assert len(result.reward_sums) <= solvers.CURVE_POINTS and result.curve_step == 3
    window = 300
    curve = result.reward_rate(window)
    assert len(curve) == len(result.curve_steps()) and result.curve_steps()[-1] == steps
    ends = result.curve_steps()
    for i in (window // 3, len(curve) // 2, len(curve) - 2, len(curve) - 1):  # last: partial bin
        assert curve[i] == pytest.approx(np.mean(rewards[ends[i] - window : ends[i]]))


def test_learning_memory_does_not_grow_with_steps():
    probe = (
        "import resource, sys; from mjwalker.lab import solvers, table; "
        "solvers.q_learning(table.Environment(), int(sys.argv[1]), seed=0); "
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)"
    )

    def peak_kib(steps: int) -> int:
        done = subprocess.run(
            [sys.executable, "-c", probe, str(steps)], capture_output=True, text=True, check=True
        )
        return int(done.stdout)

    # Both above solvers.TRACE_STEPS (100,000), past which no per-step history is kept (kept, it
    # takes some 180 bytes a step: the million steps more, some 170 MiB)
    small, large = peak_kib(120_000), peak_kib(1_200_000)
    assert large < small + 20_000  # KiB: ten times the steps, at most 20 MiB more


def test_an_unterminated_string_of_escaped_quotes_is_read_in_linear_time(tmp_path):
    # Each quote of such a string used to rescan the rest of the file: half a MiB took minutes.
    path = tmp_path / "policy.json"
    path.write_text('["' + '\\"' * 250_000)
    with pytest.raises(InvalidFileError, match="malformed JSON"):
        files.read_policy(path)
