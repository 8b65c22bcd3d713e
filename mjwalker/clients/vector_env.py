"""``mjwalker/WalkerSim-v0`` as one Gymnasium vector environment of many bodies, stepped together
natively (:class:`WalkerSimVectorEnv`)."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space, iterate

from mjwalker.clients import render
from mjwalker.clients.envs import WalkerSimEnv, _check_render_mode, step_info
from mjwalker.clients.registration import SIM_ID
from mjwalker.core import validate
from mjwalker.core.errors import InvalidArgumentError, PhysicsError
from mjwalker.core.keywords import keywords_of
from mjwalker.lab import settings
from mjwalker.physics import sim
from mjwalker.physics.batch import WalkerBatch
from mjwalker.physics.model import load_model


class WalkerSimVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` bodies of ``mjwalker/WalkerSim-v0`` as one Gymnasium vector environment:
    ``gym.make_vec("mjwalker/WalkerSim-v0", num_envs=N, vectorization_mode="vector_entry_point")``.

    The bodies are those of one :class:`mjwalker.physics.batch.WalkerBatch`, stepped natively on
    ``nthread`` threads (default: the machine's cores; results do not depend on it). Body ``i``
    is ``WalkerSim-v0``'s env ``i`` under its time limit, with the same keywords
    (``randomise=True`` draws a variation per body at each of its resets, from the body's own
    ``np_random``): for the same seeds, the observations, rewards, terminations, truncations and
    infos are ``SyncVectorEnv``'s over ``WalkerSim-v0``, with the same autoreset
    (``AutoresetMode.NEXT_STEP``, in ``metadata``) and ``render()`` (a tuple of frames, one per
    body). Built on Gymnasium's public ``VectorEnv`` API only.
    """

    metadata: ClassVar[dict[str, Any]] = {
        **WalkerSimEnv.metadata,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = 200,
        nthread: int | None = None,
        **env_options: Any,
    ):
        """``env_options``: :class:`WalkerSimEnv`'s keywords, each body's, with its defaults."""
        options = keywords_of(WalkerSimEnv, env_options)
        sim_settings = options["sim_settings"]
        self.num_envs = validate.integer(num_envs, "num_envs", 1, 100_000)
        self.render_mode = _check_render_mode(options["render_mode"], self.metadata["render_modes"])
        self.start_state = sim.check_start(options["start_state"])
        self.max_episode_steps = (
            None
            if max_episode_steps is None
            else validate.positive_int(max_episode_steps, "max_episode_steps")
        )
        self.batch = WalkerBatch(self.num_envs, nthread=nthread, **sim_settings)
        self.settings = self.batch.sims[0].settings  # what randomise varies from
        self.randomise = bool(options["randomise"])
        self.terminate_on_fall = bool(options["terminate_on_fall"])
        model = self.batch.sims[0].model
        self.width = validate.integer(options["width"], "width", 1, model.vis.global_.offwidth)
        self.height = validate.integer(options["height"], "height", 1, model.vis.global_.offheight)
        self.camera = render.check_camera(model, options["camera"])
        self._model_path = sim_settings.get("model_path")
        first = self.batch.sims[0]
        self.single_observation_space = spaces.Discrete(first.n_states)
        self.single_action_space = spaces.Discrete(first.n_actions)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._randoms: list[np.random.Generator | None] = [None] * self.num_envs
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._started = False
        self._renderer: render.ThreadRenderer | None = None

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every body, seeding body ``i`` with ``seed + i`` (or ``seed[i]``), as
        ``SyncVectorEnv`` does."""
        seeds = self._seeds(seed)
        for i, single in enumerate(seeds):
            if single is not None or self._randoms[i] is None:
                self._randoms[i], _ = seeding.np_random(single)
        outcomes = self.batch.lent_each(lambda i, body: self._reset_one(i, body, options))
        self._autoreset[:] = False
        self._started = True
        infos: dict[str, Any] = {}
        for i, (_, info) in enumerate(outcomes):
            infos = self._add_info(infos, info, i)
        return self._observations(state for state, _ in outcomes), infos

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every body, or reset those whose episode ended last step (NEXT_STEP)."""
        if not self._started:
            raise gym.error.ResetNeeded("Cannot call env.step() before calling env.reset()")
        actions = list(iterate(self.action_space, actions))
        outcomes = self.batch.lent_each(lambda i, body: self._step_one(i, body, actions[i]))
        infos: dict[str, Any] = {}
        for i, outcome in enumerate(outcomes):
            infos = self._add_info(infos, outcome[4], i)
        terminated = np.array([outcome[2] for outcome in outcomes], dtype=np.bool_)
        truncated = np.array([outcome[3] for outcome in outcomes], dtype=np.bool_)
        self._autoreset = terminated | truncated
        return (
            self._observations(outcome[0] for outcome in outcomes),
            np.array([outcome[1] for outcome in outcomes], dtype=np.float64),
            terminated,
            truncated,
            infos,
        )

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One frame of each body, as ``SyncVectorEnv.render()`` gives them."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() needs a render mode: pass one at creation, e.g. gym.make_vec("
                f'"{SIM_ID}", num_envs=2, vectorization_mode="vector_entry_point", '
                'render_mode="rgb_array")'
            )
            return None
        if self._renderer is None:  # the textured scene: the bodies' twins have none
            textured = load_model(self._model_path, body=self.settings.body)
            self._renderer = render.ThreadRenderer(textured, self.width, self.height, self.camera)
        return tuple(self._renderer.render(body.data) for body in self.batch.sims)

    def close_extras(self, **kwargs: Any) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self.batch.close()

    def _seeds(self, seed: int | list[int | None] | None) -> list[int | None]:
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, int):
            return [seed + i for i in range(self.num_envs)]
        if len(seed) != self.num_envs:
            raise InvalidArgumentError(
                f"seed has {len(seed)} entries for {self.num_envs} envs: give one per env"
            )
        return list(seed)

    def _observations(self, states: Any) -> np.ndarray:
        return np.array(list(states), dtype=self.single_observation_space.dtype)

    def _reset_one(
        self, i: int, body: sim.WalkerSim, options: dict[str, Any] | None
    ) -> tuple[int, dict[str, Any]]:
        """Body ``i`` reset as ``WalkerSimEnv.reset`` resets its sim."""
        rng = self._randoms[i]
        body.np_random = rng
        info: dict[str, Any] = {}
        if self.randomise:
            info["variation"] = settings.draw_variation(rng)
            body.configure(self.settings, **info["variation"])
        spec = (options or {}).get("state", self.start_state)
        state = body.reset(sim.pick_start(spec, rng))
        self._elapsed[i] = 0
        return state, {"x_position": body.body.x_position(), "torso_z": body.body.torso_z(), **info}

    def _step_one(
        self, i: int, body: sim.WalkerSim, action: Any
    ) -> tuple[int, float, bool, bool, dict[str, Any]]:
        """Body ``i``'s step as ``WalkerSimEnv.step`` under ``TimeLimit``, or its reset."""
        if self._autoreset[i]:
            state, info = self._reset_one(i, body, None)
            return state, 0.0, False, False, info
        try:
            state, reward = body.go(action)
        except PhysicsError as fault:
            state, reward, terminated, info = body.state, 0.0, True, {"fault": str(fault)}
        else:
            moved = body.last
            terminated = self.terminate_on_fall and moved.fell
            info = step_info(moved)
        self._elapsed[i] += 1
        limit = self.max_episode_steps
        return state, reward, terminated, limit is not None and self._elapsed[i] >= limit, info
