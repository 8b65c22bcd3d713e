"""Learning experiments: learning curves, the epsilon question, the simplest reward matrix, and
what each reward weight learns in physics.

Writes PNG plots, CSV tables and a Markdown summary into --out (default: experiments-out/).
Every gait is measured by walking it continuously in the sim, never by adding up probes.

    python scripts/experiments.py                 # the full study (its specs: 161 runs)
    python scripts/experiments.py --quick         # tiny settings, for a smoke test
    python scripts/experiments.py --dask local:2  # the specs' runs on a Dask cluster

The grid studies are the specs in specs/ (epsilon.toml, energy.toml, flight.toml), run as
``mjwalker sweep`` runs them into SQLite databases in --out: a kill loses only the runs in flight,
running again goes on from there, and --dask runs them on a cluster. This script runs and tables
them; it computes itself only what a grid of independent runs cannot express: the learning curves
(every transition's reward), the table's side of the epsilon question (seconds), and the reward
searches, each of whose tries depends on the last. The learning curves' seeds in the sim run
together, as the bodies of one WalkerBatch on --threads threads (default: the machine's cores); each
is the run it would be alone, so the figures do not depend on it.
"""

from __future__ import annotations

import argparse
import collections
import csv
import dataclasses
import functools
import itertools
import math
import os
import time
from pathlib import Path

import numpy as np

from mjwalker.app import sweep, sweeping
from mjwalker.core import files
from mjwalker.lab import solvers, table
from mjwalker.lab.settings import EVALUATION_STEPS, SIM_Q_SETTINGS, SimSettings
from mjwalker.physics import fidelity, trials
from mjwalker.physics.batch import WalkerBatch
from mjwalker.physics.sim import WalkerSim


def walk_speed(policy, cache: trials.GaitCache | None = None) -> tuple[float, int]:
    """Speed (m/s) and falls of ``policy`` walked continuously (``trials.measure_gait``), looked
    up in ``cache`` when given."""
    walked = cache.measure(policy) if cache is not None else trials.measure_gait(policy)
    return walked.speed, walked.falls


def write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    with files.open_output(path) as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)


def save_figure(fig, path: Path) -> None:
    with files.output_path(path) as temporary:
        fig.savefig(temporary, format="png", dpi=110)


def sim_runs(seeds: int, steps: int, nthread: int) -> list[solvers.QLearningResult]:
    """Q-learning in the sim for seeds ``0 .. seeds - 1``, each run a body of one WalkerBatch
    (``solvers.q_learning_each``): run ``s`` is ``q_learning(WalkerSim(seed=s), seed=s)``."""
    with WalkerBatch(seeds, nthread=nthread, seeds=range(seeds)) as bodies:
        options = SIM_Q_SETTINGS.options()
        return solvers.q_learning_each(bodies, steps, seeds=range(seeds), **options)


