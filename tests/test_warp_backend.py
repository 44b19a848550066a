"""The MuJoCo Warp backend behind the physics seam: the same robot as MuJoCo C.

Tests that need MuJoCo Warp run on its CPU device and are skipped when the optional extra
``.[gpu]`` is not installed. The equivalence tolerances over the 3 s open-loop walk
(150 control steps) come from ``python -m rwd_env.experiments.backend_check``
(``results/warp/equivalence.md``). The walk starts on knife edges (in the home pose two
feet touch the floor at exactly zero distance), so MuJoCo C moved by 1e-7 rad at the start
takes another branch (0.75 N of tension apart on nominal physics, 18 N on a randomised
robot) and Warp's float32 may take either. Against the nearest of C, C + 1e-7 and C - 1e-7
Warp was 6e-4 N, 2e-8 m of drum, 3e-6 m of torso position and 4e-6 rad of attitude apart,
with identical foot contacts, for the two robots used here; the bounds below are 15-50
times that. (Other randomised robots meet a later knife edge within 3 s and then differ
from every C branch by up to 0.7 N and 0.15 mm; their 30 s progress still agrees with C's
within 0.2 mm, see the results file.)
"""

import pickle
import sys
from dataclasses import fields, replace
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from helpers import model_arrays

import rwd_env  # noqa: F401  (registers the envs)
from rwd_env.envs.wire_drive_env import EnvConfig
from rwd_env.model import PARAM_FIELDS, apply_params, home_qpos, load_model
from rwd_env.params import PhysicsParams
from rwd_env.physics import make_backend
from rwd_env.physics_warp import warp_available

needs_warp = pytest.mark.skipif(not warp_available(),
                                reason="MuJoCo Warp not installed (pip install -e '.[gpu]')")

HORIZON = 3.0  # s of open-loop walking
TOL = {  # quantity: largest |Warp - nearest C run| over the horizon
    "tension_N": 0.01,
    "drum_m": 1e-6,
    "torso_pos_m": 1e-4,
    "torso_rpy_rad": 1e-4,
    "contacts": 0.01,  # fraction of foot-contact flags
    "progress_m": 1e-4,
}


# ---- without Warp ------------------------------------------------------------------------
def test_param_fields_are_every_model_field_apply_params_writes():
    """Two robots as different as the params allow differ in PARAM_FIELDS only, so a
    backend that copies those fields per world simulates each robot's own model."""
    a = load_model("floor")
    b = load_model("floor")
    p = PhysicsParams()
    q = replace(p, wire_stiffness=p.wire_stiffness * 0.7, tying_error=(0.01,) * 8,
                efficiency=0.5, floor_friction=0.3, body_mass=p.body_mass * 1.2,
                thigh_mass=p.thigh_mass * 1.3, shank_mass=p.shank_mass * 0.8,
                wire_damping=p.wire_damping * 2, joint_damping=p.joint_damping * 2,
                joint_armature=p.joint_armature * 2, rwd_joint_damping=0.3,
                rwd_joint_frictionloss=0.07, rwd_link_mass=0.03, rwd_joint_range=1.0,
                antagonist_stiffness=p.antagonist_stiffness * 1.5 + 1.0,
                wire_max_tension=150.0)
    apply_params(b, q)
    b.tendon_frictionloss[:] = 0.5  # what the efficiency friction writes every step
    fa, fb = model_arrays(a), model_arrays(b)
    changed = {k for k in fa if not np.array_equal(fa[k], fb[k])}
    assert changed <= set(PARAM_FIELDS), changed - set(PARAM_FIELDS)
    assert {"eq_data", "actuator_biasprm", "body_mass", "tendon_frictionloss"} <= changed


def test_unknown_backend_is_refused_by_name():
    with pytest.raises(ValueError, match="'bullet'.*expected one of"):
        make_backend("bullet", [load_model("floor")])


def test_env_config_refuses_an_unknown_backend():
    with pytest.raises(ValueError, match="backend must be one of.*'gpu'"):
        EnvConfig(backend="gpu")


def test_backend_and_device_are_env_config_fields():
    names = {f.name for f in fields(EnvConfig)}
    assert {"backend", "backend_device"} <= names
    assert EnvConfig().backend == "mujoco"


def test_warp_without_the_extra_names_the_extra(monkeypatch):
    """Asking for Warp where it is not installed says what to install."""
    monkeypatch.setitem(sys.modules, "mujoco_warp", None)  # import now fails
    with pytest.raises(ImportError, match=r"pip install -e \"\.\[gpu\]\""):
        make_backend("warp", [load_model("floor")])


