"""Gymnasium environments of the biped: the abstract table and the MuJoCo body under it.

``WalkerTableEnv`` is a toy-text environment (like FrozenLake) built on :mod:`mjwalker.lab.table`;
``WalkerSimEnv`` wraps :class:`mjwalker.physics.sim.WalkerSim`. Both have ``Discrete(16)``
observations and
``Discrete(4)`` actions, so tabular agents run on either. ``register_envs()`` registers them as
``mjwalker/WalkerTable-v0`` and ``mjwalker/WalkerSim-v0``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mjwalker.clients import render
from mjwalker.clients.registration import SIM_ID, TABLE_ID, register_envs  # noqa: F401
from mjwalker.core import validate
from mjwalker.core.errors import InvalidArgumentError, PhysicsError
from mjwalker.lab import cartoon, settings, table
from mjwalker.physics import sim
from mjwalker.physics.action import Transition


def _check_render_mode(render_mode: str | None, modes: list[str]) -> str | None:
    if render_mode is not None and render_mode not in modes:
        raise InvalidArgumentError(
            f"render_mode must be None or one of {', '.join(modes)}, got {render_mode!r}"
        )
    return render_mode


def _warn_no_render_mode(env: gym.Env) -> None:
    env_id = env.spec.id if env.spec is not None else "..."
    gym.logger.warn(
        "render() needs a render mode: pass one at creation, "
        f'e.g. gym.make("{env_id}", render_mode="rgb_array")'
    )


# -- the abstract table ------------------------------------------------------------------------


class WalkerTableEnv(gym.Env):
    """The lab's abstract walking robot as a deterministic toy-text environment.

    ## Description
    A two-legged robot whose legs are each in one of four poses (down&back, up&back, up&forward,
    down&forward). An action changes one leg's pose; the transition table
    ``mjwalker.lab.table.TRANS``
    says where each action leads and a reward matrix (``mjwalker.lab.table.REWARDS``) what it earns.
    The robot walks by pushing the only down leg back and swinging the other one forward.

    ## Action Space
    ``Discrete(4)``:

    - 0: right leg up/down
    - 1: right leg back/forward
    - 2: left leg up/down
    - 3: left leg back/forward

    ## Observation Space
    ``Discrete(16)``: the state ``right + 4 * left`` of the two leg poses, each coded
    0 down&back, 1 up&back, 2 up&forward, 3 down&forward.

    ## Starting State
    ``start_state`` (default 0: both legs down and back), or ``options={"state": s}`` in
    ``reset()``.

    ## Rewards
    The reward matrix's entry for the state and action. The default ``"walk"`` preset gives
    +1 for a forward push, -1 for a fall, a backward push or a foot slide, and 0 otherwise;
    ``"minimal"`` leaves slides unpunished.

    ## Episode End
    - Termination: never (the table has no terminal state).
    - Truncation (the TimeLimit wrapper of the registration): 100 steps.

    ## Information
    ``step()`` returns ``{"move": m, "prob": 1.0}``, with ``m`` the action's
    ``mjwalker.lab.table.Move`` value ("forward push", "fall", ...); ``reset()`` returns
    ``{"prob": 1.0}``. ``P[s][a] == [(1.0, next_state, reward, False)]`` as in toy-text
    environments.

    ## Arguments
    ```python
    gym.make("mjwalker/WalkerTable-v0", render_mode=None, rew="walk", start_state=0)
    ```
    - ``render_mode``: None, "ansi" (the text stick figure and a caption) or "rgb_array" (the
      stick figure as an ``(H, W, 3)`` uint8 image).
    - ``rew``: a reward preset name ("walk", "minimal"), a JSON/CSV reward file, or a 16x4 matrix.
    - ``start_state``: the state ``reset()`` starts in, 0..15.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    def __init__(
        self,
        render_mode: str | None = None,
        rew: str | Path | object = table.DEFAULT_REWARD,
        start_state: int = 0,
    ):
        self.render_mode = _check_render_mode(render_mode, self.metadata["render_modes"])
        self.start_state = validate.state(start_state)
        rewards = table.rewards(rew)
        self.P = {
            s: {
                a: [(1.0, table.TRANS[s][a], float(rewards[s, a]), False)]
                for a in range(table.N_ACTIONS)
            }
            for s in range(table.N_STATES)
        }
        self.observation_space = spaces.Discrete(table.N_STATES)
        self.action_space = spaces.Discrete(table.N_ACTIONS)
        self.s = self.start_state
        self.last_action: int | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        self.s = validate.state((options or {}).get("state", self.start_state))
        self.last_action = None
        return self.s, {"prob": 1.0}

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        action = validate.action(action)
        prob, next_state, reward, terminated = self.P[self.s][action][0]
        move = table.classify(self.s, action).value
        self.s, self.last_action = next_state, action
        return next_state, reward, terminated, False, {"move": move, "prob": prob}

    def render(self) -> str | np.ndarray | None:
        if self.render_mode == "ansi":
            return self._render_text()
        if self.render_mode == "rgb_array":
            return cartoon.image(self.s)
        _warn_no_render_mode(self)
        return None

    def _render_text(self) -> str:
        caption = cartoon.describe(self.s)
        if self.last_action is not None:
            caption += f" (after action {self.last_action})"
        return "\n".join([*cartoon.figure(self.s), caption]) + "\n"


