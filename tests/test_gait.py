"""The paper's open-loop gait pipeline."""

import numpy as np
import pytest

from rwd_env import gait
from rwd_env.gait import (
    MM,
    NORM_2_MIN,
    NORM_INF_MAX,
    PAPER_FINAL_DESIGN,
    PAPER_OPTIMISED_DESIGN,
    FootPathParams,
    GaitDesign,
    TimingParams,
    plan_gait,
    stance_halves,
    swing_clearance,
)

P = FootPathParams()


@pytest.fixture(scope="module")
def plan():
    return plan_gait()


def test_paper_designs_in_m_per_rad():
    """Eq. 5 and Eq. 4 are stored in m/rad."""
    np.testing.assert_allclose(PAPER_FINAL_DESIGN.G_front, [[0.035, 0], [0.0075, -0.035]])
    np.testing.assert_allclose(PAPER_FINAL_DESIGN.q0_back, [1.7, 2.6])
    np.testing.assert_allclose(PAPER_OPTIMISED_DESIGN.G_back, [[-0.04, 0], [-0.02, 0.04]])


def test_stance_foot_on_ground_plane():
    """The stance foot stays on z = -0.200 m within 0.1 mm in both halves."""
    s = stance_halves(PAPER_FINAL_DESIGN, P)
    st = s.front_in_stance
    assert np.abs(s.foot_front[st, 1] + 0.2).max() <= 1e-4
    assert np.abs(s.foot_back[~st, 1] + 0.2).max() <= 1e-4


def test_swing_foot_above_ground_in_both_phases():
    """The coupled swing foot clears the ground with the final design (min reported)."""
    front, back = swing_clearance(stance_halves(PAPER_FINAL_DESIGN, P), P)
    print(f"min swing clearance: front {front * 1e3:.1f} mm, back {back * 1e3:.1f} mm")
    assert front > 0.01 and back > 0.01


def test_swing_foot_moves_forward_while_stance_foot_moves_back():
    """In each half the swing foot ends ahead of where it started."""
    s = stance_halves(PAPER_FINAL_DESIGN, P)
    n = P.n_samples
    assert s.foot_back[n - 1, 0] > s.foot_back[0, 0]
    assert s.foot_front[2 * n - 1, 0] > s.foot_front[n, 0]
    assert s.foot_front[n - 1, 0] < s.foot_front[0, 0]


def test_coupling_holds_along_whole_plan(plan):
    """G^f (q^f - q0^f) = G^b (q^b - q0^b) = l at every knot, to 1e-9 m."""
    d = plan.design
    np.testing.assert_allclose(d.wire_from_front(plan.q_front), plan.wire_lengths[:, :2],
                               atol=1e-9)
    np.testing.assert_allclose(d.wire_from_back(plan.q_back), plan.wire_lengths[:, :2],
                               atol=1e-9)


def test_plan_fields_and_shapes(plan):
    """GaitPlan exposes the fixed API with consistent shapes."""
    T = len(plan.t)
    assert plan.wire_names == ("left_1", "left_2", "right_1", "right_2")
    assert plan.t[0] == 0.0 and plan.t[-1] < plan.period
    assert plan.wire_lengths.shape == (T, 4)
    for f in ("q_front", "q_back", "foot_front", "foot_back"):
        assert getattr(plan, f).shape == (T, 2)
    assert plan.front_in_stance.shape == (T,) and plan.front_in_stance.dtype == bool


def test_spline_passes_through_knots(plan):
    """wire_length_at(t_k) equals the knot values."""
    np.testing.assert_allclose(plan.wire_length_at(plan.t), plan.wire_lengths, atol=1e-12)


def test_right_side_is_left_side_half_a_period_later(plan):
    """Trot: right(t) = left(t + T/2)."""
    t = np.linspace(0, plan.period, 333)
    a = plan.wire_length_at(t)
    b = plan.wire_length_at(t + plan.period / 2)
    np.testing.assert_allclose(a[:, 2:], b[:, :2], atol=1e-12)


def test_wire_length_at_is_periodic_and_vectorised(plan):
    """wire_length_at(t + k T) = wire_length_at(t), for any array shape."""
    t = np.linspace(-3, 7, 60).reshape(3, 4, 5)
    out = plan.wire_length_at(t)
    assert out.shape == (3, 4, 5, 4)
    np.testing.assert_allclose(out, plan.wire_length_at(t + 3 * plan.period), atol=1e-12)


def test_periodic_c2_continuity(plan):
    """Value, first and second derivative of the spline match across the period seam."""
    sp = plan._spline
    T = plan._base_period
    for k in range(3):
        np.testing.assert_allclose(sp(0.0, k), sp(T, k), atol=1e-9)


def test_drum_speed_within_limit_after_time_insertion(plan):
    """Max |dl/dt| / r over a dense grid stays at or below the drum limit."""
    tp = TimingParams()
    t = np.linspace(0, plan.period, 50001)
    w = np.abs(plan.wire_velocity_at(t)).max() / tp.drum_radius
    assert w <= tp.drum_speed_limit * (1 + 1e-6)
    assert w > 0.9 * tp.drum_speed_limit  # the limit is what sets the timing


