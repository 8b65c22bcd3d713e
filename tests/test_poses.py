"""The pose geometry (mjwalker.lab.poses): no MuJoCo here."""

import sys

import numpy as np
import pytest

from mjwalker.lab import poses, table


@pytest.mark.parametrize("state", range(16))
def test_pose_targets_discretise_back_to_their_state(state):
    targets = np.concatenate([poses.pose_targets(p) for p in table.decode(state)])
    assert poses.discretise(targets) == state


def test_discretisation_thresholds():
    assert poses.leg_pose(*poses.joint_targets(0.05, 0.0)) is table.Pose.DOWN_FORWARD
    assert poses.leg_pose(*poses.joint_targets(-0.05, 0.0)) is table.Pose.DOWN_BACK
    just_up = (0.2 + poses.UP_THRESHOLD + 0.01, -2 * (poses.UP_THRESHOLD + 0.01))
    just_down = (0.2 + poses.UP_THRESHOLD - 0.01, -2 * (poses.UP_THRESHOLD - 0.01))
    assert poses.leg_pose(*just_up) is table.Pose.UP_FORWARD
    assert poses.leg_pose(*just_down) is table.Pose.DOWN_FORWARD


def test_a_down_leg_bends_from_down_bend_to_0_38_rad_and_still_reads_as_down():
    assert poses.down_bend(poses.LEG_ANGLE) == pytest.approx(poses.DOWN_BEND)
    assert poses.down_bend(0.0) == pytest.approx(0.380, abs=5e-4)  # mid-stroke: bent most
    assert poses.down_bend(0.0) < poses.UP_THRESHOLD < poses.UP_BEND


def test_down_leg_keeps_the_hip_level_through_a_stroke():
    for leg_angle in np.linspace(-poses.LEG_ANGLE, poses.LEG_ANGLE, 9):
        hip, knee = poses.joint_targets(leg_angle, 0.0)
        thigh, shin = hip, hip + knee  # link angles from the vertical
        height = poses.LINK_LENGTH * (np.cos(thigh) + np.cos(shin))
        assert height == pytest.approx(poses.STAND_HEIGHT)


def test_easing_starts_near_one_pose_and_ends_on_the_next():
    schedule = poses.ease_schedule(table.Pose.DOWN_FORWARD, table.Pose.DOWN_BACK, 12)
    assert schedule.shape == (12, 2) and not schedule.flags.writeable
    np.testing.assert_allclose(schedule[-1], poses.pose_targets(table.Pose.DOWN_BACK))
    assert poses.leg_pose(*schedule[0]) is table.Pose.DOWN_FORWARD


def test_poses_need_no_mujoco():
    import subprocess

    probe = "import sys, mjwalker.lab.poses, mjwalker.lab.cartoon; print('mujoco' in sys.modules)"
    result = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "False"
