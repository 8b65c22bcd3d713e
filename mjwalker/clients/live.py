"""Q-learning one action at a time, to watch it learn (``view --learn``, ``video --learn``).

:class:`LiveLearner` is :func:`mjwalker.lab.solvers.q_learning`'s rule, eq. (6) with an
epsilon-greedy
policy (:func:`~mjwalker.lab.solvers.epsilon_greedy`, :func:`~mjwalker.lab.solvers.q_update`), taken
one
``step()`` at a time, with epsilon, eta (alpha) and gamma free to change between steps. Its random
numbers are drawn as ``q_learning`` draws them, so that the same seed and settings give the same
actions and the same Q table as ``q_learning(env, steps, ...)`` (tested); after ``steps`` actions
it goes on with fresh streams from the same generator, epsilon staying at its final value.

:class:`LearnControls` maps the window's keys to changes of those settings (pure logic: the
viewer feeds it GLFW key codes), and :func:`overlay_lines` is the one definition of what the
window and the time-lapse video write over the picture.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjwalker.core import validate
from mjwalker.lab import gaits, qlearning, solvers, table
from mjwalker.lab.settings import GAMMA, LAB_Q_SETTINGS, QSettings

SPEED_WINDOW = 100  # actions the recent speed averages over
SKIP_ACTIONS = 500  # actions one skip learns without drawing them
SKIP_CHUNK = 50  # actions a skip learns between two frames of its progress


@dataclass(frozen=True)
class Step:
    """One action taken and learnt from."""

    number: int  # actions learnt, this one included (since the last reset_q)
    state: int
    action: int
    explored: bool  # a random (epsilon) action, not the greedy one
    epsilon: float  # the exploration rate it was chosen with
    reward: float
    next_state: int
    dx: float  # m the torso moved (an env without a body: the reward)
    fell: bool


def learner_options(settings: QSettings) -> dict:
    """:class:`LiveLearner`'s keyword arguments for ``q_learning``'s ``settings``: the same run."""
    return {"steps": settings.steps, **settings.options()}


class _Checked:
    """An attribute that ``check`` checks whenever it is set, as a property with a checking
    setter would; the value is kept under the attribute's name with a leading underscore."""

    def __init__(self, check: Callable[[float], float]):
        self.check = check

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = f"_{name}"

    def __get__(self, instance: object, owner: type | None = None) -> Any:
        return self if instance is None else getattr(instance, self.name)

    def __set__(self, instance: object, value: float) -> None:
        setattr(instance, self.name, self.check(value))


