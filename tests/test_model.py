"""The MuJoCo model: structure, wires, coupling, limits, randomisation."""

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from rwd_env import names
from rwd_env.experiments.decoupled import wire_length_change
from rwd_env.gait import PAPER_FINAL_DESIGN, plan_gait
from rwd_env.model import home_qpos, load_model, sample_params
from rwd_env.params import PhysicsParams, RandomizationRanges
from rwd_env.sim import WireDriveSim


@pytest.fixture(scope="module")
def floor_model():
    return load_model("floor")


def _jid(m, name):
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)


@pytest.mark.parametrize("variant", ["floor", "free", "midair"])
def test_every_variant_loads_with_a_home_key(variant):
    """Each scene compiles and has a keyframe named home."""
    m = load_model(variant)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, names.HOME_KEY) >= 0


def test_element_counts(floor_model):
    """8 leg hinges + 7 tether hinges, 4 drive actuators, 12 tendons, 4 branch equalities."""
    m = floor_model
    assert m.njnt == 15 and m.nq == 15
    assert m.nu == 4 and m.ntendon == 12 and m.neq == 4


def test_every_name_the_code_uses_exists(floor_model):
    """All names in rwd_env.names resolve in the floor model."""
    m, o = floor_model, mujoco.mjtObj
    for n in names.LEG_JOINTS + names.RWD_JOINTS:
        assert mujoco.mj_name2id(m, o.mjOBJ_JOINT, n) >= 0, n
    for w in names.WIRES:
        assert mujoco.mj_name2id(m, o.mjOBJ_ACTUATOR, w) >= 0
        for t in (w, names.back_tendon(w), names.spring_tendon(w)):
            assert mujoco.mj_name2id(m, o.mjOBJ_TENDON, t) >= 0, t
        assert mujoco.mj_name2id(m, o.mjOBJ_EQUALITY, names.branch_equality(w)) >= 0
    for f in names.FEET:
        assert mujoco.mj_name2id(m, o.mjOBJ_GEOM, f) >= 0
        assert mujoco.mj_name2id(m, o.mjOBJ_SITE, f) >= 0
    assert mujoco.mj_name2id(m, o.mjOBJ_CAMERA, names.CAMERA) >= 0


def test_no_tether_joint_in_any_wire(floor_model):
    """Decoupled joints: no RWD joint appears in any tendon."""
    m = floor_model
    rwd = {_jid(m, n) for n in names.RWD_JOINTS}
    assert not rwd & set(m.wrap_objid[: m.nwrap].tolist())


def test_home_key_is_the_gait_initial_pose(floor_model):
    """The home keyframe's leg angles equal the plan's pose at t = 0."""
    m = floor_model
    q = home_qpos(m)
    key = m.key_qpos[0]
    adr = [m.jnt_qposadr[_jid(m, n)] for n in names.LEG_JOINTS]
    np.testing.assert_allclose(key[adr], q[adr], atol=1e-8)


@pytest.mark.parametrize("wire", names.WIRES)
def test_tendon_jacobian_equals_G_by_finite_differences(floor_model, wire):
    """d(length)/dq of each drive and coupling tendon matches its row of G within 1 %."""
    m = floor_model
    d = mujoco.MjData(m)
    front, back = names.wire_legs(wire)
    row = names.wire_row(wire)
    for tendon, leg, G in ((wire, front, PAPER_FINAL_DESIGN.G_front),
                           (names.back_tendon(wire), back, PAPER_FINAL_DESIGN.G_back)):
        t = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, tendon)
        for j, jn in enumerate(("shoulder", "elbow")):
            adr = m.jnt_qposadr[_jid(m, f"{leg}_{jn}")]
            lens = []
            for h in (-1e-4, 1e-4):
                d.qpos[:] = m.key_qpos[0]
                d.qpos[adr] += h
                mujoco.mj_forward(m, d)
                lens.append(d.ten_length[t])
            fd = (lens[1] - lens[0]) / 2e-4
            assert fd == pytest.approx(G[row, j], rel=0.01, abs=1e-9), (tendon, jn)


def test_decoupled_stage_length_constant_naive_joint_changes():
    """500 random bends: decoupled stage within 1 um, naive joint changes by > 5 mm."""
    bends = np.random.default_rng(0).uniform(-1.2, 1.2, 500)
    dj, naive = wire_length_change(bends)
    assert np.abs(dj).max() < 1e-6
    assert np.abs(naive).max() > 5e-3
    # the wrapped side of the naive joint changes exactly by r x bend
    neg = bends < 0
    np.testing.assert_allclose(naive[neg], -0.0075 * bends[neg], atol=1e-9)


def _run(params, variant="midair", seconds=10.0, residual=None, seed=0):
    m = load_model(variant, params)
    sim = WireDriveSim(m, params, 0.02)
    plan = plan_gait()
    sim.reset(home_qpos(m), plan.wire_length_at(0.0))
    rng = np.random.default_rng(seed)
    tension, coupling = [], []
    for k in range(int(seconds / 0.02)):
        cmd = plan.wire_length_at((k + 1) * 0.02)
        if residual is not None:
            cmd = cmd + rng.uniform(-residual, residual, 4)
        sim.step(cmd)
        tension.append(sim.wire_tension())
        coupling.append(sim.data.ten_length[:8].copy())
    return sim, np.array(tension), np.array(coupling)


def test_front_back_coupling_holds_within_stretch():
    """Back-leg coupling displacement tracks the front leg's within 2 mm (soft branch)."""
    p = PhysicsParams()
    sim, _, L = _run(p, seconds=6.0)
    m = sim.model
    for w in names.WIRES:
        eq = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, names.branch_equality(w))
        tf = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, w)
        tb = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, names.back_tendon(w))
        gap = L[:, tf] - L[:, tb] - m.eq_data[eq, 0]
        assert np.abs(gap).max() < 2e-3, w


