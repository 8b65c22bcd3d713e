"""Q-learning in the sim, live in MuJoCo's viewer (``mjwalker view --learn``): each action shown
as it is taken and learnt from, the keys of :data:`mjwalker.clients.live.KEYS` changing the
settings as it goes. The window itself: :mod:`mjwalker.clients.viewer`.
"""

from __future__ import annotations

import contextlib
import math
import queue
import time
from collections.abc import Callable

from mjwalker.clients import live, viewer
from mjwalker.clients.viewer import FRAME_PERIOD
from mjwalker.core import validate
from mjwalker.lab.settings import GAMMA, SIM_Q_SETTINGS, QSettings

FULL_SPEED_SYNC = 1 / 20  # s of wall time between frames at full speed


class LearningViewer(viewer.Viewer):
    """MuJoCo's passive viewer on Q-learning in the sim, live: each action is shown as it is
    taken and learnt from (:class:`mjwalker.clients.live.LiveLearner`), and the keys of
    :data:`mjwalker.clients.live.KEYS` change its settings, the speed, pause it, skip ahead or reset
    it.
    ``report`` gets one line per key that changed something (with the action count)."""

    def __init__(
        self,
        walker,
        learner,
        *,
        speed: float = 1.0,
        skip: int = live.SKIP_ACTIONS,
        report: Callable[[str], None] = print,
    ):
        super().__init__(walker, None, speed=speed, report=report)
        self.learner = learner
        self.skip = validate.integer(skip, "skip", 1, validate.MAX_SIM_STEPS)  # the Insert key's
        self.controls = live.LearnControls(learner, self.speed)
        self._synced = 0.0  # wall time of the last frame drawn at full speed
        self.interruption: KeyboardInterrupt | None = None  # what ended learning, if not the end
        self._skipped: int | None = None  # actions the skip under way has learnt

    @property
    def manual(self) -> bool:
        return False

    def _opening_line(self, seconds: float | None) -> str:
        until = f"closes after {seconds:g} s" if seconds is not None else "close it to stop"
        keys = ", ".join(f"{key}: {does}" for key, does in live.legend(self.skip))
        return (
            f"MuJoCo's viewer is open, Q-learning at {live.speed_label(self.speed)} ({until}); "
            f"keys {keys}"
        )

    def _take_key(self, key: int) -> None:
        controls = self.controls
        change = controls.apply(key)
        if change is None:
            return
        if not math.isinf(controls.speed):
            self._pacer.speed = controls.speed
        self._pacer.restart(self.walker.data.time)
        if not (controls.skips or controls.reset):  # those are told once done
            self.report(f"{change}: {controls.settings_line()}")

    def _take_keys_waiting(self) -> None:
        while True:
            try:
                key = self.keys.get_nowait()
            except queue.Empty:
                return
            self._take_key(key)

    def _wait_for_key(self) -> None:
        with contextlib.suppress(queue.Empty):
            self._take_key(self.keys.get(timeout=FRAME_PERIOD))
        self._show()

    def _frame(self) -> None:
        self._take_keys_waiting()
        while self.controls.paused and not self._stopping():  # frozen mid-action
            self._wait_for_key()
        if self._stopping() or not math.isinf(self.controls.speed):
            super()._frame()
            return
        now = time.perf_counter()  # full speed: a frame now and then, never a wait
        if now - self._synced >= FULL_SPEED_SYNC:
            self._show()
            self._synced = now

    def _loop(self) -> None:
        try:
            self._learn()
        except KeyboardInterrupt as stop:  # Ctrl-C, SIGTERM: close, then say what was learnt
            self.interruption = stop

    def _learn(self) -> None:
        controls, learner = self.controls, self.learner
        while not self._stopping():
            self._take_keys_waiting()
            if controls.reset:
                controls.reset = False
                learner.reset_q()
                self.report(f"reset the Q table: {controls.settings_line()}")
            if controls.skips:
                controls.skips -= 1
                self._skip()
            elif controls.paused:
                self._wait_for_key()
            else:
                learner.step()
                self._steps += 1
                self._falls += learner.last.fell

    def _skip(self) -> None:
        started, falls, done = time.perf_counter(), self.learner.falls, 0
        self.walker.watch(None)  # learnt at full speed, a frame of its progress after each chunk
        try:
            for done in self.learner.skipping(self.skip, stop=self._stopping):
                self._skipped = done
                self._show()
        finally:
            self._skipped = None
            self.walker.watch(self._frame, FRAME_PERIOD)
        self._steps += done
        self._falls += self.learner.falls - falls
        self._pacer.restart(self.walker.data.time)
        self.report(
            f"skipped {done} actions in {time.perf_counter() - started:.1f} s: "
            f"{self.controls.settings_line()}"
        )
        self._show()

    def _overlay(self, mujoco) -> list[tuple]:
        controls = self.controls
        lines = [
            *live.overlay_lines(self.learner),
            ("speed", "paused" if controls.paused else live.speed_label(controls.speed)),
        ]
        if self._skipped is not None:
            lines.append(live.skip_line(self._skipped, self.skip))
        keys = live.legend(self.skip)
        font, grid = mujoco.mjtFontScale.mjFONTSCALE_100, mujoco.mjtGridPos
        return [
            (font, grid.mjGRID_TOPLEFT, *_columns(lines)),
            (font, grid.mjGRID_BOTTOMRIGHT, *_columns(keys)),
        ]