class LiveLearner:
    """Q-learning on ``env`` (anything with ``state`` and ``go(a) -> (state, reward)``), a step
    at a time. ``epsilon`` falls linearly to ``epsilon_final`` over the first ``steps`` actions
    when that is given (as in ``q_learning``) and stays there; setting ``epsilon`` ends the fall.
    ``eta``, ``gamma`` and ``epsilon`` are checked whenever they are set."""

    def __init__(
        self,
        env: solvers.SupportsGo,
        *,
        eta: float = LAB_Q_SETTINGS.eta,
        gamma: float = GAMMA,
        epsilon: float = LAB_Q_SETTINGS.epsilon,
        epsilon_final: float | None = None,
        steps: int = LAB_Q_SETTINGS.steps,
        q0: float = LAB_Q_SETTINGS.q0,
        seed: int | None = None,
    ):
        self.env = env
        self._name = qlearning._check_env(env)
        self.n_states = validate.integer(getattr(env, "n_states", 16), "n_states", 1)
        self.n_actions = validate.integer(getattr(env, "n_actions", 4), "n_actions", 1)
        self.eta, self.gamma = eta, gamma
        self._fixed_epsilon = validate.epsilon(epsilon)
        self._epsilon_final = None if epsilon_final is None else validate.epsilon(epsilon_final)
        self._falling = epsilon_final is not None
        self.run_length = validate.steps(steps)  # q_learning's steps: epsilon's fall, a block
        self.q0 = validate.q0(q0)
        self.action_time: float | None = getattr(env, "action_time", None)  # s, a body's
        layout = getattr(env, "layout", None)  # a body's: the names of its table legs
        self.leg_names: tuple[str, ...] = table.LEG_NAMES if layout is None else layout.leg_names
        self._rng = np.random.default_rng(validate.seed(seed))
        self._streams: tuple | None = None
        self._block_left = 0  # draws left in the current block of ``steps``
        self._draws: list[tuple[float, int, float]] = []
        self._next_draw = 0
        self.reset_q()

    # -- settings, checked as q_learning checks them -----------------------------------------

    eta = _Checked(validate.eta)
    gamma = _Checked(validate.gamma)

    @property
    def epsilon(self) -> float:
        """The exploration rate of the next action."""
        if not self._falling:
            return self._fixed_epsilon
        if self.steps >= self.run_length:
            return self._epsilon_final
        rate = qlearning._explore_rates(
            self._fixed_epsilon, self._epsilon_final, self.run_length, self.steps, 1
        )
        return float(np.atleast_1d(rate)[0])

    @epsilon.setter
    def epsilon(self, value: float) -> None:
        self._fixed_epsilon, self._falling = validate.epsilon(value), False

    # -- learning ------------------------------------------------------------------------------

    def reset_q(self) -> None:
        """Start again: every Q value ``q0``, no action learnt or measured (the random streams
        and the settings go on as they are)."""
        self._q = [[self.q0] * self.n_actions for _ in range(self.n_states)]
        self.steps = self.falls = 0  # actions learnt, and falls among them
        self.state = validate.state(self.env.state, self.n_states)
        self.last: Step | None = None
        self.pending: tuple[int, int, bool] | None = None  # (state, action, explored) under way
        self._recent: collections.deque[float] = collections.deque(maxlen=SPEED_WINDOW)
        self._dx_sums = np.zeros((self.n_states, self.n_actions))
        self._dx_counts = np.zeros((self.n_states, self.n_actions), dtype=np.int64)

    def _draw(self) -> tuple[float, int, float]:
        """The next action's random numbers (explore draw, random action, tie break), drawn in
        chunks and blocks exactly as ``q_learning`` draws a run of ``steps``."""
        if self._next_draw == len(self._draws):
            if self._block_left == 0:
                if self._streams is not None:  # the last block's tie draws: one word each
                    self._rng.bit_generator.advance(self.run_length)
                self._streams = qlearning._random_streams(
                    self._rng, self.run_length, self.n_actions
                )
                self._block_left = self.run_length
            n = min(qlearning._CHUNK, self._block_left)
            explore, actions, ties = self._streams
            self._draws = list(
                zip(
                    explore.random(n).tolist(),
                    actions.integers(self.n_actions, size=n).tolist(),
                    ties.random(n).tolist(),
                    strict=True,
                )
            )
            self._block_left -= n
            self._next_draw = 0
        self._next_draw += 1
        return self._draws[self._next_draw - 1]

    def step(self) -> Step:
        """Take one epsilon-greedy action in the env and learn from it (eq. 6)."""
        explore_draw, random_action, tie_break = self._draw()
        epsilon, state = self.epsilon, self.state
        explored = explore_draw < epsilon
        action = solvers.epsilon_greedy(self._q[state], explored, random_action, tie_break)
        self.pending = (state, action, explored)
        limit = validate.MAX_VALUE_SCALE * (1.0 - self.gamma)
        outcome = self.env.go(action)
        next_state, reward = qlearning._checked_outcome(
            self._name, action, outcome, self.n_states, limit
        )
        solvers.q_update(self._q, state, action, reward, next_state, self.eta, self.gamma)
        moved = getattr(self.env, "last", None)
        dx = float(moved.dx) if moved is not None else reward
        self._recent.append(dx)
        self._dx_sums[state, action] += dx
        self._dx_counts[state, action] += 1
        self.steps += 1
        self.falls += bool(moved is not None and moved.fell)
        self.state, self.pending = next_state, None
        self.last = Step(
            self.steps,
            state,
            action,
            explored,
            epsilon,
            reward,
            next_state,
            dx,
            bool(moved is not None and moved.fell),
        )
        return self.last

    def skip(self, n: int, stop: Callable[[], bool] | None = None) -> int:
        """Learn ``n`` actions (fewer if ``stop()`` becomes true); how many were learnt."""
        for done in range(validate.integer(n, "n", 0)):
            if stop is not None and stop():
                return done
            self.step()
        return n

    def skipping(self, n: int, stop: Callable[[], bool] | None = None) -> Iterator[int]:
        """:meth:`skip`, ``SKIP_CHUNK`` actions at a time: how many are learnt after each chunk.
        The same actions, Q table and draws as one ``skip(n, stop)``; only the pauses differ."""
        n, done = validate.integer(n, "n", 0), 0
        while done < n:
            chunk = min(SKIP_CHUNK, n - done)
            learnt = self.skip(chunk, stop)
            done += learnt
            yield done
            if learnt < chunk:  # stopped
                return

    # -- what has been learnt ----------------------------------------------------------------

    @property
    def Q(self) -> np.ndarray:
        return np.array(self._q)

    def greedy_policy(self) -> np.ndarray:
        """The greedy policy of the current Q table (ties to the lowest action), as
        ``QLearningResult.policy`` reads it."""
        return solvers.greedy(self.Q)

    def recent_speed(self) -> float | None:
        """m/s over the last SPEED_WINDOW actions (None before the first, or without a body)."""
        if not self._recent or self.action_time is None:
            return None
        return sum(self._recent) / (len(self._recent) * self.action_time)

    def gait(self, start: int | None = None) -> solvers.Gait:
        """The greedy policy's cycle on the table, from ``start`` (default: the current state)."""
        return solvers.gait_cycle(
            self.greedy_policy(), table.TRANS, self.state if start is None else start
        )

    def gait_speed(self, gait: solvers.Gait) -> float | None:
        """m/s of ``gait`` from the sim's own measurements: the mean dx its (state, action) pairs
        earned while learning, over the action time. None until each pair has been taken."""
        pairs = (list(gait.cycle), list(gait.actions))
        if self.action_time is None or not self._dx_counts[pairs].all():
            return None
        mean_dx = self._dx_sums[pairs] / self._dx_counts[pairs]
        return float(mean_dx.mean()) / self.action_time