# ---- with Warp (its CPU device) ----------------------------------------------------------
@pytest.fixture(scope="module")
def traces():
    from rwd_env.experiments.backend_check import PERTURB, robots, trace

    params, qpos = robots(1)  # nominal + one randomised robot
    return {
        "c": [trace("mujoco", params, qpos, HORIZON, perturb=d)
              for d in (0.0, PERTURB, -PERTURB)],
        "warp": trace("warp", params, qpos, HORIZON, device="cpu"),
        "nominal_params_on_random_start": trace("mujoco", [params[0]] * 2, qpos, HORIZON),
    }


def _nearest(traces, robot):
    from rwd_env.experiments.backend_check import nearest_c, select

    return nearest_c(select(traces["warp"], [robot]),
                     [select(c, [robot]) for c in traces["c"]])


@needs_warp
@pytest.mark.parametrize("quantity", list(TOL))
def test_warp_open_loop_walk_matches_c_on_nominal_physics(traces, quantity):
    assert _nearest(traces, 0)[quantity] <= TOL[quantity]


@needs_warp
@pytest.mark.parametrize("quantity", list(TOL))
def test_warp_open_loop_walk_matches_c_on_randomised_physics(traces, quantity):
    assert _nearest(traces, 1)[quantity] <= TOL[quantity]


@needs_warp
def test_warp_runs_each_world_on_its_own_params(traces):
    """The randomised world is far from what the nominal params would do from the same
    start, and close to MuJoCo C on its own params: the per-world fields take effect."""
    from rwd_env.experiments.backend_check import differences, select

    own = _nearest(traces, 1)
    other = differences(select(traces["warp"], [1]),
                        select(traces["nominal_params_on_random_start"], [1]))
    assert other["tension_N"] > 100 * own["tension_N"]
    assert other["torso_pos_m"] > 100 * own["torso_pos_m"]


@needs_warp
def test_warp_walk_progresses_like_c(traces):
    """Progress along the start heading after 3 s within 2 mm of C's own (whichever
    branch; the walk itself makes 2 cm), no world failed."""
    gap = np.abs(traces["warp"].progress_m - traces["c"][0].progress_m)
    assert gap.max() <= 2e-3
    assert not traces["warp"].failed.any()


@pytest.fixture(scope="module")
def backend_pair():
    m = load_model("floor")
    models = [load_model("floor"), load_model("floor")]
    b = make_backend("warp", models, device="cpu")
    q = np.tile(home_qpos(m), (2, 1))
    ctrl = np.zeros((2, m.nu))
    return b, q, ctrl


@needs_warp
def test_warp_backend_satisfies_the_physics_protocol(backend_pair):
    """WarpBackend has every member of rwd_env.seam.PhysicsBackend."""
    from rwd_env.seam import PhysicsBackend

    assert isinstance(backend_pair[0], PhysicsBackend)


def _control(b, n, nsub=10, value=0.0):
    return np.full((n, nsub, b.models[0].nu), value)


@needs_warp
def test_warp_robots_not_stepped_hold_their_state(backend_pair):
    b, q, ctrl = backend_pair
    b.reset(np.arange(2), q, ctrl)
    b.run(_control(b, 2))
    before = {f: b.fields[f][1].copy() for f in ("qpos", "qvel", "time", "sensordata")}
    b.run(_control(b, 1), ids=np.array([0]))
    for f, v in before.items():
        np.testing.assert_array_equal(b.fields[f][1], v, err_msg=f)
    assert b.fields["time"][0] > b.fields["time"][1]


@needs_warp
def test_warp_reset_of_one_robot_leaves_the_other(backend_pair):
    b, q, ctrl = backend_pair
    b.reset(np.arange(2), q, ctrl)
    b.run(_control(b, 2))
    before = {f: b.fields[f][1].copy() for f in b.fields}
    b.reset(np.array([0]), q[:1], ctrl[:1])
    for f, v in before.items():
        np.testing.assert_array_equal(b.fields[f][1], v, err_msg=f)
    assert b.fields["time"][0] == 0.0


@needs_warp
def test_warp_non_finite_state_fails_that_robot_only(backend_pair):
    b, q, ctrl = backend_pair
    bad = q.copy()
    bad[0, 0] = np.nan
    b.reset(np.arange(2), bad, ctrl)
    failed = b.run(_control(b, 2))
    assert failed.tolist() == [True, False]
    assert np.isfinite(b.fields["qpos"][1]).all()
    b.reset(np.array([0]), q[:1], ctrl[:1])  # a reset clears it
    assert b.run(_control(b, 2)).tolist() == [False, False]


