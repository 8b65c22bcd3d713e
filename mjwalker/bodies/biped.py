"""The biped: the project's two-link legs on a torso held level by a planar rail
(``models/walker.xml`` in ``models/scene.xml``), the lab's robot as the lab draws it."""

from __future__ import annotations

from mjwalker.bodies.layout import FallRule, Layout, linked_leg
from mjwalker.lab import table

# m, torso origin (hip) height below which the body is down; standing: 0.49, crouching: 0.36. The
# torso's underside is at its origin, so a torso touching the floor is always below this too.
# rad, the torso's tilt (its up axis from the vertical) past which a free body is down. The
# hexapod's tripod walk tilts it at most 0.005 rad, a crouch on its bent legs under 0.01 rad;
# one leg at a time, a body whose centre of mass leaves its support tips until a raised foot or
# knee catches it, at 0.1 rad or more (docs/physics.md: Beyond the rail). The biped's rail holds
# it level.
FALL = FallRule(height=0.42, tilt=0.1)

BIPED = Layout(
    name="biped",
    scene="scene.xml",
    legs=tuple(linked_leg(name) for name in table.LEG_NAMES),
    groups=((0,), (1,)),
    leg_names=table.LEG_NAMES,
    root="rail",
    camera="side",
    fall=FALL,
)

LAYOUTS = (BIPED,)
