"""The slide designs measured side by side: every move from rest, and what learners then find.

A slide is a down leg sweeping while the other leg is down too (mjwalker.lab.table.Move.SLIDE).
For each design of mjwalker.lab.poses.SLIDE_DESIGNS this walks the 64 pairs from rest and prints
each move's worst flight, peak torso acceleration and displacement (mjwalker.physics.fidelity's move
table), then learns by model identification with the mission's reward and with an energy cost,
and walks each learnt gait.

    python scripts/slides.py [--energy-cost-weight 0.01]
"""

from __future__ import annotations

import argparse

from mjwalker.app import learning
from mjwalker.lab import poses, table
from mjwalker.lab.settings import SimSettings
from mjwalker.physics import fidelity, trials
from mjwalker.physics.sim import WalkerSim


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--energy-cost-weight", type=float, default=0.01)
    args = parser.parse_args()
    reference = trials.table_walk()
    print(
        f"the table's walk: {reference.speed:.4f} m/s, cost of transport "
        f"{reference.cost_of_transport:.2f}\n"
    )
    for design in poses.SLIDE_DESIGNS:
        walker = WalkerSim(slide=design)
        moves = {m.move: m for m in fidelity.move_figures(walker, trials.check(walker))}
        slide = moves[table.Move.SLIDE.value]
        print(
            f"slide={design}: slides {slide.flight_max:.1%} in the air at worst, peak "
            f"{slide.peak_accel_max:.1f} m/s^2, dx {slide.dx_min:+.3f} .. {slide.dx_max:+.3f} m, "
            f"{slide.energy_mean:.2f} J; every other standing move sound: "
            f"{all(m.sound is not False for n, m in moves.items() if n != 'slide')}"
        )
        for weight in (0.0, args.energy_cost_weight):
            settings = SimSettings(slide=design, energy_cost_weight=weight)
            learnt = learning.learn_in_sim("model", settings=settings, reference=reference)
            print(f"  model identification, energy_cost_weight {weight:g}: ", end="")
            print(learning.gait_line(learnt.gait, learnt.walked))
        print()


if __name__ == "__main__":
    main()
