"""Kinematics and tendon map (Eqs. 1-2) under the documented joint convention."""

import numpy as np
import pytest

from rwd_env import kinematics as kin
from rwd_env.gait import PAPER_FINAL_DESIGN


@pytest.mark.parametrize("branch", [1, -1])
def test_fk_of_ik_is_identity_on_both_branches(branch):
    """FK(IK(p)) = p over the reachable workspace below the shoulder, each elbow branch."""
    rng = np.random.default_rng(1)
    r = rng.uniform(0.03, 0.249, 500)
    a = rng.uniform(-np.pi, 0.0, 500)
    p = np.stack([r * np.cos(a), r * np.sin(a)], -1)
    q = kin.ik(p, branch)
    assert np.all(np.sign(q[:, 1]) == branch)
    np.testing.assert_allclose(kin.fk(q), p, atol=1e-12)


def test_convention_straight_leg_points_down_at_half_pi():
    """q = (pi/2, 0) puts the foot 250 mm straight below the shoulder."""
    np.testing.assert_allclose(kin.fk(np.array([np.pi / 2, 0.0])), [0.0, -0.25], atol=1e-15)


def test_convention_positive_q1_turns_thigh_below_forward():
    """q1 = pi/4 with a straight leg points the foot forward and down."""
    f = kin.fk(np.array([np.pi / 4, 0.0]))
    np.testing.assert_allclose(f, [0.25 / np.sqrt(2), -0.25 / np.sqrt(2)], atol=1e-15)


def test_ik_unreachable_target_raises_with_value_and_range():
    """A foot 300 mm away cannot be reached and the error names the distance and range."""
    with pytest.raises(ValueError, match=r"unreachable.*0\.3000 m.*\[0\.000, 0\.250\]"):
        kin.ik(np.array([0.0, -0.3]))


def test_ik_rejects_bad_branch_and_nonfinite():
    """Branch other than +-1 and NaN input raise ValueError."""
    with pytest.raises(ValueError, match="branch"):
        kin.ik(np.array([0.0, -0.2]), branch=0)
    with pytest.raises(ValueError, match="finite"):
        kin.ik(np.array([np.nan, -0.2]))


def test_tendon_map_and_inverse_round_trip():
    """q0 + G^-1 (G (q - q0)) = q for the final design."""
    d = PAPER_FINAL_DESIGN
    q = np.random.default_rng(2).uniform(0, 3, (100, 2))
    l = kin.wire_displacement(d.G_front, q, d.q0_front)
    np.testing.assert_allclose(kin.joint_angles(d.G_front, l, d.q0_front), q, atol=1e-12)


def test_tendon_map_matches_paper_equation_by_hand():
    """l = G (q - q0) for one hand-computed point: G^f row 2 = (7.5, -35) mm/rad."""
    d = PAPER_FINAL_DESIGN
    l = kin.wire_displacement(d.G_front, np.array([2.7, 1.2]), d.q0_front)
    np.testing.assert_allclose(l, [0.035 * 0.1, 0.0075 * 0.1 - 0.035 * 0.2], atol=1e-15)


def test_singular_jacobian_raises():
    """A rank-deficient G is refused by name."""
    with pytest.raises(ValueError, match="singular"):
        kin.joint_angles(np.array([[1.0, 2.0], [2.0, 4.0]]), np.zeros(2), np.zeros(2))


def test_coupling_gives_equal_wire_displacement():
    """couple() returns back-leg angles whose wire displacement equals the front leg's."""
    d = PAPER_FINAL_DESIGN
    qf = np.random.default_rng(3).uniform(1, 3, (50, 2))
    qb = kin.couple(qf, d.G_front, d.q0_front, d.G_back, d.q0_back)
    np.testing.assert_allclose(d.wire_from_back(qb), d.wire_from_front(qf), atol=1e-15)