# -- gaits by name: mjwalker.lab.gaits ----------------------------------------------------------

gait_name, describe_gait = gaits.gait_name, gaits.describe_gait


def closing_line(learner: LiveLearner, walked_speed: float, start: int) -> str:
    """What ``view --learn`` prints when the window closes: the actions learnt, the final
    settings, and the greedy gait from ``start`` with the speed it walked in the sim."""
    return (
        f"learnt {learner.steps} actions; epsilon {learner.epsilon:.2f}, "
        f"alpha {learner.eta:.2f}, gamma {learner.gamma:.2f}; greedy gait: "
        f"{describe_gait(learner.gait(start))}, walked {walked_speed:.3f} m/s in the sim"
    )


# -- the window's keys ---------------------------------------------------------------------------

SETTING_STEP = 0.05  # what one key press adds to or takes from epsilon, alpha or gamma
ETA_RANGE = (0.05, 1.0)  # alpha (eta) stays in (0, 1]
GAMMA_RANGE = (0.05, 0.99)  # gamma stays in (0, 1)
SPEEDS = (1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0)  # x real time; above the last: FULL_SPEED
FULL_SPEED = math.inf  # as fast as the machine steps: no waiting, frames now and then


@dataclass(frozen=True)
class Key:
    code: int  # GLFW key code
    name: str  # as printed on the key (and as xdotool names it)
    does: str


# GLFW key codes, none of which MuJoCo's passive viewer acts on (it binds every letter, the
# digits 0-5, Space, Backspace, Escape, Tab, [ ], - and = to its own settings).
KEYS = (
    Key(265, "Up", "epsilon +0.05"),
    Key(264, "Down", "epsilon -0.05"),
    Key(262, "Right", "alpha +0.05"),
    Key(263, "Left", "alpha -0.05"),
    Key(266, "Page_Up", "gamma +0.05"),
    Key(267, "Page_Down", "gamma -0.05"),
    Key(268, "Home", "faster"),
    Key(269, "End", "slower"),
    Key(260, "Insert", "skip ahead"),  # the legend says how far
    Key(257, "Return", "pause / go on"),
    Key(261, "Delete", "reset the Q table"),
)
KEY_BY_CODE = {key.code: key for key in KEYS}


def speed_label(speed: float) -> str:
    return "full speed" if math.isinf(speed) else f"{speed:g}x"


def _clamped(value: float, low: float, high: float) -> float:
    return round(min(max(value, low), high), 10)


