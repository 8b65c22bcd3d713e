"""``mjwalker demo``: the lab in under a minute, from the table to physics, with its films and
pictures.

Policy iteration and Q-learning on the abstract table; the MuJoCo body checked against it and
walking its gait; learning in physics (model identification and Q-learning); the gaits filmed, a
time-lapse of learning; the free hexapod walking the same gait.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
from typing import Any

from mjwalker.app import reports
from mjwalker.bodies.hexapod import HEXAPOD
from mjwalker.core import figures, files
from mjwalker.lab import cartoon, solvers, table
from mjwalker.lab.settings import (
    GAMMA,
    SIM_Q_SETTINGS,
    WALK_START,
    VideoSettings,
)

# The demo's lengths and sizes, chosen to keep it under a minute.
DEMO_SEED = 0
DEMO_CYCLES = 20  # gait cycles the table's gait walks in physics
DEMO_SIM_Q = SIM_Q_SETTINGS  # Q-learning in the sim (step 5)
DEMO_FILM = VideoSettings(seconds=6.4, width=480, height=360)  # 8 actions of the learnt gait
DEMO_LAPSE = replace(SIM_Q_SETTINGS, steps=300)  # the time-lapse's Q-learning
DEMO_LAPSE_FILM = VideoSettings(seconds=4.8, width=400, height=300)  # its closing walk
DEMO_LAPSE_FIRST = 4  # actions the time-lapse shows at 1x before it samples


def _demo_table() -> tuple[Any, Any]:
    """Steps 1 and 2: policy iteration and Q-learning on the table."""
    from mjwalker.app import learning
    from mjwalker.physics import trials

    policy = trials.table_walk_policy()
    gait = solvers.gait_cycle(policy, table.TRANS, 0, table.REWARDS[table.DEFAULT_REWARD])
    print(f"1. Policy iteration on the abstract table (reward 'walk', gamma {GAMMA}):")
    print(reports.gait_report(gait))
    on_table = learning.learn_on_table(seed=DEMO_SEED)
    print(
        f"\n2. Q-learning on the table, {on_table.result.steps} steps, seed {DEMO_SEED} "
        f"({on_table.wall_s:.2f} s): "
        f"gait of {len(on_table.gait.cycle)} steps at {on_table.gait.reward_per_step:.3f} "
        f"reward/step (policy iteration: {on_table.optimal_gait.reward_per_step:.3f})"
    )
    return policy, on_table


def _demo_body(policy: Any) -> None:
    """Steps 3 and 4: the 64 pairs from rest and the table's gait walked in physics."""
    from mjwalker.physics import trials
    from mjwalker.physics.sim import WalkerSim

    walker = WalkerSim()
    rows = trials.check(walker)
    pushes = [row.dx for row in rows if row.move is table.Move.FORWARD_PUSH]
    print(
        f"\n3. The MuJoCo body, every (state, action) from rest: {trials.agreement(rows)}/"
        f"{len(rows)} agree with the table; forward pushes move the torso {min(pushes):.2f} m"
    )
    walked = trials.walk_cycles(walker, policy, DEMO_CYCLES, WALK_START)
    print(
        f"\n4. The policy-iteration gait walked in physics for {walked.steps} actions: "
        + reports.walk_report(walked)
    )


def _demo_learning_in_physics() -> tuple[Any, Any]:
    """Step 5: model identification and Q-learning in the sim."""
    from mjwalker.app import learning

    model = learning.learn_in_sim("model")
    print(
        f"\n5. Learning in physics by model identification ({model.steps} sim transitions, "
        f"{model.wall_s:.2f} s) learns {learning.gait_line(model.gait, model.walked)}; "
        f"{model.speed_ratio:.0%} of the table gait's speed"
    )
    in_sim = learning.learn_in_sim(
        "q", q_settings=DEMO_SIM_Q, seed=DEMO_SEED, reference=model.reference
    )
    print(
        f"   Q-learning in the sim ({in_sim.steps} transitions, seed {DEMO_SEED}, "
        f"{in_sim.wall_s:.1f} s) learns {learning.gait_line(in_sim.gait, in_sim.walked)}; "
        f"{in_sim.speed_ratio:.0%} of the table gait's speed"
    )
    return model, in_sim