def test_wire_tension_within_zero_and_limit_randomised():
    """Over a randomised open-loop run, tension stays in [0, 200] N."""
    p, _ = sample_params(np.random.default_rng(3))
    _, T, _ = _run(p, variant="floor", seconds=10.0)
    assert T.min() >= 0.0 and T.max() <= 200.0 + 1e-9


def test_wire_goes_slack_and_never_pushes():
    """Commanding far more wire than the leg needs leaves the wire slack at exactly 0 N."""
    p = PhysicsParams()
    m = load_model("midair", p)
    sim = WireDriveSim(m, p, 0.02)
    plan = plan_gait()
    sim.reset(home_qpos(m), plan.wire_length_at(0.0))
    for _ in range(50):
        sim.step(plan.wire_length_at(0.0) + 0.08)
    assert np.all(sim.wire_tension() == 0.0)


def test_sixty_seconds_with_random_residuals_stays_finite():
    """60 s of open loop plus random residuals: no NaN, no instability warning."""
    sim, T, _ = _run(PhysicsParams(), variant="floor", seconds=60.0, residual=0.01)
    assert np.all(np.isfinite(sim.data.qpos))
    assert sim.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0


def test_seeded_randomisation_is_deterministic_and_in_range():
    """Same seed, same params; every sampled field inside its named range."""
    a = sample_params(np.random.default_rng(7))
    b = sample_params(np.random.default_rng(7))
    assert a[0] == b[0]
    np.testing.assert_array_equal(a[1], b[1])
    r, p = RandomizationRanges(), a[0]
    assert r.wire_stiffness.low <= p.wire_stiffness <= r.wire_stiffness.high
    assert r.efficiency.low <= p.efficiency <= r.efficiency.high
    assert r.floor_friction.low <= p.floor_friction <= r.floor_friction.high
    assert r.command_latency.low <= p.command_latency <= r.command_latency.high
    assert all(r.tying_error.low <= e <= r.tying_error.high for e in p.tying_error)
    assert np.all(np.abs(a[1]) <= r.rwd_start_angle.high)


def test_randomised_params_reach_the_model():
    """A sampled wire stiffness and friction are what the compiled model holds."""
    p, _ = sample_params(np.random.default_rng(5))
    m = load_model("floor", p)
    a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "left_1")
    assert m.actuator_gainprm[a, 0] == pytest.approx(p.series_stiffness)
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, names.FLOOR)
    assert m.geom_friction[g, 0] == pytest.approx(p.floor_friction)


@pytest.mark.parametrize("bad", [{"wire_stiffness": -1.0}, {"efficiency": 0.0},
                                 {"efficiency": 1.2}, {"sim_dt": float("nan")}])
def test_invalid_params_raise(bad):
    """Negative stiffness, efficiency outside (0, 1], NaN: ValueError naming the field."""
    with pytest.raises(ValueError, match=next(iter(bad))):
        replace(PhysicsParams(), **bad)


def test_unknown_param_field_raises():
    """from_dict rejects a key that is not a field."""
    with pytest.raises(ValueError, match="unknown PhysicsParams key"):
        PhysicsParams.from_dict({"wire_stifness": 1.0})


def test_unknown_variant_raises():
    """An unknown scene name is refused with the accepted names."""
    with pytest.raises(ValueError, match="floor"):
        load_model("moon")


def test_drum_path_latency_then_slew():
    """A step command starts moving the drum exactly `latency` substeps after it is issued
    and moves at no more than the slew rate per substep; no command yet means hold."""
    from rwd_env.sim import DrumPath

    path = DrumPath(2, 10)
    path.configure(0, 0, 1e-3)
    path.configure(1, 13, 1e-3)  # one whole period and 3 substeps
    path.reset(np.arange(2), np.zeros((2, 4)))
    first = path.advance(np.full((2, 4), 0.005), np.arange(2))
    np.testing.assert_allclose(first[0, :, 0], np.minimum(np.arange(1, 11) * 1e-3, 0.005))
    np.testing.assert_array_equal(first[1], 0.0)  # not yet arrived: hold
    second = path.advance(np.full((2, 4), 0.005), np.arange(2))
    np.testing.assert_array_equal(second[1, :3, 0], 0.0)
    np.testing.assert_allclose(second[1, 3:, 0], np.minimum(np.arange(1, 8) * 1e-3, 0.005))


def test_rest_pose_stands_the_nominal_robot_on_four_feet_and_holds_it():
    """The wires ramped from home to rwd_env.gait.rest_pose over 1 s: all four feet on the
    floor, the torso level within 0.1 rad, and still over the next second (within 1 mm);
    held at the home pose instead (one diagonal pair down) the robot tips."""
    from rwd_env.envs.config import EnvConfig
    from rwd_env.envs.core import WireDriveCore
    from rwd_env.gait import rest_pose

    core = WireDriveCore(EnvConfig(task="floor"), 2)
    core.reset(np.arange(2), [np.random.default_rng(i) for i in range(2)])
    home, rest = core.sim.drum_target.copy(), rest_pose(core.plan)
    for k in range(100):
        core.sim.step(np.stack([home[0] + min(1.0, (k + 1) / 50) * (rest - home[0]), home[1]]))
        if k == 49:
            settled = core.sim.torso_pos().copy()
    assert core.sim.foot_contacts()[0].all()
    assert np.all(np.abs(core.sim.torso_rpy()[0, :2]) < 0.1)
    assert np.linalg.norm(core.sim.torso_pos()[0] - settled[0]) < 1e-3
    assert not core.sim.foot_contacts()[1].all()
    assert np.abs(core.sim.torso_rpy()[1, :2]).max() > 0.1
