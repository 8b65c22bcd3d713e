"""Sweeps as specs: a TOML file names a grid of runs; each run is one learner on one body with
its settings and seed, and reports its figures.

A spec::

    # what each energy weight learns (docs/learning.md: Learning in physics)
    [defaults]
    body = "biped"
    steps = 3000

    [[grid]]              # every list in a grid is crossed with the others
    learner = "model"
    energy_cost_weight = [0.0, 0.01, 0.05]

    [[grid]]              # the runs of all grids, in order
    learner = "q"
    energy_cost_weight = [0.0, 0.01, 0.05]
    seed = { range = 3 }  # 0, 1, 2

A run's keys are :data:`RUN_KEYS`: the ``body`` (a registry name, or a pose map's path relative to
the spec), the ``learner`` (:data:`LEARNERS`), the ``seed``, the discount ``gamma``, Q-learning's
settings (``steps``, ``eta``, ...) and the sim's (``energy_cost_weight``, ``slide``, ``friction``,
...); a ``variation`` run walks the table's gait under its settings (``variation = "random"`` draws
them from the seed) for ``walk_steps`` actions (160), and a learner walks its learnt gait and the
table's ``walk_steps`` actions (80) to measure them. A run without a seed is seeded from its key,
so a run's figures depend on nothing but the spec: not the backend, the workers or the order.

``engine = "warp"`` (and ``device = "cuda"`` or ``"cpu"``) runs a ``q`` run's ``bodies`` (2 or
more: bodies exploring into its one table) or a ``variation`` run on MuJoCo Warp
(docs/warp.md), within its tolerances of the C engine, the default; each run is still one task.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import json
import math
import socket
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from mjwalker.core import validate
from mjwalker.core.errors import InvalidFileError, MjwalkerError
from mjwalker.lab.settings import EVALUATION_STEPS, GAMMA, QSettings, SimSettings, q_settings

LEARNERS = {
    "q": "Q-learning in the sim (learn --env sim)",
    "model": "model identification: probes, a walk, policy iteration (learn --method model)",
    "probes": "policy iteration on the 64 probes from rest alone (no walk)",
    "variation": "the table's gait checked and walked under the run's settings (fidelity)",
    "stage2": "the hexapod one leg at a time: chunk k of n of its 4096 states' 49,152 probes "
    "from rest, against statics (scripts/hexapod_stage2.py)",
}
Q_KEYS = tuple(field.name for field in dataclasses.fields(QSettings))
SIM_KEYS = tuple(field.name for field in dataclasses.fields(SimSettings))
RUN_KEYS = (
    *("learner", "seed", "gamma", "variation", "walk_steps", "chunk", "chunks"),
    *("engine", "device", "bodies"),
    *(*Q_KEYS, *SIM_KEYS),
)
# engine = "warp": a run's bodies on MuJoCo Warp (docs/warp.md), for these learners
WARP_LEARNERS = ("q", "variation")
MAX_BODIES = 1000  # bodies = N: a q run's bodies exploring into its one table
STAGE2_FIGURES = ("pairs", "agree", "failures", "rest_states_agree", "rest_states")
STAGE2_FIGURES += ("statics_falls", "physics_falls")


@dataclass(frozen=True)
class Spec:
    """A parsed spec: its runs, each a dict of :data:`RUN_KEYS`, and its digest."""

    path: Path
    runs: tuple[dict[str, Any], ...]

    @property
    def digest(self) -> str:
        """sha256 of the runs: what a results database is tied to (comments do not count)."""
        return hashlib.sha256(json.dumps(self.runs, sort_keys=True).encode()).hexdigest()

    def to_json(self) -> str:
        return json.dumps({"spec": str(self.path), "runs": self.runs}, sort_keys=True)


def run_key(run: dict[str, Any]) -> str:
    """A run's identity: its settings as canonical JSON."""
    return json.dumps(run, sort_keys=True, separators=(",", ":"))


def run_seed(run: dict[str, Any]) -> int:
    """The run's own seed, or one drawn from its key (the same wherever and whenever it runs)."""
    if "seed" in run:
        return run["seed"]
    return int.from_bytes(hashlib.sha256(run_key(run).encode()).digest()[:4], "big")


