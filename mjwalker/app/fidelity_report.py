"""``mjwalker fidelity``'s report: the figures of :mod:`mjwalker.physics.fidelity` and
:mod:`mjwalker.physics.variations` as lines of text, and the fidelity map as a PNG."""

from __future__ import annotations

from pathlib import Path

from mjwalker.core import figures
from mjwalker.lab.gaits import transport_text
from mjwalker.physics.fidelity import FLIGHT_LIMIT, PAIRS, PEAK_LIMIT, Fidelity
from mjwalker.physics.variations import agrees

MM = 1000.0  # mm per m


def summary_lines(report: Fidelity) -> list[str]:
    """The figures as a human report."""
    return [
        *_trial_lines(report),
        *_free_body_lines(report),
        *_move_lines(report),
        *_gait_lines(report),
        *_variation_lines(report),
    ]


def _trial_lines(report: Fidelity) -> list[str]:
    """The stroke, the check and the walk: agreement, flight, slip, peaks, depth and margins."""
    check, walk = report.check, report.walk
    return [
        f"kinematic stroke of a push (from the model): {report.stroke:.4f} m; the walk's "
        f"geometric speed limit {report.geometric_speed:.4f} m/s",
        f"check from rest: {check.agree}/{check.steps} agree, falls "
        f"{'exactly the table' if check.falls_as_table else 'NOT the table'}'s "
        f"{check.falls}, a push moves {check.pushes.stroke_ratio_mean:.3f} x the stroke",
        *_account_lines(report),
        f"walk: {walk.agree}/{walk.steps} agree, {walk.falls} falls, "
        f"{walk.speed:.4f} m/s, {walk.distance / walk.pushes.count / report.stroke:.3f} x the "
        f"stroke per push ({walk.pushes.stroke_ratio_mean:.3f} x during the pushes)",
        f"  flight: {walk.flight_steps} of {walk.physics_steps} physics steps with no foot down",
        f"  stance foot slip per push: {walk.pushes.slip_max * MM:.2f} mm slid, "
        f"{walk.pushes.slip_net_max * MM:.2f} mm net",
        f"  peak push acceleration {walk.pushes.peak_acceleration:.2f} m/s^2 = "
        f"{walk.pushes.friction_use:.2f} of friction x g",
        f"  deepest foot penetration: {max(check.penetration_max, walk.penetration_max) * MM:.2f}"
        " mm (check and walk)",
        f"margins: the walk's lowest torso is {report.walk_margin * MM:.0f} mm above the fall "
        f"line ({report.fall_height} m), the crouch rests {report.crouch_margin * MM:.0f} mm below",
    ]


def _account_lines(report: Fidelity) -> list[str]:
    """The check's push from rest that its legs' readings explain least."""
    if not report.push_accounts:
        return []
    push = max(report.push_accounts, key=lambda account: abs(account.residual))
    return [
        f"  its worst accounted ({push.state}, {push.action}): {push.dx * MM:.1f} mm = the legs' "
        f"measured travel {push.travel * MM:.1f} mm ({push.travel / report.stroke:.3f} x the "
        f"stroke) {push.slip * MM:+.1f} mm of foot slip {push.residual * MM:+.1f} mm unexplained "
        f"(tilt {push.tilt:.4f} rad)"
    ]


def _free_body_lines(report: Fidelity) -> list[str]:
    """The free body's tilt, drift and turn on its walk (nothing for the biped on its rail)."""
    check, walk = report.check, report.walk
    if not (walk.tilt_max or check.tilt_max):
        return []
    return [
        f"free body: the walk tilts at most {walk.tilt_max:.3f} rad (the check "
        f"{check.tilt_max:.3f}), drifts {walk.sideways * MM:+.1f} mm sideways "
        f"({abs(walk.sideways) / walk.distance:.2%} of the distance) and turns "
        f"{walk.yaw:+.4f} rad ({abs(walk.yaw) / walk.distance * 10:.4f} rad per 10 m)"
    ]


