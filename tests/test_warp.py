"""The Warp engine (mjwalker.warp.WarpBatch) against the C engine, on Warp's CPU device.

Warp computes in float32, the C engine in float64, so the figures agree within tolerances, not
bit for bit (docs/warp.md: Tolerances). The module stays small, as CI compiles Warp's kernels
for the CPU device on a fresh machine (once a session, then cached: the module took 98 s cold
and 26 s warm on a shared 2-core machine): one
model, two batches of worlds (every check pair from rest, of the default body and of each
variation; and the 160-action walks), made once by module-scoped fixtures.
"""

import numpy as np
import pytest

from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import table
from mjwalker.lab.settings import WALK_START
from mjwalker.physics import trials
from mjwalker.physics.batch import WalkerBatch
from mjwalker.warp import INSTALL, WarpBatch, available

needs_warp = pytest.mark.skipif(not available(), reason=INSTALL)

# m: the largest difference of one action's dx (from rest) between the engines: float32 holds
# them to about 1e-6 m (of dx up to 0.37 m)
DX_TOLERANCE = 1e-5
# m: the 160-action walk's distance (about 8 m)
WALK_TOLERANCE = 1e-4
WALK_ACTIONS = 160
# Physics variations of the default body (as fidelity draws them: lab.settings.VARIATION_RANGES),
# each at the default timestep, so that every world steps in one group.
VARIATIONS = [
    {"friction": 0.7, "torso_mass_scale": 1.25, "kp_scale": 0.8, "slope": 4.0},
    {"friction": 1.4, "leg_mass_scale": 0.75, "kp_scale": 1.2, "slope": -3.0, "joint_noise": 0.02},
]
BODIES = [{}, *VARIATIONS]
PAIRS = [(state, action) for state in range(table.N_STATES) for action in range(table.N_ACTIONS)]


@pytest.fixture(scope="module")
def pairs():
    """Every (state, action) from rest, for the default body and each variation, in one batch
    (64 worlds a body), and the C engine's check of each (WalkerSim's, through a WalkerBatch)."""
    variations = [body for body in BODIES for _ in PAIRS]
    seeds = [i for i, _ in enumerate(BODIES) for _ in PAIRS]
    with WarpBatch(len(variations), device="cpu", seeds=seeds, variations=variations) as warp:
        warp.reset([state for _ in BODIES for state, _ in PAIRS])
        warp.go([action for _ in BODIES for _, action in PAIRS])
        found = warp.last
    with WalkerBatch(len(BODIES), seeds=list(range(len(BODIES))), variations=BODIES) as c:
        checks = c.each(lambda i, walker: trials.check(walker))
    return found, checks


@pytest.fixture(scope="module")
def walks():
    """The table's walk gait, WALK_ACTIONS actions from WALK_START, by each body on both
    engines: the Warp batch's states follow its own readings, as trials.walk's do."""
    policy = trials.table_walk_policy()
    seeds = list(range(len(BODIES)))
    with WarpBatch(len(BODIES), device="cpu", seeds=seeds, variations=BODIES) as warp:
        states = warp.reset(WALK_START)
        x, agree, falls = np.zeros(len(BODIES)), np.zeros(len(BODIES), int), 0
        for _ in range(WALK_ACTIONS):
            states, _ = warp.go(policy[states])
            x += warp.last.dx
            agree += warp.last.next_state == warp.last.expected
            falls += warp.last.fell
    with WalkerBatch(len(BODIES), seeds=seeds, variations=BODIES) as c:
        reports = c.each(lambda i, walker: trials.walk(walker, policy, WALK_ACTIONS, WALK_START))
    return {"distance": x, "agree": agree, "falls": falls, "final": warp.last}, reports


def of_body(found, k: int, name: str) -> np.ndarray:
    return getattr(found, name)[k * len(PAIRS) : (k + 1) * len(PAIRS)]


@needs_warp
def test_every_pair_from_rest_gives_the_c_engines_next_state_and_fall(pairs):
    found, checks = pairs
    rows = checks[0]
    assert of_body(found, 0, "next_state").tolist() == [row.next_state for row in rows]
    assert of_body(found, 0, "fell").tolist() == [row.fell for row in rows]
    assert of_body(found, 0, "expected").tolist() == [row.expected for row in rows]
    dx = np.array([row.dx for row in rows])
    assert np.abs(of_body(found, 0, "dx") - dx).max() < DX_TOLERANCE
    # the action's physics figures, from float32 sensor logs: energy within 0.1 mJ of up to ~1 J
    energy = np.array([row.energy for row in rows])
    assert np.abs(of_body(found, 0, "energy") - energy).max() < 1e-4
    assert np.abs(of_body(found, 0, "reward") - [row.reward for row in rows]).max() < DX_TOLERANCE


@needs_warp
def test_each_variation_gives_its_walkersims_check(pairs):
    found, checks = pairs
    for k in range(1, len(BODIES)):
        rows = checks[k]
        assert of_body(found, k, "next_state").tolist() == [row.next_state for row in rows], k
        assert of_body(found, k, "fell").tolist() == [row.fell for row in rows], k
        dx = np.array([row.dx for row in rows])
        assert np.abs(of_body(found, k, "dx") - dx).max() < DX_TOLERANCE, k


@needs_warp
def test_the_table_walk_covers_the_c_engines_distance(walks):
    found, reports = walks
    for k, walked in enumerate(reports):  # the default body, then each variation
        assert walked.steps == WALK_ACTIONS
        assert abs(found["distance"][k] - walked.distance) < WALK_TOLERANCE, k
        assert found["agree"][k] == walked.agree, k
        assert found["falls"][k] == walked.falls, k
        assert found["final"].next_state[k] == walked.states[-1], k
    assert reports[0].distance > 1.0  # it walked


@needs_warp
def test_bad_arguments_are_one_line():
    with pytest.raises(InvalidArgumentError, match="device 'nowhere'"):
        WarpBatch(1, device="nowhere")


def test_without_the_extra_it_says_how_to_install_it(monkeypatch):
    import mjwalker.warp.batch as batch

    monkeypatch.setattr(batch, "available", lambda: False)
    with pytest.raises(InvalidArgumentError) as raised:
        WarpBatch(1, device="cpu")
    assert str(raised.value) == INSTALL
    assert INSTALL == 'the Warp engine needs MuJoCo Warp: pip install "mjwalker[gpu]"'