def load_spec(path: str | Path) -> Spec:
    """Read and check a spec; a bad one raises InvalidFileError naming the problem."""
    path = Path(path)
    try:
        spec = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise InvalidFileError(f"no spec {path}: give a sweep spec's TOML file") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise InvalidFileError(f"spec {path} is not readable TOML ({error})") from None
    unknown = set(spec) - {"defaults", "grid"}
    if unknown or not isinstance(spec.get("grid"), list) or not spec["grid"]:
        raise InvalidFileError(
            f"spec {path}: expected a [defaults] table and one or more [[grid]] tables"
            + (f", not {sorted(unknown)}" if unknown else "")
        )
    runs = []
    for grid in spec["grid"]:
        runs += _grid_runs(path, {**spec.get("defaults", {}), **grid})
    keys = [run_key(run) for run in runs]
    if len(set(keys)) != len(keys):
        twice = next(key for key in keys if keys.count(key) > 1)
        raise InvalidFileError(f"spec {path}: the run {twice} is listed twice; list it once")
    return Spec(path, tuple(runs))


def _grid_runs(path: Path, grid: dict[str, Any]) -> list[dict[str, Any]]:
    unknown = sorted(set(grid) - set(RUN_KEYS))
    if unknown:
        raise InvalidFileError(
            f"spec {path}: unknown run keys {unknown}; a run takes {', '.join(RUN_KEYS)}"
        )
    if "learner" not in grid:
        raise InvalidFileError(f"spec {path}: each grid needs a learner: {', '.join(LEARNERS)}")
    names = list(grid)
    values = [_values(path, name, value) for name, value in grid.items()]
    runs = [dict(zip(names, combo, strict=True)) for combo in itertools.product(*values)]
    for run in runs:
        _check_run(path, run)
    return runs


def _values(path: Path, name: str, value: Any) -> list:
    """A grid entry's values: a list, ``{ range = N }`` for 0 .. N - 1, or one value."""
    if isinstance(value, dict):
        if set(value) != {"range"} or not isinstance(value["range"], int) or value["range"] < 1:
            raise InvalidFileError(
                f"spec {path}: {name} = {value}: a table here is {{ range = N }}, N >= 1"
            )
        return list(range(value["range"]))
    return value if isinstance(value, list) else [value]


def _check_run(path: Path, run: dict[str, Any]) -> None:
    """Every setting of ``run`` as the sim and the learners would take it, before any runs."""
    from mjwalker.bodies import registry

    if run["learner"] not in LEARNERS:
        raise InvalidFileError(
            f"spec {path}: unknown learner {run['learner']!r}; use one of {', '.join(LEARNERS)}"
        )
    if "body" in run and run["body"] not in registry.names():  # a pose map, beside the spec
        run["body"] = str((path.parent / run["body"]).resolve())
    try:
        validate.seed(run.get("seed"))
        validate.integer(run.get("walk_steps", 1), "walk_steps", 1, 16 * validate.MAX_CYCLES)
        chunks = validate.integer(run.get("chunks", 1), "chunks", 1, 4096)
        validate.integer(run.get("chunk", 0), "chunk", 0, chunks - 1)
        if run.get("variation", "random") != "random":
            raise InvalidFileError(f'variation = {run["variation"]!r}: the one kind is "random"')
        _check_engine(run)
        registry.get(run.get("body", SimSettings().body))
        SimSettings(**{key: run[key] for key in SIM_KEYS if key in run})
        run_q_settings(run)
    except MjwalkerError as error:
        raise InvalidFileError(f"spec {path}: run {run_key(run)}: {error}") from None


def _check_engine(run: dict[str, Any]) -> None:
    """``engine``, ``device`` and ``bodies`` as the learners take them."""
    engine = run.get("engine", "c")
    if engine not in ("c", "warp"):
        raise InvalidFileError(f'engine = {engine!r}: use "c" (MuJoCo) or "warp" (MuJoCo Warp)')
    if "device" in run and engine != "warp":
        raise InvalidFileError('device is for the Warp engine: add engine = "warp"')
    if "device" in run and not isinstance(run["device"], str):
        raise InvalidFileError(f'device = {run["device"]!r}: a Warp device, "cuda" or "cpu"')
    bodies = validate.integer(run.get("bodies", 1), "bodies", 1, MAX_BODIES)
    if bodies > 1 and run["learner"] != "q":
        raise InvalidFileError("bodies is for learner q (bodies exploring into one table)")
    if engine == "warp" and run["learner"] not in WARP_LEARNERS:
        raise InvalidFileError(
            f'engine = "warp" is for learner {" or ".join(WARP_LEARNERS)}, not {run["learner"]}'
        )
    if engine == "warp" and run["learner"] == "q" and bodies < 2:
        raise InvalidFileError(
            'engine = "warp" steps a batch of bodies: add bodies = N (2 or more)'
        )


