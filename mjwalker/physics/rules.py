"""The rules that read the measurements: the fall (an action that takes the body from standing
to down, :func:`fall_edge`; when a body is down is its :class:`~mjwalker.bodies.layout.FallRule`)
and the reward, term by term (:func:`reward_terms`).

The reward of an action is the torso's forward displacement minus ``fall_penalty`` on a fall,
and, where their weights are set, minus its positive actuator work and its time in the air.
"""

from __future__ import annotations

from dataclasses import dataclass

from mjwalker.lab.settings import SimSettings
from mjwalker.physics.measure import ActionPhysics


def fall_edge(was_down: bool, down: bool) -> bool:
    """The fall rule: an action falls when it takes the body from standing to down."""
    return down and not was_down


def fall_term(fell: bool, fall_penalty: float) -> float:
    """The reward's fall term: ``-fall_penalty`` on a fall, else 0."""
    return -fall_penalty if fell else 0.0


def reward(dx: float, fell: bool, fall_penalty: float) -> float:
    """The mission's reward of an action: forward torso displacement ``dx`` (m) plus its fall
    term; :func:`reward_terms` with the default weights."""
    return dx + fall_term(fell, fall_penalty)


@dataclass(frozen=True)
class RewardTerms:
    """An action's reward, term by term (Gymnasium's ``info["reward_*"]``); ``total`` is their
    sum."""

    forward: float  # forward_reward_weight x dx
    fall: float  # -fall_penalty on a fall
    energy: float  # -energy_cost_weight x the action's positive actuator work (J)
    flight: float  # -flight_cost_weight x the fraction of the action spent in the air

    @property
    def total(self) -> float:
        # In this order, the default weights (1, 0, 0) give reward() bit for bit.
        return self.forward + self.fall + self.energy + self.flight


def reward_terms(
    dx: float, fell: bool, physics: ActionPhysics, settings: SimSettings
) -> RewardTerms:
    """The reward of an action from its displacement, its fall and its physics figures, weighted
    by ``settings`` (``forward_reward_weight``, ``fall_penalty``, ``energy_cost_weight``,
    ``flight_cost_weight``)."""
    return RewardTerms(
        forward=settings.forward_reward_weight * dx,
        fall=fall_term(fell, settings.fall_penalty),
        energy=-settings.energy_cost_weight * physics.energy,
        flight=-settings.flight_cost_weight * physics.flight,
    )