def _columns(lines: list[tuple[str, str]]) -> tuple[str, str]:
    """(label, value) lines as MuJoCo's overlay takes them: the labels, then the values."""
    return "\n".join(label for label, _ in lines), "\n".join(value for _, value in lines)


def learn(
    *,
    seconds: float | None = None,
    speed: float = 1.0,
    start: int = 0,
    settings=None,
    gamma: float = GAMMA,
    q_settings=None,
    seed: int | None = None,
    skip: int = live.SKIP_ACTIONS,
    report: Callable[[str], None] = print,
):
    """Q-learn in the sim from ``start`` in MuJoCo's viewer, live, until the window is closed
    (or ``seconds`` have passed), as ``mjwalker learn --env sim`` learns: the same sim
    (``settings``, :class:`mjwalker.lab.settings.SimSettings`), the same ``q_settings`` (default:
    ``mjwalker.lab.settings.SIM_Q_SETTINGS``; epsilon falls over its ``steps`` and stays there),
    ``gamma`` and ``seed`` give the same actions and Q table; the Insert key learns ``skip``
    actions without drawing them. Returns the
    :class:`mjwalker.clients.viewer.ViewReport`, the :class:`mjwalker.clients.live.LiveLearner`
    and the interruption (Ctrl-C or a signal that ended it, which closed the window; None).

    Raises ``DisplayError`` when no window can be opened.
    """
    # Every argument is checked before a window opens.
    start, speed = validate.state(start), validate.speed(speed)
    if seconds is not None:
        seconds = validate.duration(seconds, "seconds", validate.MAX_VIEW_SECONDS)
    gamma, seed = validate.gamma(gamma), validate.seed(seed)
    skip = validate.integer(skip, "skip", 1, validate.MAX_SIM_STEPS)
    q = q_settings if q_settings is not None else SIM_Q_SETTINGS
    if not isinstance(q, QSettings):  # a QSettings has checked its fields itself
        raise validate.InvalidArgumentError("q_settings must be a mjwalker.lab.settings.QSettings")
    viewer.check_display()  # looked up on the module, so that tests can stand in for it
    viewer.use_glfw()
    from mjwalker.physics.sim import WalkerSim

    walker = WalkerSim(start, settings=settings, seed=seed)
    learner = live.LiveLearner(walker, gamma=gamma, seed=seed, **live.learner_options(q))
    window = LearningViewer(walker, learner, speed=speed, skip=skip, report=report)
    shown = window.run(seconds)
    return shown, learner, window.interruption