def run_q_settings(run: dict[str, Any]) -> QSettings:
    """The run's Q-learning settings: the sim's defaults, with ``epsilon_final = "constant"`` for
    an epsilon that does not fall."""
    changes = {key: run[key] for key in Q_KEYS if key in run}
    if changes.get("epsilon_final") == "constant":
        constant = {**changes, "epsilon_final": None}  # None keeps the sim's default: set it after
        return QSettings.of(q_settings("sim", **constant), epsilon_final=None)
    return q_settings("sim", **changes)


def execute(run: dict[str, Any]) -> dict[str, Any]:
    """One run, from its settings alone (Dask workers call it): its figures, and the versions,
    host and time it ran with."""
    import mujoco

    import mjwalker

    started = time.perf_counter()
    figures = _figures(run, run_seed(run))
    return {
        "figures": figures,
        "version": mjwalker.__version__,
        "mujoco": mujoco.__version__,
        "host": socket.gethostname(),
        "wall_s": time.perf_counter() - started,
    }


def _figures(run: dict[str, Any], seed: int) -> dict[str, Any]:
    import numpy as np

    from mjwalker.app import learning
    from mjwalker.lab import gaits
    from mjwalker.lab.settings import draw_variation
    from mjwalker.physics import variations
    from mjwalker.physics.fidelity import WALK_STEPS

    sim = {key: run[key] for key in SIM_KEYS if key in run}
    if run["learner"] == "stage2":
        return _stage2(run.get("chunk", 0), run.get("chunks", 1))
    if run["learner"] == "variation":
        if run.get("variation") == "random":
            sim.update(draw_variation(np.random.default_rng(seed)))
        if run.get("engine", "c") == "warp":
            from mjwalker.warp import gaits

            body = sim.pop("body", SimSettings().body)
            walk = variations.GaitRun(sim, run.get("walk_steps", WALK_STEPS), seed)
            return gaits.gait_runs([walk], body=body, device=run.get("device"))[0]
        return variations.gait_figures(run.get("walk_steps", WALK_STEPS), seed, **sim)
    settings, steps = SimSettings(**sim), run.get("walk_steps", EVALUATION_STEPS)
    learnt = learning.learn_in_sim(
        "q" if run["learner"] == "q" else "model",
        gamma=run.get("gamma", GAMMA),
        q_settings=run_q_settings(run),
        seed=seed,
        settings=settings,
        walk_budget=0 if run["learner"] == "probes" else 64,
        evaluation_steps=steps,
        **_engine_options(run),
    )
    walked = learnt.walked
    return {
        "gait": gaits.story(learnt.gait),
        "cycle": list(learnt.gait.cycle),
        "steps": learnt.steps,
        "speed": walked.speed,
        "speed_ratio": learnt.speed_ratio,
        "cost_of_transport": _finite(walked.cost_of_transport),
        "flight_fraction": walked.flight_fraction,
        "peak": walked.peak,
        "falls": walked.falls,
    }


def _engine_options(run: dict[str, Any]) -> dict[str, Any]:
    """A q run's ``bodies`` and engine for ``learn_in_sim`` (none given: as before there were
    these keys)."""
    options: dict[str, Any] = {}
    if run.get("bodies", 1) > 1:
        options["bodies"] = run["bodies"]
    if run.get("engine", "c") == "warp":
        options.update(engine="warp", device=run.get("device"))
    return options


def _stage2(chunk: int, chunks: int) -> dict[str, Any]:
    """Every action of the hexapod_legs states ``chunk, chunk + chunks, ...``, each from rest, set
    against the statics-derived table (stage 2's figures, the run's share of them)."""
    from mjwalker.physics import stage2

    states = range(stage2.HEXAPOD_LEGS.n_states)[chunk::chunks]
    pairs = [(state, action) for state in states for action in range(stage2.HEXAPOD_LEGS.n_actions)]
    found = stage2.compare(stage2.probe(pairs, nthread=1, bodies=1), hexapod_statics())
    return {name: found[name] for name in STAGE2_FIGURES}


@functools.cache
def hexapod_statics():
    """The hexapod's statics-derived table, derived once a process (about 6 s)."""
    from mjwalker.physics import statics
    from mjwalker.physics.model import load_model

    return statics.derive(load_model(body="hexapod", textures=False))


def _finite(value: float) -> float | None:
    """JSON has no infinity: a gait that goes nowhere has no cost of transport."""
    return value if math.isfinite(value) else None