# -- the MuJoCo body ---------------------------------------------------------------------------


def step_info(moved: Transition) -> dict[str, Any]:
    """``step()``'s info of a transition (WalkerSimEnv's "Information")."""
    return {
        "x_position": moved.x_position,
        "dx": moved.dx,
        "torso_z": moved.torso_z,
        "fell": moved.fell,
        "fallen": moved.fallen,
        "expected": moved.expected,
        "energy": moved.energy,
        "flight": moved.flight,
        "peak_accel": moved.peak_accel,
        "slip": moved.slip,
        "y_position": moved.y_position,
        "roll": moved.roll,
        "pitch": moved.pitch,
        "yaw": moved.yaw,
        "tilt": moved.tilt,
        "reward_forward": moved.reward_forward,
        "reward_fall": moved.reward_fall,
        "reward_energy": moved.reward_energy,
        "reward_flight": moved.reward_flight,
        "reward_sim": moved.reward_sim,
        "reward_source": moved.reward_source,
    }


class WalkerSimEnv(gym.Env):
    """The MuJoCo biped driven by the abstract robot's actions
    (:class:`mjwalker.physics.sim.WalkerSim`).

    ## Description
    A planar two-legged body (torso on a slide-x/slide-z root, hip and knee hinges on each leg)
    on a long floor. Each action moves one leg to its next pose, easing the joint targets in
    over ``action_time`` seconds of simulation; the body then walks, slides or falls as physics
    has it.

    ## Action Space
    ``Discrete(4)``, as in ``mjwalker/WalkerTable-v0``: 0 right up/down, 1 right back/forward,
    2 left up/down, 3 left back/forward.

    ## Observation Space
    ``Discrete(16)``: the joint angles after the action read back as a table state
    (``mjwalker.lab.poses.discretise``): ``right + 4 * left``, poses coded 0 down&back, 1 up&back,
    2 up&forward, 3 down&forward.

    ## Starting State
    The body at rest on the floor at x = 0 in ``start_state`` (default 0), or in
    ``options={"state": s}`` of ``reset()``. ``"random"`` (either way) draws a standing state
    (a leg down: not 5, 6, 9 or 10) with the environment's ``np_random``. With ``randomise``,
    every ``reset()`` also draws a new physics variation (domain randomisation) uniformly from
    ``mjwalker.lab.settings.VARIATION_RANGES``: friction 0.6-1.5, torso and leg mass x0.7-1.3, servo
    stiffness x0.7-1.3, slope -5..+5 degrees, joint-reading noise std 0.02 rad.

    ## Rewards
    As Gymnasium's MuJoCo envs weigh theirs (:func:`mjwalker.physics.rules.reward_terms`):
    ``forward_reward_weight`` x the torso's forward displacement in metres during the action,
    minus ``fall_penalty`` when the action takes the body from standing to down (torso low or
    touching the floor), minus ``energy_cost_weight`` x the action's positive actuator work (J),
    minus ``flight_cost_weight`` x the fraction of the action with nothing touching the floor.
    The defaults (1, 1, 0, 0) give the mission's reward: displacement minus the fall penalty.

    ## Episode End
    - Termination: the body falls (when ``terminate_on_fall``), or the physics faults (MuJoCo
      warnings, NaN, the torso out of its arena): then the reward is 0.0, the observation the
      last good state, and ``info["fault"]`` says what happened.
    - Truncation (the TimeLimit wrapper of the registration): 200 steps.

    ## Information
    ``step()`` returns ``x_position`` (the hips' forward position, m), ``dx`` (m), ``torso_z`` (hip
    height, m), ``fell`` (the body went down during this action), ``fallen`` (it is down now),
    ``expected`` (the table's next state), the action's physics figures from its sensors at
    every physics step, ``energy`` (J of positive actuator work), ``flight`` (the fraction of
    its physics steps in the air), ``peak_accel`` (the torso's largest acceleration, m/s^2) and
    ``slip`` (the path each foot's contact point slid over the floor, right and left, m), and the
    reward's terms ``reward_forward``, ``reward_fall``, ``reward_energy`` and ``reward_flight``,
    which add up to the sim's reward, ``reward_sim``. ``reward_source`` says which reward
    ``step()`` returns: ``"sim"`` (``reward_sim``), or ``"table"`` with ``table_reward`` set (a
    16x4 matrix R: R[s, a] of the observed pair, the state read before the action and the
    action, falls included; ``reward_sim`` stays in the info). ``reset()`` returns
    ``x_position``, ``torso_z`` and, with ``randomise``, ``variation`` (the drawn settings).

    ## Arguments
    ```python
    gym.make("mjwalker/WalkerSim-v0", render_mode=None, action_time=0.8, fall_penalty=1.0,
             forward_reward_weight=1.0, energy_cost_weight=0.0, flight_cost_weight=0.0,
             slide="skim", terminate_on_fall=True, start_state=0, randomise=False, width=640,
             height=480, camera="side", friction=None, slope=0.0, ...)
    ```
    - ``render_mode``: None or "rgb_array" (an ``(height, width, 3)`` uint8 frame; needs an
      OpenGL context, e.g. ``MUJOCO_GL=egl``). The renderer is made on the first ``render()``
      and works from any thread that calls it; the env pickles and deep-copies (a copy makes its
      own renderer), so vector envs work with every start method.
    - ``action_time``, the reward's weights, ``slide`` (how a slide moves the sweeping leg:
      "skim", "press" or the plain "sweep"; docs/physics.md: The slides) and the physics variations
      ``timestep``, ``friction``,
      ``torso_mass_scale``, ``leg_mass_scale``, ``kp_scale``, ``slope`` (degrees, + uphill) and
      ``joint_noise`` (rad): the fields of ``mjwalker.lab.settings.SimSettings``, passed to
      ``WalkerSim``.
      The joint-reading noise is drawn from the environment's ``np_random``.
    - ``randomise``: draw a new physics variation at every ``reset()``.
    - ``terminate_on_fall``: end the episode when the body falls.
    - ``start_state``: 0..15 or "random".
    - ``width``, ``height``: frame size in pixels, at most the model's offscreen size (1280x720).
    - ``camera``: a camera of the model: "side" tracks the torso, "overview" is fixed.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": round(1 / settings.DEFAULT_ACTION_TIME),
    }

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        terminate_on_fall: bool = True,
        start_state: int | str = 0,
        width: int = render.VIDEO.width,
        height: int = render.VIDEO.height,
        camera: str = render.VIDEO.camera,
        randomise: bool = False,
        **sim_settings: Any,
    ):
        self.render_mode = _check_render_mode(render_mode, self.metadata["render_modes"])
        self.sim = sim.WalkerSim(**sim_settings)
        self.start_state = sim.check_start(start_state, self.sim.layout.n_legs)
        self.settings = self.sim.settings  # what randomise varies from
        self.randomise = bool(randomise)
        self.terminate_on_fall = bool(terminate_on_fall)
        model = self.sim.model
        self.width = validate.integer(width, "width", 1, model.vis.global_.offwidth)
        self.height = validate.integer(height, "height", 1, model.vis.global_.offheight)
        self.camera = render.check_camera(model, camera)
        self.observation_space = spaces.Discrete(self.sim.n_states)
        self.action_space = spaces.Discrete(self.sim.n_actions)
        # made on the first render(), so that building the env makes no GL context
        self._renderer = (
            render.ThreadRenderer(model, self.width, self.height, self.camera)
            if render_mode == "rgb_array"
            else None
        )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        self.sim.np_random = self.np_random  # the sim's reading noise follows the env's seed
        info: dict[str, Any] = {}
        if self.randomise:
            info["variation"] = settings.draw_variation(self.np_random)
            self.sim.configure(self.settings, **info["variation"])
        spec = (options or {}).get("state", self.start_state)
        state = self.sim.reset(sim.pick_start(spec, self.np_random, self.sim.layout.n_legs))
        body = self.sim.body
        return state, {"x_position": body.x_position(), "torso_z": body.torso_z(), **info}

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        try:
            state, reward = self.sim.go(action)
        except PhysicsError as fault:  # end the episode, keeping Gymnasium's contract
            return self.sim.state, 0.0, True, False, {"fault": str(fault)}
        moved = self.sim.last
        return state, reward, self.terminate_on_fall and moved.fell, False, step_info(moved)

    def render(self) -> np.ndarray | None:
        if self._renderer is None:
            _warn_no_render_mode(self)
            return None
        return self._renderer.render(self.sim.data)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


# -- many bodies at once ---------------------------------------------------------------------