class LearnControls:
    """The window's settings: the learner's epsilon, alpha and gamma, the speed (sim seconds
    per wall second), pause, and the skips and resets asked for. ``apply(code)`` takes a GLFW
    key code and says what it changed (None for keys it does not use)."""

    def __init__(self, learner: LiveLearner, speed: float = 1.0):
        self.learner = learner
        self.speed = validate.speed(speed)
        self.paused = False
        self.skips = 0  # skips asked for and not done yet
        self.reset = False  # a reset of the Q table asked for and not done yet

    def _speeds(self) -> list[float]:
        return [*sorted({*SPEEDS, self.speed} - {FULL_SPEED}), FULL_SPEED]

    def apply(self, code: int) -> str | None:
        key = KEY_BY_CODE.get(code)
        if key is None:
            return None
        learner, step = self.learner, SETTING_STEP
        if key.name in ("Up", "Down"):
            learner.epsilon = _clamped(
                learner.epsilon + (step if key.name == "Up" else -step), 0, 1
            )
        elif key.name in ("Right", "Left"):
            learner.eta = _clamped(
                learner.eta + (step if key.name == "Right" else -step), *ETA_RANGE
            )
        elif key.name in ("Page_Up", "Page_Down"):
            change = step if key.name == "Page_Up" else -step
            learner.gamma = _clamped(learner.gamma + change, *GAMMA_RANGE)
        elif key.name in ("Home", "End"):
            speeds = self._speeds()
            at = speeds.index(self.speed)
            self.speed = speeds[
                min(at + 1, len(speeds) - 1) if key.name == "Home" else max(at - 1, 0)
            ]
        elif key.name == "Insert":
            self.skips += 1
        elif key.name == "Return":
            self.paused = not self.paused
        else:
            self.reset = True
        return key.does

    def settings_line(self) -> str:
        learner = self.learner
        return (
            f"actions {learner.steps}; epsilon {learner.epsilon:.2f}, alpha {learner.eta:.2f}, "
            f"gamma {learner.gamma:.2f}; {speed_label(self.speed)}"
            + ("; paused" if self.paused else "")
        )


def legend(skip: int = SKIP_ACTIONS) -> list[tuple[str, str]]:
    """The keys and what they do, for a corner of the window; Insert skips ``skip`` actions."""
    return [
        (key.name.replace("_", " "), f"skip {skip} actions" if key.name == "Insert" else key.does)
        for key in KEYS
    ]


# -- the overlay -------------------------------------------------------------------------------


def overlay_lines(learner: LiveLearner) -> list[tuple[str, str]]:
    """What the window and the time-lapse write over the picture, as (label, value) lines:
    the action count, the settings, the action under way (or the last), the last reward (with its
    action and state), the recent speed, the greedy gait from the current state and its speed
    measured in the sim. Actions are named by the body's table legs (the hexapod's tripods)."""
    now = learner.pending
    if now is None and learner.last is not None:
        now = (learner.last.state, learner.last.action, learner.last.explored)
    doing = "none yet"
    if now is not None:
        state, action, explored = now
        doing = (
            f"{state} -> a{action} {table.action_name(action, learner.leg_names)} "
            f"({table.classify(state, action).value}), {'exploring' if explored else 'greedy'}"
        )
    last = learner.last
    reward = "none yet"
    if last is not None:
        reward = (
            f"of a{last.action} {table.action_name(last.action, learner.leg_names)} from state "
            f"{last.state}: {last.reward:+.3f}{', fell' if last.fell else ''}"
        )
    recent = learner.recent_speed()
    gait = learner.gait()
    measured = learner.gait_speed(gait)
    return [
        ("actions learnt", f"{learner.steps}"),
        ("epsilon", f"{learner.epsilon:.2f}"),
        ("alpha", f"{learner.eta:.2f}"),
        ("gamma", f"{learner.gamma:.2f}"),
        ("state, action", doing),
        ("reward", reward),
        (
            f"speed, last {SPEED_WINDOW}",
            "none yet" if recent is None else f"{recent:+.3f} m/s",
        ),
        ("greedy gait", describe_gait(gait)),
        (
            "its speed",
            "not measured yet" if measured is None else f"{measured:+.3f} m/s, measured",
        ),
    ]


def skip_line(done: int, total: int) -> tuple[str, str]:
    """The overlay's line while a skip of ``total`` actions learns, as (label, value): how many
    it has learnt."""
    return "skipping", f"{done}/{total} actions"