def test_walking_scale_divides_period():
    """s = 2 halves the period and samples the same wire sequence at t / 2."""
    a, b = plan_gait(), plan_gait(walking_scale=2.0)
    assert b.period == pytest.approx(a.period / 2, rel=1e-12)
    t = np.linspace(0, a.period, 101)
    np.testing.assert_allclose(b.wire_length_at(t / 2), a.wire_length_at(t), atol=1e-12)


def test_turn_shrinks_inner_side_only():
    """turn = 0.5 halves the left amplitude about its mean and leaves the right side."""
    a, b = plan_gait(), plan_gait(turn=0.5)
    t = np.linspace(0, a.period, 101)
    wa, wb = a.wire_length_at(t), b.wire_length_at(t)
    np.testing.assert_allclose(wb[:, 2:], wa[:, 2:], atol=1e-15)
    np.testing.assert_allclose(wb[:, :2] - a.wire_mean, 0.5 * (wa[:, :2] - a.wire_mean),
                               atol=1e-15)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), 11.0])
def test_bad_walking_scale_raises(bad):
    """Walking scale outside (0, 10] raises ValueError naming it."""
    with pytest.raises(ValueError, match="walking_scale"):
        plan_gait(walking_scale=bad)


@pytest.mark.parametrize("bad", [2.5, -2.01, float("nan")])
def test_bad_turn_raises(bad):
    """Turn outside [-2, 2] raises ValueError naming it."""
    with pytest.raises(ValueError, match="turn"):
        plan_gait(turn=bad)


def test_singular_design_raises():
    """A design with a singular G is refused."""
    with pytest.raises(ValueError, match="singular"):
        GaitDesign(np.zeros((2, 2)), np.eye(2), np.zeros(2), np.zeros(2))


def test_unreachable_stride_raises():
    """A stride whose ends lie beyond the 250 mm reach raises ValueError."""
    with pytest.raises(ValueError, match="unreachable"):
        plan_gait(foot_path=FootPathParams(stride_length=0.2, stride_center=0.1))


def test_nonfinite_design_raises():
    """NaN in q0 is refused."""
    with pytest.raises(ValueError, match="q0_front"):
        GaitDesign(np.eye(2), np.eye(2), np.array([np.nan, 0]), np.zeros(2))


def test_optimiser_constraints_hold_at_result():
    """The Eq. 3 optimum satisfies every constraint (entrywise norms, structure)."""
    r = gait.optimise_design(n_starts=1)
    c = r.constraint_values
    for leg in ("front", "back"):
        assert c[f"frobenius_{leg}"] >= NORM_2_MIN - 1e-6
        assert c[f"max_abs_{leg}"] <= NORM_INF_MAX + 1e-6
        assert c[f"G01_{leg}"] == 0.0
        assert c[f"diag_abs_diff_{leg}"] < 1e-9
    assert c["G00_abs_diff"] < 1e-9
    assert r.cost_mm2 < gait.eq3_cost(PAPER_FINAL_DESIGN.G_front / MM,
                                      PAPER_FINAL_DESIGN.G_back / MM,
                                      PAPER_FINAL_DESIGN.q0_front, PAPER_FINAL_DESIGN.q0_back,
                                      *gait.target_joint_sequences(P))


def test_paper_optimum_lies_on_both_norm_bounds():
    """Eq. 4 has Frobenius norm 60 and max |entry| 40: why we read the norms entrywise."""
    G = PAPER_OPTIMISED_DESIGN.G_front / MM
    assert np.linalg.norm(G) == pytest.approx(60.0)
    assert np.abs(G).max() == pytest.approx(40.0)
    assert np.linalg.norm(G, 2) < 60.0  # the spectral norm would violate ||G||_2 >= 60


def test_scalar_fast_path_equals_vector_spline(plan):
    """The scalar evaluation used by the env equals scipy's vector evaluation."""
    t = np.linspace(-1.0, 2 * plan.period, 777)
    vec = plan.wire_length_at(t)
    sca = np.array([plan.wire_length_at(float(x)) for x in t])
    np.testing.assert_allclose(sca, vec, atol=1e-15)


def test_no_gait_pose_has_both_feet_of_a_side_down(plan):
    """The coupling: wherever one foot of a side is on the planned ground, the other is
    more than 3 cm above it (the gait always stands on a diagonal pair)."""
    gz = plan.ground_z
    high = np.maximum(plan.foot_front[:, 1], plan.foot_back[:, 1]) - gz
    low = np.minimum(plan.foot_front[:, 1], plan.foot_back[:, 1]) - gz
    assert np.all(high[low < 1e-6] > 0.03)