def _demo_films(out_dir: Path, table_policy: Any, model: Any) -> tuple[Path, Path, Path]:
    """Steps 6 and 7: the table's gait and the gait learnt in physics filmed, each named, and a
    time-lapse of Q-learning."""
    from mjwalker.clients import render
    from mjwalker.lab import gaits

    film, lapse_film = DEMO_FILM, DEMO_LAPSE_FILM
    video_path, learnt_path = out_dir / "walk.mp4", out_dir / "learnt.mp4"
    table_gait = solvers.gait_cycle(table_policy, table.TRANS, WALK_START)
    print(f"\n6. Filmed offscreen, {film.seconds:g} s each:")
    for policy, gait, path, whose in (
        (table_policy, table_gait, video_path, "the table's gait (policy iteration)"),
        (
            model.policy,
            model.gait,
            learnt_path,
            "the gait learnt in physics (model identification)",
        ),
    ):
        recorded = render.record_walk(
            policy, path, seconds=film.seconds, width=film.width, height=film.height
        )
        print(
            f"   {path.name}: {whose}, {gaits.story(gait)}: {recorded['steps']} actions, "
            f"{recorded['frames']} frames, {recorded['distance']:.2f} m walked"
        )
    lapse_path = out_dir / "learning.mp4"
    lapse = render.record_learning(
        lapse_path,
        q_settings=DEMO_LAPSE,
        seed=DEMO_SEED,
        first=DEMO_LAPSE_FIRST,
        walk_seconds=lapse_film.seconds,
        width=lapse_film.width,
        height=lapse_film.height,
    )
    print(
        f"\n7. A time-lapse of Q-learning in the sim, {lapse['steps']} actions, seed "
        f"{DEMO_SEED}: the first at 1x, then every 2nd, 4th, ... ({lapse['shown']} shown), "
        f"then the learnt gait, {lapse['gait']}, walking: {lapse['frames']} frames"
    )
    return video_path, learnt_path, lapse_path


def _demo_hexapod(out_dir: Path, policy: Any) -> Path:
    """Step 8: beyond the rail, the table's gait walked and filmed on the free hexapod."""
    from mjwalker.clients import render
    from mjwalker.lab.settings import SimSettings
    from mjwalker.physics import trials
    from mjwalker.physics.sim import WalkerSim

    walker = WalkerSim(body="hexapod")
    walked = trials.walk_cycles(walker, policy, DEMO_CYCLES, WALK_START)
    print(
        "\n8. Beyond the rail: the free hexapod, its tripods the table's two legs, walks the "
        f"policy-iteration gait for {walked.steps} actions: "
        + reports.walk_report(walked)
        + reports.free_body_line(walker, walked)
    )
    film, path = DEMO_FILM, out_dir / "hexapod.mp4"
    render.record_walk(
        policy,
        path,
        seconds=film.seconds,
        width=film.width,
        height=film.height,
        camera=HEXAPOD.camera,
        settings=SimSettings(body="hexapod"),
    )
    return path


def _demo_pictures(out_dir: Path, policy: Any, on_table: Any) -> tuple[Path, Path, Path]:
    """The gait's cartoon strip, the policy grid and Q-learning's curve and Q table."""
    rew = table.REWARDS[table.DEFAULT_REWARD]
    mdp = solvers.MDP.checked(table.TRANS, rew, GAMMA)
    gait = mdp.gait(policy, 0)
    strip = cartoon.save_strip(gait.cycle + gait.cycle[:1], out_dir / "gait.png", gait.actions)
    value = mdp.evaluate(policy)
    title = f"policy iteration, reward walk, gamma {GAMMA}"
    grid = figures.save(
        reports.policy_grid(policy, value, 0, rew, title), out_dir / "policy_grid.png"
    )
    learnt = on_table.result
    curve = reports.learning_plot(
        learnt.Q,
        learnt,
        f"Q-learning on the table, reward walk, {learnt.steps} steps, seed {DEMO_SEED}",
        optimal_rate=on_table.optimal_gait.reward_per_step,
    )
    return strip, grid, figures.save(curve, out_dir / "learning.png")


def cmd_demo(args: argparse.Namespace) -> int:
    out_dir = files.make_folder(args.out_dir)
    files.check_output(out_dir / "policy.json")
    policy, on_table = _demo_table()
    _demo_body(policy)
    learnt = on_table.result
    policy_path = out_dir / "policy.json"
    files.write_policy(
        policy_path, learnt.policy, learnt.Q, **on_table.record(), reward=table.DEFAULT_REWARD
    )
    model, in_sim = _demo_learning_in_physics()
    sim_policy_path = out_dir / "sim_policy.json"
    files.write_policy(sim_policy_path, in_sim.policy, in_sim.Q, **in_sim.record())
    video_path, learnt_path, lapse_path = _demo_films(out_dir, policy, model)
    strip_path, grid_path, learning_path = _demo_pictures(out_dir, policy, on_table)
    hexapod_path = _demo_hexapod(out_dir, policy)
    print(f"\nwrote {policy_path} (learned policy and Q table)")
    print(f"wrote {strip_path} (cartoon strip of the gait)")
    print(f"wrote {grid_path} (the 16 states with the policy's actions and values, gait marked)")
    print(f"wrote {learning_path} (Q-learning's learning curve and Q table)")
    print(f"wrote {sim_policy_path} (policy and Q table learnt in the sim)")
    print(f"wrote {video_path} (video of the table's gait walking in MuJoCo)")
    print(f"wrote {learnt_path} (video of the gait learnt in physics walking in MuJoCo)")
    print(f"wrote {lapse_path} (time-lapse of Q-learning in MuJoCo, as view --learn shows it)")
    print(f"wrote {hexapod_path} (video of the hexapod walking the table's gait, in 3D)")
    return 0
