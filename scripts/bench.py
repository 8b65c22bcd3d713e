"""mjwalker's speed, measured side by side: every figure is a ratio taken in one run.

- the sim loop (WalkerSim.go, one mujoco.rollout call per action) against MuJoCo's raw limit:
  mj_step on the same model and data for the same physics steps and controls, with no Python
  work between control updates;
- batched probing with mujoco.rollout on 2 threads against 1;
- many bodies: a WalkerBatch of 64 on 2 threads against 1 (and one mujoco.rollout call of the
  same actions on 2 threads against 1, MuJoCo's own scaling), the memory of 1000 bodies against
  WalkerSims', fidelity's random variations in one batch on 2 threads against 1, and the native
  vector env against Gymnasium's SyncVectorEnv and AsyncVectorEnv over WalkerSim-v0, and
  ``fidelity --variations 100`` against the code before issue 18 (commit PRE_BATCH, checked out
  in a temporary git worktree: only in a git checkout, and only without --quick; three rounds
  in turns), its JSON checked equal;
- policy iteration and Q-learning on the table against pymdptoolbox and the lab's pure-Python way;
- offscreen rendering against MuJoCo's default Renderer settings;
- how cost grows: 1, 2 and 4 sims stepped together, and the solvers on random MDPs of 256 and
  4096 states.

Medians of repeated runs taken in turns (stdlib timing: CPU time for one thread, wall time for
threaded probing and rendering). Prints each ratio with its target and writes them all to
--json (default: bench.json). pymdptoolbox is a benchmark-only dependency (pip install
".[bench]"); without it, those two comparisons are skipped.

    python scripts/bench.py [--quick] [--threads N]
    python scripts/bench.py --engine warp [--device cpu|cuda] [--quick] [--threads N]

``--engine warp`` times the MuJoCo Warp batch (mjwalker.warp.WarpBatch, pip install
".[gpu]") against WalkerBatch instead: steps/s and actions/s for 64, 1024 and 8192 bodies.
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

# Importing mjwalker picks Mesa's EGL on a headless machine; mujoco must load after it.
from mjwalker.clients import render
from mjwalker.core import files
from mjwalker.lab import poses, solvers, table
from mjwalker.physics import identify, sim

RESULTS: dict = {}


def median_time(run: Callable[[], object], repeats: int, clock=time.process_time) -> float:
    """Median time of ``run``, with the garbage collector paused as timeit does. The default
    clock is this process's CPU time, which other load on a shared machine barely moves; runs
    that use several threads need wall time (``time.perf_counter``)."""
    times = []
    for _ in range(repeats):
        gc.collect()
        gc.disable()
        try:
            started = clock()
            run()
            times.append(clock() - started)
        finally:
            gc.enable()
    return statistics.median(times)


def batch(run: Callable[[], object], calls: int) -> Callable[[], None]:
    """``run`` called ``calls`` times: one timing sample of a sub-millisecond function."""

    def many() -> None:
        for _ in range(calls):
            run()

    return many


def median_times(
    first: Callable[[], object], second: Callable[[], object], repeats: int, clock=time.process_time
) -> tuple[float, float]:
    """Median times of two runs taken in turns, so that both meet the same machine load."""
    pairs = [(median_time(first, 1, clock), median_time(second, 1, clock)) for _ in range(repeats)]
    return statistics.median(p[0] for p in pairs), statistics.median(p[1] for p in pairs)


def report(name: str, ratio: float, target: float | None, detail: str) -> None:
    verdict = ""
    if target is not None:
        verdict = f" (target >= {target:g}: {'ok' if ratio >= target else 'MISSED'})"
    print(f"{name:<34} {ratio:8.2f}x{verdict}  {detail}")
    RESULTS[name] = {"ratio": ratio, "target": target, "detail": detail}


# -- the sim loop --------------------------------------------------------------------------------


def sim_loop(transitions: int, repeats: int) -> None:
    import mujoco

    walker = sim.WalkerSim()
    actions = np.random.default_rng(0).integers(4, size=transitions).tolist()
    # The raw limit replays exactly the controls go() sets, chunk by chunk, on the same physics.
    chunks = []
    state = 1
    for action in actions:
        leg, start_pose, end_pose = table.leg_move(state, action)
        chunks.append((leg, poses.ease_schedule(start_pose, end_pose, walker.steps.chunks)))
        state = table.TRANS[state][action]
    ease_steps, hold_steps = walker.steps.chunk, walker.steps.hold
    model, data, body = walker.model, walker.data, walker.body

    def through_go() -> None:
        walker.reset(1)
        for action in actions:
            walker.go(action)

    def raw() -> None:
        walker.reset(1)
        for leg, schedule in chunks:
            for targets in schedule:
                body.set_joint_targets(leg, targets)
                mujoco.mj_step(model, data, ease_steps)
            mujoco.mj_step(model, data, hold_steps)

    go_time, raw_time = median_times(through_go, raw, repeats)
    report(
        "sim loop: go() vs raw mj_step",
        raw_time / go_time,
        0.95,
        f"{transitions / go_time:.0f} vs {transitions / raw_time:.0f} transitions/s, "
        f"{walker.n_substeps} physics steps each",
    )

    for count in (1, 2, 4):
        walkers = [sim.WalkerSim() for _ in range(count)]
        per = max(1, transitions // count)

        def together(walkers=walkers, per=per) -> None:
            for w in walkers:
                w.reset(1)
            for action in actions[:per]:
                for w in walkers:
                    w.go(action)

        elapsed = median_time(together, repeats)
        report(
            f"sims stepped together: {count}",
            1.0,
            None,
            f"{count * per / elapsed:.0f} transitions/s in all",
        )


def batched_probing(rounds: int, warm: bool = True) -> None:
    """64 probes on 2 threads against 1, ``rounds`` times in turns, after a probe of each to warm
    them (unless ``warm`` is False: --quick, whose timings are not figures)."""
    walker = sim.WalkerSim()
    with identify.BatchProber(walker, 1) as single, identify.BatchProber(walker, 2) as double:
        if warm:
            single.probe(), double.probe()  # rest states and controls made, as in repeated use
        one, two = median_times(single.probe, double.probe, rounds, time.perf_counter)
    report(
        "batched probing: 2 threads vs 1",
        one / two,
        1.8,
        f"64 probes in {one * 1e3:.0f} ms vs {two * 1e3:.0f} ms; {os.cpu_count()} cores",
    )


# -- many bodies ---------------------------------------------------------------------------------


def many_bodies(actions: int, repeats: int, bodies: int = 64, memory_bodies: int = 1000) -> None:
    from mjwalker.physics.batch import WalkerBatch

    plan = np.random.default_rng(1).integers(4, size=(actions, bodies))
    with (
        WalkerBatch(bodies, nthread=1, seed=0) as one,
        WalkerBatch(bodies, nthread=2, seed=0) as two,
    ):

        def run(batch):
            return lambda: [batch.reset(1), *(batch.go(row) for row in plan)]

        one_time, two_time = median_times(run(one), run(two), repeats, time.perf_counter)
    report(
        f"batch of {bodies} bodies: 2 threads vs 1",
        one_time / two_time,
        1.8,
        f"{actions * bodies / two_time:.0f} vs {actions * bodies / one_time:.0f} actions/s",
    )
    rollout_ceiling(repeats, bodies)
    sims = max(2, memory_bodies // 50)
    per_sim = resident_growth(f"[sim.WalkerSim() for _ in range({sims})]") / sims
    batch_mb = resident_growth(
        f"WalkerBatch({memory_bodies}, nthread=2, seed=0).go([1] * {memory_bodies})"
    )
    budget = 0.3 * memory_bodies  # MB: 300 kB a body
    report(
        f"memory: {budget:.0f} MB / {memory_bodies} batch bodies",
        budget / batch_mb,
        1.0,
        f"{memory_bodies} bodies in {batch_mb:.0f} MB ({batch_mb * 1000 / memory_bodies:.0f} kB "
        f"each, {per_sim:.1f} MB a sim: {per_sim * memory_bodies / batch_mb:.0f}x less), "
        "resident, in a fresh process",
    )


def rollout_ceiling(repeats: int, bodies: int) -> None:
    """What MuJoCo alone gets from a second thread on such actions: one ``mujoco.rollout`` call
    stepping ``bodies`` pushes and swings from rest (their controls and sensors as the batch's),
    on 2 threads against 1; the batch's own ratio is measured against this."""
    import mujoco
    from mujoco import rollout

    from mjwalker.physics.action import action_controls

    walker = sim.WalkerSim()
    walker.reset(1)
    model = walker.model
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    start = np.empty(mujoco.mj_stateSize(model, full))
    mujoco.mj_getState(model, walker.data, start, full)
    starts = np.tile(start, (bodies, 1))
    controls = np.stack(
        [action_controls(walker.body, 1, i % 4, walker.steps) for i in range(bodies)]
    )
    log = np.empty((bodies, walker.steps.total, model.nsensordata))
    runners = {n: rollout.Rollout(nthread=n) for n in (1, 2)}

    def run(n: int) -> Callable[[], None]:
        datas = [mujoco.MjData(model) for _ in range(n)]
        return lambda: runners[n].rollout(
            [model] * bodies, datas, starts, controls, nstep=walker.steps.total, sensordata=log
        )

    one, two = median_times(run(1), run(2), repeats, time.perf_counter)
    report(
        f"mujoco.rollout of {bodies} such actions: 2 threads vs 1",
        one / two,
        None,
        f"{bodies / two:.0f} vs {bodies / one:.0f} actions/s: MuJoCo's own thread scaling here",
    )


def resident_growth(statement: str) -> float:
    """How much resident memory (MB) ``statement`` adds, run in a fresh Python process."""
    code = (
        "import os\n"
        "from mjwalker.physics import sim\n"
        "from mjwalker.physics.batch import WalkerBatch\n"
        "def mb():\n"
        "    with open('/proc/self/statm') as statm:\n"
        "        return int(statm.read().split()[1]) * os.sysconf('SC_PAGE_SIZE') / 2**20\n"
        "sim.WalkerSim().go(1)\n"  # imports and first-use allocations out of the figure
        "before = mb()\n"
        f"kept = {statement}\n"
        "print(mb() - before)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(done.stdout.split()[-1])


def fidelity_batch(variations: int, rounds: int, steps: int | None = None) -> None:
    """``variations`` random variations (each a check and a walk of ``steps`` actions, the
    fidelity command's length when None) on 2 threads against 1."""
    from mjwalker.physics import variations as physics_variations

    runs = physics_variations.random_runs(variations)
    if steps is not None:
        runs = [dataclasses.replace(run, steps=steps) for run in runs]
    one, two = median_times(
        lambda: physics_variations.gait_runs(runs, nthread=1),
        lambda: physics_variations.gait_runs(runs, nthread=2),
        rounds,
        time.perf_counter,
    )
    report(
        f"fidelity: {variations} variations, 2 threads vs 1",
        one / two,
        1.8,
        f"{one:.1f} s vs {two:.1f} s",
    )


PRE_BATCH = "5046b4b"  # main just before issue 18 (native stepping, WalkerBatch)
WALL_KEYS = {"wall_s", "seconds_wall", "elapsed_s"}  # wall-clock figures (as snapshot.py)


def fidelity_against_old(variations: int, nthread: int, rounds: int = 3) -> None:
    """``mjwalker fidelity --variations N --json`` here and at PRE_BATCH, timed in turns
    ``rounds`` times (medians): the code before is one thread, which a second job on the
    machine barely slows, the code now is two."""
    root = Path(__file__).resolve().parent.parent
    if not (root / ".git").exists():
        print("fidelity vs the code before issue 18: skipped (not a git checkout)")
        return
    with tempfile.TemporaryDirectory() as folder:
        old = Path(folder) / "pre-batch"
        git = ["git", "-C", str(root)]
        subprocess.run(
            [*git, "worktree", "add", "--detach", str(old), PRE_BATCH],
            check=True,
            capture_output=True,
        )
        try:
            argv = ["fidelity", "--variations", str(variations), "--json", "--out-dir"]
            runs = [  # in turns, so that both meet the same machine load
                (
                    _timed_cli(old, [*argv, f"{folder}/old"]),
                    _timed_cli(root, [*argv, f"{folder}/new", "--threads", str(nthread)]),
                )
                for _ in range(rounds)
            ]
        finally:
            subprocess.run([*git, "worktree", "remove", "--force", str(old)], check=True)
    old_s = statistics.median(old_run[0] for old_run, _ in runs)
    new_s = statistics.median(new_run[0] for _, new_run in runs)
    (_, old_out), (_, new_out) = runs[0]
    before, now = (_without_times(json.loads(out)) for out in (old_out, new_out))
    # The same work: every variation's, sweep's and halved timestep's figures as before (the
    # default body's own figures grew and changed with issue 19's slides and soundness).
    same = all(_kept(before[part], now[part]) for part in ("random", "sweeps", "convergence"))
    report(
        f"fidelity --variations {variations}: now vs before issue 18",
        old_s / new_s,
        1.7,
        f"{new_s:.0f} s on {nthread} threads vs {old_s:.0f} s (medians of {rounds} in turns); the "
        f"variations' figures as before: {same}",
    )


def _kept(before: object, now: object) -> bool:
    """Whether ``now`` holds every figure of ``before`` unchanged (and maybe more)."""
    if isinstance(before, dict):
        return isinstance(now, dict) and all(
            key in now and _kept(value, now[key]) for key, value in before.items()
        )
    if isinstance(before, list):
        return isinstance(now, list) and len(before) == len(now) and all(map(_kept, before, now))
    return before == now


def _timed_cli(checkout: Path, argv: list[str]) -> tuple[float, str]:
    """Wall time and output of ``python -m mjwalker *argv`` run from ``checkout``'s code."""
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    started = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "mjwalker", *argv],
        cwd=checkout,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return time.perf_counter() - started, done.stdout


def _without_times(value):
    if isinstance(value, dict):
        return {k: _without_times(v) for k, v in value.items() if k not in WALL_KEYS}
    if isinstance(value, list):
        return [_without_times(v) for v in value]
    return value


def vector_env(steps: int, repeats: int, n: int = 8) -> None:
    import gymnasium as gym

    actions = np.random.default_rng(2).integers(4, size=(steps, n))
    times = {}
    for mode in ("vector_entry_point", "sync", "async"):
        envs = gym.make_vec("mjwalker/WalkerSim-v0", num_envs=n, vectorization_mode=mode)

        def run(envs=envs) -> None:
            envs.reset(seed=0)
            for row in actions:
                envs.step(row)

        times[mode] = median_time(run, repeats, time.perf_counter)
        envs.close()
    native = times["vector_entry_point"]
    for mode in ("sync", "async"):
        report(
            f"vector env: native vs {mode.capitalize()}VectorEnv",
            times[mode] / native,
            1.5 if mode == "sync" else 1.0,
            f"{n} bodies: {steps * n / native:.0f} vs {steps * n / times[mode]:.0f} steps/s",
        )


# -- solvers ---------------------------------------------------------------------------------------


def lab_policy_iteration(trans, rew, gamma: float, tol: float = 1e-10):
    """The lab's way: lists and an argmax helper, eq. (4) swept until nothing changes."""

    def argmax(f, args):
        mi, m = None, -1e10
        for i in args:
            v = f(i)
            if v > m:
                m, mi = v, i
        return mi

    policy = [None for _ in trans]
    value = [0.0 for _ in trans]
    while True:
        new_policy = [
            argmax(lambda a, s=s, v=value: rew[s][a] + gamma * v[trans[s][a]], range(len(trans[s])))
            for s in range(len(trans))
        ]
        new_value = [
            rew[s][new_policy[s]] + gamma * value[trans[s][new_policy[s]]]
            for s in range(len(trans))
        ]
        done = (
            new_policy == policy
            and max(abs(a - b) for a, b in zip(new_value, value, strict=True)) <= tol
        )
        policy, value = new_policy, new_value
        if done:
            return policy, value


def as_mdptoolbox(trans: np.ndarray, rew: np.ndarray):
    n_states, n_actions = trans.shape
    probabilities = np.zeros((n_actions, n_states, n_states))
    for a in range(n_actions):
        probabilities[a, np.arange(n_states), trans[:, a]] = 1.0
    return probabilities, rew


def solver_comparison(repeats: int) -> None:
    trans, rew, gamma = np.array(table.TRANS), table.REWARDS["walk"], 0.9
    lab_trans, lab_rew = table.TRANS, [list(map(float, row)) for row in rew]
    ours, lab = median_times(
        batch(lambda: solvers.policy_iteration(trans, rew, gamma), 20),
        batch(lambda: lab_policy_iteration(lab_trans, lab_rew, gamma), 20),
        repeats,
    )
    ours, lab = ours / 20, lab / 20
    report(
        "policy iteration vs the lab's way",
        lab / ours,
        None,
        f"{ours * 1e3:.3f} ms vs {lab * 1e3:.3f} ms",
    )
    steps = 10_000
    q_ours = median_time(lambda: solvers.q_learning(table.Environment(0, rew), steps, seed=0), 3)
    try:
        import mdptoolbox.mdp as mdp
    except ImportError:
        print("pymdptoolbox not installed (pip install '.[bench]'): skipping its comparisons")
        return
    probabilities, reward = as_mdptoolbox(trans, rew)

    def theirs() -> object:
        solver = mdp.PolicyIteration(probabilities, reward, gamma)
        solver.run()
        return solver

    ours, pi_theirs = median_times(
        batch(lambda: solvers.policy_iteration(trans, rew, gamma), 20), batch(theirs, 20), repeats
    )
    ours, pi_theirs = ours / 20, pi_theirs / 20
    same = np.allclose(theirs().V, solvers.policy_iteration(trans, rew, gamma).value, atol=1e-6)
    report(
        "policy iteration vs pymdptoolbox",
        pi_theirs / ours,
        5.0,
        f"{ours * 1e3:.3f} ms vs {pi_theirs * 1e3:.3f} ms; same optimal values: {same}",
    )

    def their_q() -> object:
        np.random.seed(0)  # noqa: NPY002 (pymdptoolbox draws from the legacy global generator)
        solver = mdp.QLearning(probabilities, reward, gamma, n_iter=steps)
        solver.run()
        return solver

    q_ours, q_theirs = median_times(
        lambda: solvers.q_learning(table.Environment(0, rew), steps, seed=0), their_q, repeats
    )
    report(
        "Q-learning vs pymdptoolbox",
        q_theirs / q_ours,
        5.0,
        f"{steps} steps: {q_ours * 1e3:.0f} ms vs {q_theirs * 1e3:.0f} ms",
    )
    RESULTS["Q-learning vs pymdptoolbox"]["steps_per_s"] = steps / q_ours


def solver_scaling(repeats: int) -> None:
    rng = np.random.default_rng(0)
    for n_states in (16, 256, 4096):
        trans = rng.integers(n_states, size=(n_states, 4))
        rew = rng.normal(size=(n_states, 4))
        calls = max(1, 4096 // (16 * n_states))
        run = batch(lambda t=trans, r=rew: solvers.policy_iteration(t, r, 0.9), calls)
        elapsed = median_time(run, repeats) / calls
        report(f"policy iteration, {n_states} states", 1.0, None, f"{elapsed * 1e3:.2f} ms")


# -- rendering -------------------------------------------------------------------------------


def rendering(frames: int, repeats: int) -> None:
    lean_walker, default_walker = sim.WalkerSim(1), sim.WalkerSim(1)
    with (
        render.renderer(default_walker.model, 640, 480, lean=False) as default,
        render.renderer(lean_walker.model, 640, 480) as lean,
    ):

        def draw(screen, walker) -> Callable[[], None]:
            def run() -> None:
                for _ in range(frames):
                    screen.update_scene(walker.data, camera="side")
                    screen.render()

            return run

        default_time, lean_time = median_times(
            draw(default, default_walker), draw(lean, lean_walker), repeats, time.perf_counter
        )
    report(
        "rendering: lean vs default",
        default_time / lean_time,
        5.0,
        f"640x480: {frames / lean_time:.0f} vs {frames / default_time:.0f} frames/s",
    )


# -- the Warp engine -------------------------------------------------------------------------------


def warp_engine(sizes: tuple[int, ...], threads: int, device: str | None) -> None:
    """``WarpBatch`` (MuJoCo Warp, on ``device``) against ``WalkerBatch`` (the C engine, on
    ``threads`` threads) on the same machine: one action of every body from rest, the same
    actions on both, for each number of bodies in ``sizes``. Steps/s counts physics steps of all
    bodies; actions/s includes reading and describing every body's transition (Python, one body
    at a time, the same code for both engines). The Warp batch is made (its kernels compiled or
    loaded, its step captured as a graph) before the clock starts."""
    from mjwalker.physics.batch import WalkerBatch
    from mjwalker.warp import WarpBatch

    for bodies in sizes:
        rng = np.random.default_rng(3)
        starts = rng.choice(table.STANDING_STATES, size=bodies)
        actions = rng.integers(4, size=bodies)
        with WarpBatch(bodies, device=device, seed=0) as warp:
            warp.reset(starts)
            started = time.perf_counter()
            warp.go(actions)
            warp_s = time.perf_counter() - started
            physics_s, steps = warp.physics_seconds, warp.physics_steps
            where = str(warp.device)
        with WalkerBatch(bodies, nthread=threads, seed=0) as c:
            c.reset(starts)
            started = time.perf_counter()
            c.go(actions)
            c_s = time.perf_counter() - started
        report(
            f"warp engine: {bodies} bodies vs WalkerBatch",
            c_s / warp_s,
            None,
            f"Warp on {where}: {steps / warp_s:.0f} steps/s, {bodies / warp_s:.1f} actions/s "
            f"({steps / physics_s:.0f} steps/s stepping alone); WalkerBatch on {threads} "
            f"threads: {steps / c_s:.0f} steps/s, {bodies / c_s:.1f} actions/s",
        )
        RESULTS[f"warp engine: {bodies} bodies vs WalkerBatch"].update(
            device=where,
            bodies=bodies,
            warp_steps_per_s=steps / warp_s,
            warp_physics_steps_per_s=steps / physics_s,
            warp_actions_per_s=bodies / warp_s,
            c_steps_per_s=steps / c_s,
            c_actions_per_s=bodies / c_s,
            c_threads=threads,
        )


def main() -> None:
    import mujoco

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny sizes: checks the script runs")
    parser.add_argument("--json", default="bench.json")
    parser.add_argument(
        "--threads",
        type=int,
        default=os.cpu_count() or 1,
        help="threads for fidelity (default: cores)",
    )
    parser.add_argument(
        "--engine",
        choices=["c", "warp"],
        default="c",
        help="c (default): the benchmarks above; warp: WarpBatch against WalkerBatch for 64, "
        "1024 and 8192 bodies (needs mjwalker[gpu])",
    )
    parser.add_argument(
        "--device", default=None, help="--engine warp's Warp device (default: a GPU if any)"
    )
    args = parser.parse_args()
    transitions, repeats, frames = (8, 1, 1) if args.quick else (600, 5, 40)
    started = time.perf_counter()
    print(
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, MuJoCo {mujoco.__version__}"
    )
    if args.engine == "warp":
        warp_engine((4, 16) if args.quick else (64, 1024, 8192), args.threads, args.device)
        RESULTS["wall_s"] = time.perf_counter() - started
        files.write_json(args.json, RESULTS)
        print(f"took {RESULTS['wall_s']:.0f} s; wrote {args.json}")
        return
    sim_loop(transitions, repeats)
    batched_probing(*((1, False) if args.quick else (3 * repeats,)))
    many_bodies(max(2, transitions // 60), repeats, *((8, 20) if args.quick else (64, 1000)))
    fidelity_batch(*((1, 1, 8) if args.quick else (20, 3)))
    vector_env(max(2, transitions // 20), repeats, *((2,) if args.quick else ()))
    if not args.quick:
        fidelity_against_old(100, args.threads)
    solver_comparison(repeats)
    solver_scaling(repeats)
    rendering(frames, repeats)
    RESULTS["wall_s"] = time.perf_counter() - started
    files.write_json(args.json, RESULTS)
    print(f"took {RESULTS['wall_s']:.0f} s; wrote {args.json}")


if __name__ == "__main__":
    main()