def test_rest_pose_puts_all_four_feet_at_one_height_below_the_shoulders(plan):
    from rwd_env.gait import rest_feet, rest_pose

    w = rest_pose(plan)
    feet = rest_feet(plan, w)
    np.testing.assert_allclose(feet[:, 1], feet[0, 1], atol=1e-9)
    np.testing.assert_array_equal(w[:2], w[2:])
    # higher than the planned ground (the torso sits lower), by the 3.9 cm of the paper's
    # design, and every foot under its side's shoulders, ahead of the back one
    assert 0.035 < feet[0, 1] - plan.ground_z < 0.045
    assert np.all(np.abs(feet[:, 0]) < 0.1)


def test_rest_pose_is_the_deepest_level_pose(plan):
    """Any other wire pair that levels a side's feet leaves them higher."""
    from rwd_env.gait import rest_feet, rest_pose

    w = rest_pose(plan)
    z = rest_feet(plan, w)[0, 1]
    for dw in (-0.002, 0.002):
        w1 = w[0] + dw
        grid = np.linspace(-0.06, 0.06, 24001)
        f = rest_feet(plan, np.stack([np.full_like(grid, w1), grid] * 2, axis=-1))
        gap = f[:, 0, 1] - f[:, 1, 1]
        k = np.argmin(np.abs(gap))
        assert abs(gap[k]) < 1e-4 and f[k, 0, 1] > z


def test_rest_pose_inside_the_planned_wire_envelope(plan):
    """The runner's clamp (the planned envelope +- the 15 mm margin) lets it through."""
    from rwd_env.gait import rest_pose

    lo, hi = plan.wire_envelope(0.015)
    w = rest_pose(plan)
    assert np.all((lo <= w) & (w <= hi))


def test_turn_past_one_runs_the_inner_side_backward_at_the_excess_amplitude():
    """turn = 1.5: the left side is its turn-free cycle run backward (T/2 - t) at half the
    amplitude about its mean; the right side is untouched."""
    a, b = plan_gait(), plan_gait(turn=1.5)
    t = np.linspace(0, 2 * a.period, 401)
    wa, wb = a.wire_length_at(t), b.wire_length_at(t)
    back = a.wire_length_at(np.mod(0.5 * a.period - t, a.period))
    assert b.side_scale == (-0.5, 1.0)
    np.testing.assert_allclose(wb[:, 2:], wa[:, 2:], atol=1e-15)
    np.testing.assert_allclose(wb[:, :2] - a.wire_mean, 0.5 * (back[:, :2] - a.wire_mean),
                               atol=1e-15)


def test_a_turn_of_minus_two_runs_the_right_side_backward_whole():
    """turn = -2: the right side (forward: the cycle half a period on) is the cycle at -t;
    the left side is untouched."""
    a, b = plan_gait(), plan_gait(turn=-2.0)
    t = np.linspace(0, 2 * a.period, 401)
    np.testing.assert_allclose(b.wire_length_at(t)[:, :2], a.wire_length_at(t)[:, :2],
                               atol=1e-15)
    np.testing.assert_allclose(b.wire_length_at(t)[:, 2:],
                               a.wire_length_at(np.mod(-t, a.period))[:, :2], atol=1e-15)


def test_a_side_run_backward_keeps_its_front_stance_half_period():
    """Run backward, the left side's base-cycle time over the first half period stays in
    its front-stance half [0, T/2): the diagonal pair still stands together."""
    a = plan_gait()
    tb = np.linspace(1e-9, 0.5 * a._base_period, 101)
    back = a.side_time(tb, 0, -1.0)
    assert back.min() >= 0.0 and back.max() < 0.5 * a._base_period


def test_the_live_turn_past_one_is_the_planned_turn_past_one():
    """open_loop_commands on the turn-free plan gives plan_gait(turn)'s wires exactly, for
    turns past +-1 as below."""
    a = plan_gait()
    t = np.linspace(0, 3 * a.period, 301)
    for turn in (-2.0, -1.25, 1.75, 2.0):
        np.testing.assert_array_equal(
            gait.open_loop_commands(a, t, np.full(len(t), turn)),
            plan_gait(turn=turn).wire_length_at(t))


def test_a_side_run_backward_has_its_velocity_negated():
    """wire_velocity_at matches the central difference of wire_length_at at turn 2."""
    b = plan_gait(turn=2.0)
    t = np.linspace(0.01, b.period, 97)
    h = 1e-6
    fd = (b.wire_length_at(t + h) - b.wire_length_at(t - h)) / (2 * h)
    np.testing.assert_allclose(b.wire_velocity_at(t), fd, atol=1e-8)


def test_a_turn_on_the_spot_stays_inside_the_forward_cycles_range():
    """Run backward a side takes the same wire values: over a grid symmetric in time, the
    turn of 2's wires span exactly the turn-free plan's."""
    a, b = plan_gait(), plan_gait(turn=2.0)
    t = np.arange(2000) * a.period / 2000
    wa, wb = a.wire_length_at(t), b.wire_length_at(t)
    np.testing.assert_allclose(wb.min(axis=0), wa.min(axis=0), atol=1e-12)
    np.testing.assert_allclose(wb.max(axis=0), wa.max(axis=0), atol=1e-12)
