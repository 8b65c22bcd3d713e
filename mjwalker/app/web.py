"""The lab in a browser: what the page's physics runs on, exported from the Python definitions
(:func:`export`), and a static server for ``web/`` (:func:`serve`).

Nothing the page runs on is retyped in JavaScript. :func:`export` writes ``lab.json`` (the table,
its moves and presets, the solvers' constants, the gait names, the action's easing and control
schedule constants, the slide designs, the settings' defaults, and per body its legs, pose
targets, the indices the sim reads and its fall rule) and, per body of the lab's table (16 states,
4 actions), its scene as MJCF text (``BODY.xml``) and as MuJoCo's compiled binary model
(``BODY.mjb``, without textures, which only pictures use). The page's physics loads the binary:
MJCF text holds six significant digits, and the composed bodies' (the hexapod's quaternions) do
not compile back bit for bit (1e-6 m over an action), where the binary is the model Python steps.

``web/data`` holds a generated copy; ``tests/test_web.py`` checks that it is current and that the
JavaScript in ``web/src`` (sim.js, lab.js) gives Python's transitions, walks and policies.
"""

from __future__ import annotations

import dataclasses
import functools
import http.server
import json
import math
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from mjwalker.core import files, validate
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import gaits, planning, poses, qlearning, settings, solvers, table

WEB_DIR = Path(__file__).resolve().parents[2] / "web"  # the page, in a source checkout
FORMAT = 1  # lab.json's layout; the page refuses another
# Headless Chromium with WebGL2 on a machine without a GPU (SwiftShader through ANGLE): how the
# tests and scripts/bench_web.py open the page.
CHROMIUM_ARGS = [
    "--headless=new",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--no-first-run",
    "--no-default-browser-check",
]


def _floats(values: Any) -> list:
    """Numbers (a numpy array, a tuple) as plain Python floats, nested as given."""
    return np.asarray(values, dtype=float).tolist()


def _ints(values: Any) -> list:
    return np.asarray(values, dtype=np.int64).tolist()


def _columns(index: Any) -> list[int]:
    """A slice or an index array of sensordata columns, as a list of column numbers."""
    if isinstance(index, slice):
        return list(range(index.start, index.stop))
    return _ints(index)


def _shape(leg: Any) -> dict:
    """A leg shape (:mod:`mjwalker.lab.poses`) as data."""
    if isinstance(leg, poses.LinkedLeg):
        return {"kind": "linked", "n_joints": leg.n_joints}
    return {"kind": "mapped", "n_joints": leg.n_joints, "targets": _floats(leg.targets)}


def _body(name: str) -> tuple[dict, str, bytes]:
    """A body's entry in lab.json, its scene as MJCF text and its compiled model (MJB)."""
    import mujoco

    from mjwalker.bodies import registry
    from mjwalker.physics.measure import Body
    from mjwalker.physics.model import gravity, load_model

    plan = registry.get(name)
    spec = (
        plan.compose()
        if plan.compose is not None
        else mujoco.MjSpec.from_file(str(plan.scene_path))
    )
    model = load_model(body=name, textures=False)  # bit-identical physics (model.load_model)
    binary = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, binary)
    body = Body(model, mujoco.MjData(model), plan)
    entry = {
        "name": name,
        "scene": f"{name}.xml",
        "model": f"{name}.mjb",
        **_plan(plan),
        "sizes": {
            "nq": model.nq,
            "nv": model.nv,
            "nu": model.nu,
            "nsensordata": model.nsensordata,
        },
        "timestep": float(model.opt.timestep),
        "weight": float(model.body_mass.sum()) * gravity(model),
        "index": _index(body, model, plan),
        "log": _log_columns(body.log_columns),
    }
    return entry, spec.to_xml(), binary.tobytes()


def _plan(plan: Any) -> dict:
    """What a body's plan (:mod:`mjwalker.bodies.registry`) says: its root, legs, poses and
    moves, its camera and its fall rule."""
    return {
        "root": plan.root,
        "free": plan.free,
        "n_legs": plan.n_legs,
        "n_states": plan.n_states,
        "n_actions": plan.n_actions,
        "groups": [list(group) for group in plan.groups],
        "leg_names": list(plan.leg_names),
        "legs": [_leg(leg) for leg in plan.legs],
        "joints": plan.joints,
        "camera": plan.camera,
        "view": list(plan.view),
        "torso": plan.torso,
        "fall": dataclasses.asdict(plan.fall),
        # every leg joint's target (layout.joints order) in each state: where reset puts them
        "state_targets": [
            _floats(plan.pose_targets(table.decode(s, plan.n_legs))) for s in range(plan.n_states)
        ],
        "leg_moves": [[[int(x) for x in move] for move in row] for row in plan.leg_moves],
        "moves": [[move.name for move in row] for row in plan.moves],
        "trans": [list(row) for row in plan.trans],
    }