def _move_lines(report: Fidelity) -> list[str]:
    """Every move from rest at its worst, and whether it is sound."""
    lines = [
        f"every move from rest, at its worst (sound: at most {FLIGHT_LIMIT:.0%} in the air, "
        f"peaks of at most {PEAK_LIMIT:g} x friction x g; falls and the crouch excepted):"
    ]
    for move in report.check.moves:
        verdict = {True: "sound", False: "NOT SOUND", None: "excepted"}[move.sound]
        lines.append(
            f"  {move.move:<13} {move.pairs:>2} pairs: {move.flight_max:6.1%} in the air, peak "
            f"{move.peak_accel_max:5.1f} m/s^2, slip {move.slip_max * MM:5.1f} mm, "
            f"{move.energy_mean:4.1f} J, dx {move.dx_min:+.3f} .. {move.dx_max:+.3f} m: {verdict}"
        )
    return lines


def _gait_lines(report: Fidelity) -> list[str]:
    """Each known gait walked: its speed, cost, flight, peaks, falls and soundness."""
    return [
        f"gait {gait.gait}: {gait.speed:.4f} m/s, "
        f"{transport_text(gait.cost_of_transport)}, {gait.flight:.1%} in the air, peak "
        f"{gait.peak_accel:.1f} m/s^2, {gait.falls} falls: "
        f"{'sound' if gait.sound else 'NOT SOUND'}"
        for gait in report.gaits
    ]


def _variation_lines(report: Fidelity) -> list[str]:
    """The timestep convergence, the one-setting sweeps and the random variations."""
    lines = [
        f"timestep {run['timestep'] * MM:.3g} ms: {run['speed']:.4f} m/s, "
        f"{run['distance_per_push']:.4f} m per push, check {run['check_agree']}/{PAIRS}, "
        f"walk {run['walk_agree']}/{run['walk_steps']}"
        for run in report.convergence
    ]
    for name, runs in report.sweeps.items():
        cells = ", ".join(
            f"{run['value']:g}: {run['speed']:.3f}"
            + ("" if agrees(run) else " (disagrees)")
            + (f" ({run['falls']} falls)" if run["falls"] else "")
            for run in runs
        )
        lines.append(f"sweep {name}: {cells}")
    if report.random:
        r = report.random
        lines.append(
            f"random variations: {r['passing']}/{r['count']} agree {PAIRS}/{PAIRS} and walk "
            f"without a fall; speed {r['speed_min']:.4f} .. {r['speed_max']:.4f} m/s "
            f"(median {r['speed_median']:.4f})"
        )
    return lines


def plot_map(report: Fidelity, path: str | Path) -> Path:
    """The fidelity map: walk speed and agreement against each varied setting, as a PNG."""
    names = list(report.sweeps)
    columns = 3
    rows = -(-len(names) // columns)
    fig = figures.figure(4.0 * columns, 3.2 * rows)
    axes = fig.subplots(rows, columns, squeeze=False).ravel()
    for ax in axes[len(names) :]:
        ax.axis("off")
    for ax, name in zip(axes, names, strict=False):
        runs = report.sweeps[name]
        values = [run["value"] for run in runs]
        ax.plot(values, [run["speed"] for run in runs], "o-", color="#1f77b4")
        ax.axhline(report.geometric_speed, color="0.5", linestyle=":", linewidth=1)
        ax.set(xlabel=name, ylim=(0, 1.3 * report.geometric_speed))
        ax.set_ylabel("walk speed (m/s)", color="#1f77b4")
        agreement = ax.twinx()
        agreement.plot(
            values,
            [
                (run["check_agree"] + run["walk_agree"]) / (PAIRS + run["walk_steps"])
                for run in runs
            ],
            "s--",
            color="#d62728",
        )
        agreement.set(ylim=(0, 1.05))
        agreement.set_ylabel("agreement with the table", color="#d62728")
        for run, value in zip(runs, values, strict=True):
            if run["falls"]:
                ax.annotate("falls", (value, run["speed"]), fontsize=7, color="#d62728")
    fig.suptitle("mjwalker fidelity: the walk gait as each physics setting varies", fontsize=10)
    fig.tight_layout()
    return figures.write_png(fig, path)
