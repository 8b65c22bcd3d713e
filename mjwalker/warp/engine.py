"""The Warp side of :class:`mjwalker.warp.WarpBatch`: worlds of one model on one Warp device,
each world's physics variation in MuJoCo Warp's per-world model fields, stepped through one
action's controls by captured graphs of a run of physics steps (CUDA graphs on a GPU, Warp's
CPU graphs on its CPU device), each step's sensors logged on the device.

This module imports ``warp`` and ``mujoco_warp``: :mod:`mjwalker.warp.batch` imports it only
once they are known to be installed.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
from collections.abc import Callable, Sequence

import mujoco
import mujoco_warp as mjw
import numpy as np
import warp as wp
from mujoco_warp._src import types as mjw_types
from mujoco_warp._src import warp_util

from mjwalker.core.errors import InvalidArgumentError

wp.config.quiet = True  # no banner
# ... and no line per module loaded or compiled
wp.config.log_level = max(wp.config.log_level, getattr(wp, "LOG_WARNING", 30))


@wp.kernel
def _set_controls(
    controls: wp.array3d(dtype=float), step: wp.array(dtype=int), ctrl: wp.array2d(dtype=float)
):
    world, j = wp.tid()
    ctrl[world, j] = controls[world, step[0], j]


@wp.kernel
def _log_sensors(
    sensordata: wp.array2d(dtype=float), step: wp.array(dtype=int), log: wp.array3d(dtype=float)
):
    world, j = wp.tid()
    log[world, step[0], j] = sensordata[world, j]


@wp.kernel
def _next_step(step: wp.array(dtype=int)):
    step[0] = step[0] + 1


# What Warp's native start says on a machine without a GPU, where the CPU device is the point
NO_DRIVER = "Warp CUDA warning: Could not find or load the NVIDIA CUDA driver"


def _start_warp() -> None:
    """``wp.init()`` (once a process: later calls do nothing), without the line its native code
    writes to stderr where there is no CUDA driver (expected there: the CPU device is used);
    anything else it writes is passed on."""
    import sys
    import tempfile

    sys.stderr.flush()
    with tempfile.TemporaryFile() as caught:
        kept = os.dup(2)
        try:
            os.dup2(caught.fileno(), 2)
            wp.init()
        finally:
            os.dup2(kept, 2)
            os.close(kept)
        caught.seek(0)
        said = caught.read().decode(errors="replace").splitlines()
    rest = [line for line in said if not line.startswith(NO_DRIVER)]
    if rest:
        print("\n".join(rest), file=sys.stderr)


def device_of(device: str | None) -> wp.context.Device:
    """The Warp device named (``"cpu"``, ``"cuda"``, ``"cuda:1"``; ``None``: Warp's default, a
    GPU where there is one)."""
    _start_warp()
    if str(device).startswith("cuda") and not wp.is_cuda_available():
        raise InvalidArgumentError(
            f"device {device!r}: Warp finds no GPU (no CUDA driver); this machine has "
            + ", ".join(str(d) for d in wp.get_devices())
            + ": use the cpu device (for checks), or a machine with a GPU"
        )
    try:
        return wp.get_device(device)
    except (RuntimeError, ValueError) as error:
        known = ", ".join(str(d) for d in wp.get_devices())
        raise InvalidArgumentError(
            f"device {device!r}: Warp cannot use it ({str(error).splitlines()[0]}); "
            f"this machine has {known}"
        ) from None


def _batched_fields(owner: type) -> list[str]:
    """The fields of a MuJoCo Warp dataclass that may hold one value per world."""
    return [
        f.name
        for f in dataclasses.fields(owner)
        if warp_util.is_array_spec(f.type) and getattr(f.type, "shape", ())[:1] == ("*",)
    ]


MODEL_FIELDS = _batched_fields(mjw_types.Model)
OPTION_FIELDS = _batched_fields(mjw_types.Option)


def _differing(models: Sequence[mujoco.MjModel], names: list[str], of) -> list[str]:
    first = models[0]
    return [
        name
        for name in names
        if hasattr(of(first), name)
        and any(
            not np.array_equal(getattr(of(other), name), getattr(of(first), name))
            for other in models[1:]
        )
    ]


def _unbatched_differences(models: Sequence[mujoco.MjModel]) -> list[str]:
    """The MjModel fields, other than MuJoCo Warp's per-world ones, that differ between
    ``models``: those the Warp engine cannot vary per body."""
    fields = [
        f.name
        for f in dataclasses.fields(mjw_types.Model)
        if warp_util.is_array_spec(f.type) and f.name not in MODEL_FIELDS
    ]
    return _differing(models, fields, lambda model: model)


def put_worlds(models: Sequence[mujoco.MjModel]) -> mjw_types.Model:
    """One MuJoCo Warp model of ``len(models)`` worlds, world ``i`` with the physics of
    ``models[i]`` (copies of one model, varied only in MuJoCo Warp's per-world fields)."""
    distinct = list({id(model): model for model in models}.values())
    fixed = _unbatched_differences(distinct)
    if fixed:
        raise InvalidArgumentError(
            f"the bodies' models differ in {', '.join(fixed)}, which MuJoCo Warp holds once "
            "for all worlds: step those variations on the C engine"
        )
    put = mjw.put_model(models[0])
    for names, of, target in (
        (MODEL_FIELDS, lambda model: model, put),
        (OPTION_FIELDS, lambda model: model.opt, put.opt),
    ):
        for name in _differing(distinct, names, of):
            shared = getattr(target, name)
            nominal = shared.numpy()
            first = np.asarray(getattr(of(models[0]), name), dtype=nominal.dtype)
            if first.size != nominal[0].size or not np.allclose(
                first.reshape(nominal[0].shape), nominal[0]
            ):
                raise InvalidArgumentError(
                    f"MuJoCo Warp holds {name} otherwise than MuJoCo does: the Warp engine "
                    "cannot vary it per body; step those variations on the C engine"
                )
            values = np.stack(
                [
                    np.asarray(getattr(of(model), name), dtype=nominal.dtype).reshape(
                        nominal[0].shape
                    )
                    for model in models
                ]
            )
            varied = wp.array(values, dtype=shared.dtype, shape=(len(models), *shared.shape[1:]))
            varied._is_batched = True
            setattr(target, name, varied)
    return put


@dataclasses.dataclass
class WorldState:
    """What the C engine's data holds of each world that the next step starts from."""

    qpos: np.ndarray  # (nworld, nq)
    qvel: np.ndarray
    act: np.ndarray
    ctrl: np.ndarray
    qacc_warmstart: np.ndarray
    time: np.ndarray  # (nworld,)


@dataclasses.dataclass
class Stepped:
    """What an action left in every world, read back to the host."""

    qpos: np.ndarray  # (nworld, nq)
    contacts: list[np.ndarray]  # each world's (ncon, 2) geom ids, as MjData.contact.geom
    log: np.ndarray  # (nworld, steps, nsensordata): each step's sensordata
    overflow: np.ndarray  # (nworld,) MuJoCo Warp's overflow bits (OverflowType)
    time: np.ndarray  # (nworld,)


def overflow_text(bits: int) -> str:
    names = [
        flag.name
        for flag in mjw_types.OverflowType
        if flag.value and not flag.value & (flag.value - 1) and bits & flag.value
    ]
    return ", ".join(names) or str(bits)


@contextlib.contextmanager
def _recording(kernels: dict) -> object:
    """Within it, ``wp.launch`` and ``wp.launch_tiled`` (as MuJoCo Warp calls them) only note
    the kernel launched (and its block size) in ``kernels``, running nothing; ``capture_if``
    and ``capture_while`` run their branches once, so every launch in them is noted."""

    def launch(kernel, dim=None, *args, **kwargs) -> None:
        dims = [dim] if isinstance(dim, int) else list(dim or ())
        if dims and min(dims) > 0:  # Warp launches nothing, and loads nothing, over no threads
            kernels.setdefault(kernel.module, kwargs.get("block_dim"))

    def capture_if(condition, on_true=None, on_false=None, stream=None, **kwargs) -> None:
        for branch in (on_true, on_false):
            if callable(branch):
                branch(**kwargs)

    def capture_while(condition, while_body, stream=None, **kwargs) -> None:
        if callable(while_body):
            while_body(**kwargs)

    saved = {name: getattr(wp, name) for name in _RECORDED}
    replaced = dict(zip(_RECORDED, (launch, launch, capture_if, capture_while), strict=True))
    try:
        for name, stand_in in replaced.items():
            setattr(wp, name, stand_in)
        yield kernels
    finally:
        for name, kept in saved.items():
            setattr(wp, name, kept)


_RECORDED = ("launch", "launch_tiled", "capture_if", "capture_while")


# The modules that took longest to compile on the CPU device (MuJoCo Warp 4.0.0, the biped:
# forward 9 s, sensor 8 s, ...), started first so that the last to finish is a short one; the
# rest follow, those of more kernels first. Only an order: a name not here still compiles.
SLOW_FIRST = (
    "mujoco_warp._src.forward",
    "mujoco_warp._src.sensor",
    "mujoco_warp._src.smooth",
    "_update_gradient_cholesky_",
    "mujoco_warp._src.passive",
    "mujoco_warp._src.derivative",
    "mujoco_warp._src.solver",
    "_tile_cholesky_",
    "_efc_contact_jac_",
    "_linesearch_",
    "_nxn_broadphase_",
    "_primitive_narrowphase_",
    "_transmission_",
    "_sensor_touch_",
)


def _order(module) -> tuple[int, int]:
    known = [i for i, name in enumerate(SLOW_FIRST) if module.name.startswith(name)]
    return (known[0] if known else len(SLOW_FIRST), -len(module.kernels))


def preload(step: Callable[[], None], device: wp.context.Device, workers: int | None = None) -> int:
    """Compile (or load from Warp's cache) every kernel module that ``step`` launches, on
    ``workers`` threads at once (default: the machine's cores, up to 8): Warp otherwise
    compiles each module when it is first launched, one after another, which on a fresh
    machine's CPU device takes most of a minute. ``step`` is first run with its launches only
    noted (MuJoCo Warp's step launches kernels and reads nothing back, as a graph capture needs);
    what it misses still loads at its first launch. Returns how many modules it loaded."""
    workers = workers if workers is not None else min(os.cpu_count() or 1, 8)
    kernels: dict = {}
    try:
        with _recording(kernels):
            step()
    except Exception:  # the noting is only a head start: the step loads the rest
        pass
    by_block: dict = {}
    for module, block_dim in ((module, kernels[module]) for module in sorted(kernels, key=_order)):
        by_block.setdefault(block_dim, []).append(module)
    for block_dim, modules in by_block.items():
        wp.force_load(device=device, modules=modules, block_dim=block_dim, max_workers=workers)
    return len(kernels)


# Physics steps a captured graph. Recording a step costs milliseconds of Python, once; replaying
# it, on Warp's CPU device for a few worlds, 70 to 110 us whether the graph holds 1 step or 25
# (measured): 1 there. On a GPU, where a graph's launch costs microseconds, more may pay (not
# measured: no GPU lent).
GRAPH_STEPS = 1


class Worlds:
    """``len(models)`` worlds stepped together through actions of ``steps`` physics steps on
    ``device``; ``rest`` is a data of the model to size MuJoCo Warp's data by."""

    def __init__(
        self,
        models: Sequence[mujoco.MjModel],
        rest: mujoco.MjData,
        steps: int,
        device: wp.context.Device,
        nconmax: int | None = None,
        njmax: int | None = None,
        recentre: Sequence[int] = (),
    ):
        self.nworld, self.steps, self.device = len(models), steps, device
        # The qpos of the root's horizontal position, which is put back to 0 before every
        # action and kept here in float64: the physics does not change along the floor, and
        # float32 holds a position of 15 m only to 1e-6 m (a walk would drift by 1e-4 m).
        self.recentre = np.asarray(recentre, dtype=int)
        self.offset = np.zeros((self.nworld, len(self.recentre)))
        model = models[0]
        self.nu, self.nsensordata = model.nu, model.nsensordata
        with wp.ScopedDevice(device):
            self.model = put_worlds(models)
            self.data = mjw.put_data(model, rest, nworld=self.nworld, nconmax=nconmax, njmax=njmax)
            self.controls = wp.zeros((self.nworld, steps, model.nu), dtype=float)
            self.log = wp.zeros((self.nworld, steps, model.nsensordata), dtype=float)
            self.step = wp.zeros(1, dtype=int)
            preload(self._one_step, device)  # compiles (or loads) the kernels, in parallel
            self._one_step()  # compiles (or loads) every kernel before the capture
            wp.synchronize_device(device)
            # GRAPH_STEPS physics steps a graph, and a graph of the rest: an action replays a
            # few graphs, not one a physics step (each replay a call from Python)
            self.runs = [(self._captured(GRAPH_STEPS), steps // GRAPH_STEPS)]
            if steps % GRAPH_STEPS:
                self.runs.append((self._captured(steps % GRAPH_STEPS), 1))

    def _captured(self, steps: int):
        """A graph of ``steps`` physics steps."""
        with wp.ScopedCapture(self.device) as capture:
            for _ in range(steps):
                self._one_step()
        return capture.graph

    def _one_step(self) -> None:
        shape = (self.nworld, self.nu)
        wp.launch(_set_controls, dim=shape, inputs=[self.controls, self.step, self.data.ctrl])
        mjw.step(self.model, self.data)
        wp.launch(
            _log_sensors,
            dim=(self.nworld, self.nsensordata),
            inputs=[self.data.sensordata, self.step, self.log],
        )
        wp.launch(_next_step, dim=1, inputs=[self.step])

    def put(self, state: WorldState) -> None:
        """Start every world from ``state`` (nothing else of a step carries over to the next)."""
        with wp.ScopedDevice(self.device):
            data = self.data
            qpos = state.qpos.copy()
            self.offset = qpos[:, self.recentre].copy()
            qpos[:, self.recentre] = 0.0
            for name, values in (
                ("qpos", qpos),
                ("qvel", state.qvel),
                ("act", state.act),
                ("ctrl", state.ctrl),
                ("qacc_warmstart", state.qacc_warmstart),
                ("time", state.time),
            ):
                if values.size:
                    getattr(data, name).assign(values.astype(np.float32))
            data.overflow.zero_()

    def act(self, controls: np.ndarray) -> Stepped:
        """Step every world through its ``(steps, nu)`` controls (``controls[i]``, one row a
        physics step) and read back where it ended."""
        with wp.ScopedDevice(self.device):
            self.controls.assign(np.ascontiguousarray(controls, dtype=np.float32))
            self.step.zero_()
            for graph, times in self.runs:
                for _ in range(times):
                    wp.capture_launch(graph)
            return self.read()

    def read(self) -> Stepped:
        data = self.data
        wp.synchronize_device(self.device)
        ncon = min(int(data.nacon.numpy()[0]), data.naconmax)
        geom = data.contact.geom.numpy()[:ncon]
        world = data.contact.worldid.numpy()[:ncon]
        order = np.argsort(world, kind="stable")
        bounds = np.searchsorted(world[order], np.arange(self.nworld + 1))
        contacts = [geom[order[bounds[i] : bounds[i + 1]]] for i in range(self.nworld)]
        raw = data.qpos.numpy()
        qpos = raw.astype(np.float64)
        if self.recentre.size:
            qpos[:, self.recentre] += self.offset
            self.offset = qpos[:, self.recentre].copy()
            raw[:, self.recentre] = 0.0
            data.qpos.assign(raw)
        return Stepped(
            qpos=qpos,
            contacts=contacts,
            log=self.log.numpy(),
            overflow=data.overflow.numpy(),
            time=data.time.numpy().astype(np.float64),
        )