def _leg(leg: Any) -> dict:
    """A leg of a body's plan: its joints, foot, links, shape and the targets of its poses."""
    return {
        "name": leg.name,
        "joints": list(leg.joints),
        "foot": leg.foot,
        "links": list(leg.links),
        "shape": _shape(leg.shape),
        # the joint targets of each pose 0..3 (table.Pose)
        "pose_targets": _floats([leg.shape.pose_targets(p) for p in table.Pose]),
    }


def _index(body: Any, model: Any, plan: Any) -> dict:
    """The model's indices the sim reads (:class:`mjwalker.physics.measure.Body`)."""
    optional = {
        key: None if value is None else int(value)
        for key, value in (("rooty", body.rooty), ("pitch", body.pitch))
    }
    return {
        "rootx": int(body.rootx),
        "rootz": int(body.rootz),
        **optional,
        "root_quat": None if body.root_quat is None else int(body.root_quat.start),
        "torso_origin": _floats(body.torso_origin),
        "leg_qpos": _ints(body.leg_qpos),
        "leg_ctrl": _ints(body.leg_ctrl),
        "group_ctrl": [_ints(cols) for cols in body.group_ctrl],
        "floor": int(body.floor),
        "torso_geom": int(body.torso_geom),
        "feet": _ints(body.feet),
        "foot_radius": _floats(body.foot_radius),
        "torso_body": int(model.body(plan.torso).id),
        "body_masses": [plan.torso, *plan.leg_bodies],
        "friction_geoms": ["floor", *plan.feet],
    }


def _log_columns(at: Any) -> dict:
    """The sensordata columns of each logged quantity."""
    return {
        "force": _columns(at.force),
        "speed": _columns(at.speed),
        "touch": _columns(at.touch),
        "torso_velocity": _columns(at.torso_velocity),
        "foot_velocity": [_columns(cols) for cols in at.foot_velocity],
        "foot_spin": [_columns(cols) for cols in at.foot_spin],
    }


def _settings_defaults(family: type) -> dict:
    return {item.name: item.default for item in dataclasses.fields(family)}


def _bodies() -> tuple[dict, dict[str, str], dict[str, bytes]]:
    """Each table body's entry in lab.json by its name, and its MJCF text and MJB bytes by file
    name."""
    from mjwalker.bodies import registry

    bodies, xmls, binaries = {}, {}, {}
    for name in registry.table_bodies():
        entry, xml, binary = _body(name)
        bodies[name] = entry
        xmls[entry["scene"]] = xml
        binaries[entry["model"]] = binary
    return bodies, xmls, binaries


def lab_data() -> tuple[dict, dict[str, str], dict[str, bytes]]:
    """lab.json's content, and each body's MJCF text and MJB bytes by file name."""
    import mujoco

    from mjwalker.physics import action, measure, trials

    bodies, xmls, binaries = _bodies()
    data = {
        "format": FORMAT,
        "mujoco": mujoco.__version__,
        "table": _table(),
        "rewards": {name: _floats(matrix) for name, matrix in table.REWARDS.items()},
        "default_reward": table.DEFAULT_REWARD,
        "solvers": {
            "gamma": settings.GAMMA,
            "tie_tolerance": planning.TIE_TOLERANCE,
            "tol": 1e-10,  # policy_iteration's default
            "max_value_scale": validate.MAX_VALUE_SCALE,
            "eps": float(2.0**-52),  # numpy's finfo(float).eps, in _tie_tolerance
        },
        "q_settings": {key: dataclasses.asdict(value) for key, value in settings.Q_PRESETS.items()},
        "walk_start": settings.WALK_START,
        "evaluation_steps": settings.EVALUATION_STEPS,
        "table_walk_policy": _ints(trials.table_walk_policy()),
        "gaits": _gaits(),
        "action": {
            "ease_fraction": action.EASE_FRACTION,
            "control_period": measure.CONTROL_PERIOD,
            "settle_time": measure.SETTLE_TIME,
            "accel_window": measure.ACCEL_WINDOW,
            "arena": list(measure.ARENA),
            "max_action_time": validate.MAX_ACTION_TIME,
        },
        "settings": _settings_defaults(settings.SimSettings),
        "slides": {
            name: dataclasses.asdict(design) for name, design in poses.SLIDE_DESIGNS.items()
        },
        "default_slide": poses.DEFAULT_SLIDE,
        "linked_leg": {
            "link_length": poses.LINK_LENGTH,
            "foot_radius": poses.FOOT_RADIUS,
            "leg_angle": poses.LEG_ANGLE,
            "down_bend": poses.DOWN_BEND,
            "up_bend": poses.UP_BEND,
            "up_threshold": poses.UP_THRESHOLD,
            "stand_height": poses.STAND_HEIGHT,
        },
        "curve": {"trace_steps": qlearning.TRACE_STEPS, "curve_points": solvers.CURVE_POINTS},
        "body_names": list(bodies),
        "bodies": bodies,
    }
    _check_finite(data)
    return data, xmls, binaries