def learning_curves(
    out: Path, seeds: int, table_steps: int, sim_steps: int, reference: float, nthread: int
) -> list[str]:
    """Reward per step (moving average) against transitions, table and sim, several seeds."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 3.6))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    rows, lines = [], []
    for ax, env_name, steps in ((axes[0], "table", table_steps), (axes[1], "sim", sim_steps)):
        window = max(10, steps // 30)
        finals = []
        results = (
            [solvers.q_learning(table.Environment(0, "walk"), steps, seed=s) for s in range(seeds)]
            if env_name == "table"
            else sim_runs(seeds, steps, nthread)
        )
        for seed, result in enumerate(results):
            curve = result.reward_rate(window)
            ax.plot(np.arange(1, steps + 1), curve, linewidth=1, alpha=0.7, label=f"seed {seed}")
            finals.append(curve[-1])
            rows.extend(
                [env_name, seed, t + 1, float(curve[t])] for t in range(window - 1, steps, window)
            )
        best = 0.25 if env_name == "table" else reference * SimSettings().action_time
        ax.axhline(best, color="0.3", linestyle="--", linewidth=1, label="walk gait, greedy")
        unit = "reward" if env_name == "table" else "m"
        ax.set(
            title=f"Q-learning on the {env_name}",
            xlabel="transitions",
            ylabel=f"{unit} per step ({window}-step mean)",
        )
        ax.legend(fontsize=6)
        lines.append(
            f"- {env_name}: {seeds} seeds, {steps} transitions; final reward per step "
            f"{np.min(finals):.3f} to {np.max(finals):.3f}"
        )
    fig.tight_layout()
    save_figure(fig, out / "learning_curves.png")
    write_csv(out / "learning_curves.csv", ["env", "seed", "transitions", "reward_per_step"], rows)
    return ["## Learning curves", "", "![learning curves](learning_curves.png)", "", *lines, ""]


def epsilon_study(
    out: Path, seeds: int, table_steps: int, sim_rows: list[dict], sim_steps: int
) -> list[str]:
    """How often Q-learning finds the optimal gait, by epsilon (the lab's question): on the table
    here, in the sim from specs/epsilon.toml's rows."""
    rows = []
    for epsilon in (0.0, 0.05, 0.1, 0.3):
        table_hits = 0
        for seed in range(seeds):
            result = solvers.q_learning(
                table.Environment(0, "walk"), table_steps, epsilon=epsilon, seed=seed
            )
            gait = solvers.gait_cycle(result.policy, table.TRANS, 0, table.REWARDS["walk"])
            table_hits += abs(gait.reward_per_step - 0.25) < 1e-9
        sim = [[r for r in sim_rows if r["epsilon"] == epsilon and r["q0"] == q0] for q0 in (0, 1)]
        hits = [sum(walks_as_well(r) for r in runs) for runs in sim]
        rows.append([epsilon, table_hits, seeds, *hits, len(sim[0])])
    write_csv(
        out / "epsilon.csv",
        ["epsilon", "table_optimal", "table_runs", "sim_walks_q0_0", "sim_walks_q0_1", "sim_runs"],
        rows,
    )
    lines = [
        "## Epsilon: what happens without exploration?",
        "",
        f"Table: runs that find the optimal gait from state 0 in {table_steps} steps. Sim: "
        f"runs whose gait walks at least 90% as fast as the table gait, with no falls, after "
        f"{sim_steps} transitions at a constant epsilon, from Q = 0 and from optimistic "
        "Q = 1.",
        "",
        "| epsilon | table | sim, q0 = 0 | sim, q0 = 1 |",
        "| --- | --- | --- | --- |",
    ]
    lines += [f"| {e} | {t}/{n} | {a}/{m} | {b}/{m} |" for e, t, n, a, b, m in rows]
    return [*lines, ""]


def walks_as_well(row: dict) -> bool:
    """A sweep row's learnt gait walks at least 90% of the table gait's speed, without a fall."""
    return row["speed_ratio"] >= 0.9 and row["falls"] == 0


def describe_rewards(pairs, signs) -> str:
    signed = zip(pairs, signs, strict=True)
    return " ".join(f"{'+' if sign > 0 else '-'}({s},{a})" for (s, a), sign in signed)


def reward_table(rows: list[list]) -> list[str]:
    """Markdown lines of (entries, rewards, speed, ratio) rows."""
    header = [
        "| entries | rewards (state, action) | speed m/s | ratio |",
        "| --- | --- | --- | --- |",
    ]
    return header + [f"| {' | '.join(map(str, row))} |" for row in rows]


def simplest_rewards(
    out: Path,
    max_entries: int,
    reference: float,
    max_matrices: int | None = None,
    walk_steps: int = EVALUATION_STEPS,
) -> list[str]:
    """The reward matrices with fewest non-zero entries (each +1 or -1) whose policy-iteration
    gait walks in the sim at least 90% as fast as the table's walk gait; at most
    ``max_matrices`` of them tried (all when None: --quick tries a few)."""
    cache = trials.GaitCache(steps=walk_steps)
    found, tried = [], 0
    for k in range(1, max_entries + 1):
        for pairs in itertools.combinations(
            itertools.product(range(table.N_STATES), range(table.N_ACTIONS)), k
        ):
            for signs in itertools.product((1.0, -1.0), repeat=k):
                if max(signs) < 0:
                    continue  # with no positive entry, standing still is optimal
                if max_matrices is not None and tried >= max_matrices:
                    break
                rew = np.zeros((table.N_STATES, table.N_ACTIONS))
                for (s, a), sign in zip(pairs, signs, strict=True):
                    rew[s, a] = sign
                tried += 1
                policy = solvers.policy_iteration(table.TRANS, rew, 0.9).policy
                speed, falls = walk_speed(policy, cache)
                if speed >= 0.9 * reference and falls == 0:
                    found.append((k, pairs, signs, speed))
        if found:
            break
    rows = [
        [k, describe_rewards(p, sg), f"{v:.3f}", f"{v / reference:.2f}"] for k, p, sg, v in found
    ]
    write_csv(out / "simplest_rewards.csv", ["entries", "rewards", "speed", "ratio"], rows)
    lines = [
        "## The simplest reward matrix that walks",
        "",
        f"{tried} matrices with up to {max_entries} non-zero entries (+1/-1) tried; "
        f"{len(cache)} distinct gaits walked in the sim. Reference: the table's walk gait, "
        f"{reference:.3f} m/s.",
        "",
    ]
    if not found:
        return [*lines, "None walks at 90% with so few entries.", ""]
    lines += [f"{len(found)} matrices with {found[0][0]} entries walk at 90% or better, e.g.:", ""]
    return [*lines, *reward_table(rows[:10]), ""]


def pruned_rewards(
    out: Path, orders: int, reference: float, walk_steps: int = EVALUATION_STEPS
) -> list[str]:
    """A local search from the "walk" preset: drop its non-zero entries one at a time, in random
    orders, keeping each drop whose policy-iteration gait still walks at 90% with no falls."""
    cache = trials.GaitCache(steps=walk_steps)
    rng = np.random.default_rng(0)
    base = np.array(table.REWARDS["walk"])

    def walks(rew: np.ndarray) -> float | None:
        speed, falls = walk_speed(solvers.policy_iteration(table.TRANS, rew, 0.9).policy, cache)
        return speed if speed >= 0.9 * reference and falls == 0 else None

    found: dict[tuple, float] = {}
    for _ in range(orders):
        rew = base.copy()
        for s, a in rng.permutation(np.argwhere(base != 0)):
            trial = rew.copy()
            trial[s, a] = 0.0
            if walks(trial) is not None:
                rew = trial
        entries = tuple((int(s), int(a), float(rew[s, a])) for s, a in np.argwhere(rew != 0))
        found[entries] = walks(rew)
    ranked = sorted(found.items(), key=lambda item: (len(item[0]), -item[1]))
    rows = [
        [
            len(e),
            describe_rewards([(s, a) for s, a, _ in e], [g for *_, g in e]),
            f"{v:.3f}",
            f"{v / reference:.2f}",
        ]
        for e, v in ranked
    ]
    write_csv(out / "pruned_rewards.csv", ["entries", "rewards", "speed", "ratio"], rows)
    lines = [
        "### Pruning the walk preset",
        "",
        f"From the {int(np.count_nonzero(base))} non-zero entries of `walk`, {orders} random "
        f"orders of dropping entries end in {len(found)} locally minimal matrices "
        f"({len(cache)} distinct gaits walked):",
        "",
    ]
    return [*lines, *reward_table(rows[:8]), ""]


def faster_gait_search(
    out: Path, reference: float, max_tries: int | None = None, walk_steps: int = EVALUATION_STEPS
) -> list[str]:
    """Hill-climbing on walked speed (the moonshot): starting from the table's walk gait, change
    one visited state's action at a time and keep any change that walks faster with no falls;
    at most ``max_tries`` changes tried (no limit when None: --quick tries a few)."""
    cache = trials.GaitCache(steps=walk_steps)
    policy = trials.table_walk_policy().copy()
    speed, tried, improved = walk_speed(policy, cache)[0], 0, True
    while improved:
        improved = False
        gait = solvers.gait_cycle(policy, table.TRANS, 1)
        for state in sorted(set(gait.prefix + gait.cycle)):
            for action in range(table.N_ACTIONS):
                if action == policy[state]:
                    continue
                if max_tries is not None and tried >= max_tries:
                    improved = False
                    break
                trial = policy.copy()
                trial[state] = action
                tried += 1
                trial_speed, falls = walk_speed(trial, cache)
                if falls == 0 and trial_speed > speed + 1e-4:
                    policy, speed, improved = trial, trial_speed, True
    gait = solvers.gait_cycle(policy, table.TRANS, 1)
    files.write_policy(out / "fastest_policy.json", policy, speed=speed)
    return [
        "## Faster than the table's gait?",
        "",
        f"Hill-climbing on walked speed from the walk gait tried {tried} one-state changes; "
        f"the best gait found walks {speed:.3f} m/s ({speed / reference:.2f}x): "
        f"`{' -> '.join(map(str, gait.cycle))}`.",
        "",
    ]


@functools.cache
def default_body() -> WalkerSim:
    """The body whose floor soundness is judged on (friction x g)."""
    return WalkerSim()


def is_sound(row: dict) -> bool:
    """A sweep row's learnt gait meets the soundness targets and never fell."""
    sound = fidelity.sound(row["flight_fraction"], row["peak"], default_body())
    return sound and row["falls"] == 0


def sweep_table(rows: list[dict], reference: trials.WalkReport) -> list[str]:
    """A Markdown table: per weight, model identification's gait and the Q-learning seeds'."""
    lines = [
        "| weight | model identification | Q-learning seeds: gaits | sound, no fall, >= 0.9x the"
        " walk's speed, <= 1.05x its cost of transport | median speed (m/s) | median cost of"
        " transport |",
        "|---|---|---|---|---|---|",
    ]
    for weight in sorted({row["energy_cost_weight"] for row in rows}):
        at = [row for row in rows if row["energy_cost_weight"] == weight]
        model = next(row for row in at if row["learner"] == "model")
        seeds = [row for row in at if row["learner"] == "q"]
        names = collections.Counter(row["gait"].split(":")[0] for row in seeds)
        good = sum(
            is_sound(row)
            and row["speed"] >= 0.9 * reference.speed
            and cost(row) <= 1.05 * reference.cost_of_transport
            for row in seeds
        )
        lines.append(
            f"| {weight:g} | {model['gait'].split(':')[0]} ({model['speed']:.3f} m/s, "
            f"{cost(model):.2f}) | "
            + ", ".join(f"{n} x{c}" for n, c in names.most_common())
            + f" | {good}/{len(seeds)} | {np.median([r['speed'] for r in seeds]):.3f} | "
            f"{np.median([cost(r) for r in seeds]):.2f} |"
        )
    return lines


def cost(row: dict) -> float:
    """A sweep row's cost of transport: JSON's None for a gait that goes nowhere is infinite."""
    value = row["cost_of_transport"]
    return math.inf if value is None else value


def plot_sweep(rows: list[dict], reference: trials.WalkReport, term: str, path: Path) -> None:
    """Speed and cost of transport of the learnt gaits against the weight."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 3.6))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    weights = sorted({row[term] for row in rows})
    position = {w: i for i, w in enumerate(weights)}  # the weights on an even axis
    for ax, value, label, best in (
        (axes[0], lambda row: row["speed"], "speed of the learnt gait (m/s)", reference.speed),
        (axes[1], cost, "cost of transport E / (m g d)", reference.cost_of_transport),
    ):
        for learner, marker, colour in (("q", "o", "#1f77b4"), ("model", "s", "#d62728")):
            chosen = [row for row in rows if row["learner"] == learner and np.isfinite(value(row))]
            jitter = 0.12 if learner == "q" else 0.0
            ax.scatter(
                [position[r[term]] + jitter for r in chosen],
                [value(r) for r in chosen],
                marker=marker,
                color=colour,
                alpha=0.6,
                label="Q-learning seeds" if learner == "q" else "model identification",
            )
        for weight in sorted({r[term] for r in rows if not np.isfinite(value(r))}):
            ax.annotate("no distance:\ninfinite", (position[weight], best), fontsize=7, ha="center")
        ax.axhline(best, color="0.3", linestyle="--", linewidth=1, label="the table's walk")
        ax.set_xticks(range(len(weights)), [f"{w:g}" for w in weights])
        ax.set(xlabel=f"{term} (reward per J)" if term.startswith("energy") else term, ylabel=label)
    axes[0].legend(fontsize=8)
    fig.suptitle("mjwalker: what learners find in physics as the reward charges for energy")
    fig.tight_layout()
    save_figure(fig, path)


def reward_weights(
    out: Path, energy: list[dict], flight: list[dict], walk_steps: int = EVALUATION_STEPS
) -> list[str]:
    """How simple can the reward be, asked in physics: specs/energy.toml's rows (the energy
    weight swept for model identification and Q-learning) and specs/flight.toml's (the flight
    weight, with the plain sweep slide, whose hops it can see)."""
    reference = trials.table_walk(steps=walk_steps)
    tagged = [{**row, "sound": is_sound(row)} for row in energy + flight]
    with files.open_output(out / "reward_weights.csv") as handle:
        handle.write(sweeping.to_csv(tagged))
    plot_sweep(energy, reference, "energy_cost_weight", out / "energy_weight.png")
    models = sorted(
        (row for row in flight if row["learner"] == "model"), key=lambda r: r["flight_cost_weight"]
    )
    return [
        "## How simple can the reward be, asked in physics",
        "",
        f"The table's walk in the sim: {reference.speed:.3f} m/s, cost of transport "
        f"{reference.cost_of_transport:.2f}. Each learnt gait is walked {walk_steps}"
        " actions; sound means at most 1% of the time in the air and torso peaks of at most "
        "1.5 x friction x g.",
        "",
        "`energy_cost_weight` (skimmed slides, the default):",
        "",
        *sweep_table(energy, reference),
        "",
        "`flight_cost_weight` with the plain sweep slide (it hops), model identification:",
        "",
        "| weight | gait | speed (m/s) | in the air | peak (m/s^2) |",
        "|---|---|---|---|---|",
        *(
            f"| {r['flight_cost_weight']:g} | {r['gait']} | {r['speed']:.3f} | "
            f"{r['flight_fraction']:.1%} | {r['peak']:.1f} |"
            for r in models
        ),
        "",
        "![speed and cost of transport against the energy weight](energy_weight.png)",
        "",
    ]


SPECS = Path(__file__).resolve().parent.parent / "specs"


def swept(name: str, out: Path, quick: dict | None, dask: str | None, threads: int) -> list[dict]:
    """specs/NAME.toml run into out/NAME.db, skipping the runs already there (``quick``: its runs
    :func:`shortened` by it, into out/NAME-quick.db); the database's rows."""
    spec = sweep.load_spec(SPECS / f"{name}.toml")
    if quick is not None:
        spec = dataclasses.replace(spec, runs=tuple(shortened(spec.runs, quick)))
    db = out / f"{name}{'' if quick is None else '-quick'}.db"
    sweeping.run(spec, db, dask, threads)
    return sweeping.flat_rows(db)