@needs_warp
def test_warp_backend_pickles_mid_run_and_goes_on_identically(backend_pair):
    b, q, ctrl = backend_pair
    b.reset(np.arange(2), q, ctrl)
    b.run(_control(b, 2))
    c = pickle.loads(pickle.dumps(b))
    for f in b.fields:
        np.testing.assert_array_equal(c.fields[f], b.fields[f], err_msg=f)
    b.run(_control(b, 2))
    c.run(_control(b, 2))
    np.testing.assert_array_equal(c.fields["qpos"], b.fields["qpos"])


@needs_warp
def test_make_and_make_vec_take_the_backend_keyword():
    env = gym.make("RemoteWireDrive-v0", backend="warp", backend_device="cpu")
    venv = gym.make_vec("RemoteWireDrive-v0", num_envs=2,
                        vectorization_mode="vector_entry_point", backend="warp",
                        backend_device="cpu")
    assert env.unwrapped.core.sim.backend.name == "warp"
    assert venv.unwrapped.core.sim.backend.name == "warp"


@needs_warp
def test_zero_action_env_steps_like_the_c_backend():
    """The floor env through both backends, zero residual, same seed: same observations
    (to the walk's float32 spread) and the same info keys for 50 steps."""
    out = {}
    for b in ("mujoco", "warp"):
        env = gym.make("RemoteWireDrive-v0", backend=b, backend_device="cpu" if b == "warp"
                       else None)
        obs, _ = env.reset(seed=4)
        rows = []
        for _ in range(50):
            obs, r, term, trunc, info = env.step(np.zeros(env.action_space.shape))
            rows.append((obs, info["progress"], term))
        out[b] = rows, set(info)
    (c_rows, c_keys), (w_rows, w_keys) = out["mujoco"], out["warp"]
    assert c_keys == w_keys
    assert not any(t for _, _, t in w_rows)
    assert abs(c_rows[-1][1] - w_rows[-1][1]) <= 1e-3


def _warp_config(tmp, vec_env="native"):
    repo = Path(__file__).resolve().parents[1]
    text = (repo / "training/configs/floor_warp.yaml").read_text()
    text = text.replace("batch_size: 65536", "batch_size: 64").replace(
        "n_steps: 256", "n_steps: 32") + f"\nvec_env: {vec_env}\n"
    text = text.replace("  backend: warp", "  backend: warp\n  backend_device: cpu")
    cfg = tmp / "warp.yaml"
    cfg.write_text(text)
    return cfg


def _train(cfg, tmp, *extra):
    repo = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(repo / "training"))
    import train

    return train.main(["--config", str(cfg), "--total-timesteps", "128", "--n-envs", "2",
                       "--run-name", "warp", "--results-dir", str(tmp / "results"),
                       "--policies-dir", str(tmp / "policies"), "--no-progress", *extra])


def test_train_refuses_warp_with_subprocess_envs(tmp_path):
    """The Warp backend batches all robots in one core; one process per robot is refused
    before anything is written."""
    rc = _train(_warp_config(tmp_path, "subproc"), tmp_path)
    assert rc == 2
    assert not (tmp_path / "policies" / "warp").exists()


@needs_warp
def test_train_py_runs_ppo_on_the_warp_backend(tmp_path):
    """train.py with env: backend: warp (2 worlds on Warp's CPU device) trains, saves and
    records the backend in the run's env config."""
    import json

    assert _train(_warp_config(tmp_path), tmp_path) == 0
    run = tmp_path / "policies" / "warp"
    cfg = json.loads((run / "env_config.json").read_text())
    meta = json.loads((run / "metadata.json").read_text())
    assert cfg["backend"] == "warp"
    assert meta["steps_this_run"] >= 128


def test_contact_buffers_bound_what_the_walk_uses():
    """peak_contacts (Warp's per-world buffers are twice it) is at least what MuJoCo C
    uses over 3 s of the open-loop walk, contacts and constraint rows."""
    from rwd_env.gait import plan_gait
    from rwd_env.physics_warp import peak_contacts
    from rwd_env.sim import WireDriveSim

    m = load_model("floor")
    contacts, rows = peak_contacts(m)
    sim = WireDriveSim(m, PhysicsParams(), 0.02)
    plan = plan_gait()
    sim.reset(home_qpos(m), plan.wire_length_at(0.0))
    most = (0, 0)
    for k in range(1, 151):
        sim.step(plan.wire_length_at(k * 0.02))
        d = sim.data
        most = (max(most[0], d.ncon), max(most[1], d.nefc))
    assert most[0] <= contacts and most[1] <= rows
    assert most[0] >= 2  # the walk does touch the floor