def _table() -> dict:
    """The abstract table (:mod:`mjwalker.lab.table`): its poses, transitions and moves."""
    return {
        "n_poses": table.N_POSES,
        "n_states": table.N_STATES,
        "n_actions": table.N_ACTIONS,
        "leg_names": list(table.LEG_NAMES),
        "poses": [
            {"name": p.name, "label": p.label, "up": p.up, "forward": p.forward} for p in table.Pose
        ],
        "trans": [list(row) for row in table.TRANS],
        "moves": [[move.name for move in row] for row in table.MOVES],
        "move_names": {move.name: move.value for move in table.Move},
        "leg_moves": [[[int(x) for x in move] for move in row] for row in table.LEG_MOVES],
        "action_names": list(table.ACTION_NAMES),
        "standing_states": list(table.STANDING_STATES),
        "crouch_states": list(table.CROUCH_STATES),
    }


def _gaits() -> dict:
    """The gaits' names (:mod:`mjwalker.lab.gaits`)."""
    known = [
        {"pairs": sorted([int(s), int(a)] for s, a in pairs), "name": gait}
        for pairs, gait in gaits.KNOWN_GAITS.items()
    ]
    return {
        "known": known,
        "move_words": {move.name: word for move, word in gaits.MOVE_WORDS.items()},
        "told": {name: [m.name for m in moves] for name, moves in gaits._TOLD.items()},
    }


def _check_finite(value: Any) -> None:
    if isinstance(value, dict):
        for item in value.values():
            _check_finite(item)
    elif isinstance(value, list):
        for item in value:
            _check_finite(item)
    elif isinstance(value, float) and not math.isfinite(value):
        raise ValueError("lab.json holds a NaN or an infinity")


def lab_json(data: dict) -> str:
    """lab.json's text: sorted keys, so that an export is the same bytes each time."""
    return json.dumps(data, indent=1, sort_keys=True, allow_nan=False) + "\n"


def export(folder: str | Path) -> list[Path]:
    """Write lab.json and each body's BODY.xml and BODY.mjb into ``folder`` (made if missing);
    the paths written."""
    folder = files.make_folder(folder)
    data, xmls, binaries = lab_data()
    contents = {"lab.json": lab_json(data).encode("utf-8")}
    contents |= {name: text.encode("utf-8") for name, text in xmls.items()} | binaries
    written = []
    for name, blob in contents.items():
        with files.open_output(folder / name, "wb") as handle:  # whole, or not at all
            handle.write(blob)
        written.append(folder / name)
    return written


class _Handler(http.server.SimpleHTTPRequestHandler):
    extensions_map: ClassVar[dict[str, str]] = {
        **http.server.SimpleHTTPRequestHandler.extensions_map,
        ".js": "text/javascript",
        ".mjs": "text/javascript",
        ".wasm": "application/wasm",
        ".json": "application/json",
        ".mjb": "application/octet-stream",
    }

    def log_message(self, format: str, *args: Any) -> None:  # quiet: one line per file is noise
        pass


def page_dir(root: str | Path | None = None) -> Path:
    """The page to serve: ``root``, or the source checkout's ``web/`` (an editable install, or
    mjwalker run from its checkout), or ``web/`` in the working directory; one line if none
    holds the page. (A wheel does not carry the page: it lives in the checkout, with its
    node_modules.)"""
    found = [Path(root)] if root is not None else [WEB_DIR, Path.cwd() / "web"]
    for folder in found:
        if (folder / "index.html").is_file():
            return folder
    raise InvalidArgumentError(
        f"no page in {' or '.join(map(str, found))}: run mjwalker web in mjwalker's checkout "
        "(after npm ci --prefix web), or give --root DIR"
    )


def server(port: int = 8000, root: str | Path = WEB_DIR) -> http.server.ThreadingHTTPServer:
    """A threading static server of ``root`` on 127.0.0.1 (port 0: any free one)."""
    root = Path(root)
    if not (root / "data" / "lab.json").is_file():
        raise InvalidArgumentError(
            f"{root}: no data/lab.json: run from mjwalker's source checkout, or "
            f"mjwalker web --export {root / 'data'} first"
        )
    handler = functools.partial(_Handler, directory=str(root))
    try:
        return http.server.ThreadingHTTPServer(("127.0.0.1", port), handler)
    except OSError as error:
        raise InvalidArgumentError(
            f"cannot serve on 127.0.0.1:{port} ({error.strerror}): choose another --port, or 0"
        ) from None


def serve(port: int = 8000, root: str | Path = WEB_DIR) -> None:
    """Serve ``root`` (web/, with its data and node_modules) on 127.0.0.1 until Ctrl-C."""
    httpd = server(port, root)
    host, bound = httpd.server_address[:2]
    print(f"mjwalker web: serving {root} at http://{host}:{bound}/ (Ctrl-C ends it)", flush=True)
    try:
        httpd.serve_forever()
    except KeyboardInterrupt:
        print("mjwalker web: stopped", flush=True)
    finally:
        httpd.server_close()


def cmd_web(args: Any) -> int:
    """``mjwalker web``: ``--export DIR`` writes the page's data; otherwise serve web/."""
    if args.export is not None:
        for path in export(args.export):
            print(f"wrote {path}")
        return 0
    serve(args.port, page_dir(args.root))
    return 0