QUICK_STEPS, QUICK_WALK = 20, 8


def shortened(runs, match: dict):
    """The runs whose every setting named in ``match`` has one of its values (None: the run does
    not set it), Q-learning's cut to QUICK_STEPS transitions and every walk to QUICK_WALK
    actions."""
    for run in runs:
        if all(run.get(key) in values for key, values in match.items()):
            steps = {"steps": QUICK_STEPS} if run["learner"] == "q" else {}
            yield {**run, **steps, "walk_steps": QUICK_WALK}


QUICK = {  # the specs' runs --quick keeps: a value of each listed setting
    "epsilon": {"epsilon": (0.1,), "seed": (0,)},
    "energy": {"energy_cost_weight": (0.01,), "seed": (None, 0)},
    "flight": {"flight_cost_weight": (1.0,), "learner": ("model",)},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="experiments-out", help="output folder")
    parser.add_argument("--quick", action="store_true", help="tiny settings (a smoke test)")
    parser.add_argument(
        "--threads", type=int, default=os.cpu_count() or 1, help="threads stepping the bodies"
    )
    parser.add_argument(
        "--dask", metavar="tcp://HOST:PORT | local:N", help="run the specs' runs on Dask"
    )
    args = parser.parse_args()
    if args.threads < 1:
        parser.error(f"--threads must be at least 1, got {args.threads}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    if args.quick:
        sizes = dict(seeds=2, table_steps=500, sim_steps=QUICK_STEPS, max_entries=1, orders=1)
        sizes.update(max_matrices=2, climb_tries=2, walk_steps=QUICK_WALK)
    else:
        sizes = dict(seeds=20, table_steps=10_000, sim_steps=3000, max_entries=2, orders=30)
        sizes.update(max_matrices=None, climb_tries=None, walk_steps=EVALUATION_STEPS)
    walk_steps = sizes["walk_steps"]

    def spec_rows(name: str) -> list[dict]:
        quick = QUICK[name] if args.quick else None
        return swept(name, out, quick, args.dask, args.threads)

    reference = trials.table_walk(steps=walk_steps).speed
    summary = ["# mjwalker experiments", ""]
    summary += learning_curves(
        out,
        min(sizes["seeds"], 5),
        sizes["table_steps"],
        sizes["sim_steps"],
        reference,
        args.threads,
    )
    summary += epsilon_study(
        out, sizes["seeds"], sizes["table_steps"], spec_rows("epsilon"), sizes["sim_steps"]
    )
    summary += simplest_rewards(
        out, sizes["max_entries"], reference, sizes["max_matrices"], walk_steps
    )
    summary += pruned_rewards(out, sizes["orders"], reference, walk_steps)
    summary += faster_gait_search(out, reference, sizes["climb_tries"], walk_steps)
    summary += reward_weights(out, spec_rows("energy"), spec_rows("flight"), walk_steps)
    summary.append(f"Took {time.perf_counter() - started:.0f} s.")
    with files.open_output(out / "summary.md") as handle:
        handle.write("\n".join(summary) + "\n")
    print(f"wrote {out / 'summary.md'} and its plots and tables")


if __name__ == "__main__":
    main()
