"""The tether's layout: where the motor unit's outlet stands and how the chain lies at start.

A ``TetherLayout`` is the tether joints' start angles (seven for the paper's chain); the
floor scene is built so that the torso starts at the same pose for every layout (at the
world origin, facing +x, 0.212 m up), with the motor unit (joint 1, the outlet) placed
where that chain puts it. A design's chain of another link count
(``RobotDesign.tether_link_count``) has the joint axes of ``tether_axes`` and carries a
lay of the paper's chain over by ``layout_for``.
So a layout changes the outlet's position and the chain's lay, never the robot's start.

The paper states neither the outlet's position nor the joints' range (our estimate,
``PhysicsParams.rwd_joint_range``): every layout here is ours. ``walking_room`` measures
what a layout gives the walk: how far the torso can go along its start heading, within
the joint ranges, before the chain is straight (``python -m rwd_env.experiments.floor_room``).

Randomised starts (``RandomizationRanges.rwd_start_angle``, yaw joints only) are scaled
down joint by joint by ``start_offsets`` where they would leave the joint's range less
``START_MARGIN``, so no start commands a joint beyond its limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from rwd_env import names

START_MARGIN = 0.05  # rad kept between every tether joint's start and its limit
# rad: the least outward start randomisation a searched layout must leave (a lay folded to
# the margin would start every robot at the same angles)
MIN_START_DRAW = 0.05
ROOM_LATERAL = 0.02  # m, how far the torso may leave its start line in the room probe
N_JOINTS = len(names.RWD_JOINTS)  # the paper's chain
# the paper's joint axes, joint 1 (at the outlet) first: y a pitch joint, z a yaw joint;
# consecutive equal axes are its "parallel" link type, perpendicular ones the "twisted"
PAPER_AXES = "zyyzzyz"
# m: the chain counts as straight below this slack (its 1.378 m from joint 1 to the
# torso frame 98 % stretched out): the floor task's walk ends there
# (EnvConfig.tether_taut_slack)
TAUT_SLACK = 0.03


@dataclass(frozen=True)
class TetherLayout:
    """A named start lay of the chain: each tether joint's angle, rad (seven for the
    paper's chain, one per joint of another's)."""

    name: str
    start_angles: tuple[float, ...]
    description: str

    def __post_init__(self) -> None:
        a = np.asarray(self.start_angles, dtype=float)
        if a.ndim != 1 or len(a) < 1 or not np.all(np.isfinite(a)):
            raise ValueError(f"tether layout {self.name!r}: start_angles must be one "
                             f"finite angle in rad per tether joint, got "
                             f"{self.start_angles!r}")


def tether_axes(n: int) -> str:
    """The joint axes of an ``n``-link chain, joint 1 (at the outlet) first ("y" pitch,
    "z" yaw): the paper's z y y z z y z for 7; else, read from the torso end, the
    paper's sequence (z y z z y y z from the torso) repeated and cut at ``n``, so that the
    joints next to the robot stay the paper's and the links added or taken away are at
    the motor unit's end (8 links: z z y y z z y z; 6: y y z z y z). Our rule: the paper
    built one chain only."""
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ValueError(f"tether link count must be a positive int, got {n!r}")
    back = PAPER_AXES[::-1]
    return "".join(back[i % len(back)] for i in range(int(n)))[::-1]


def layout_for(layout: TetherLayout, axes: str) -> TetherLayout:
    """``layout`` (a lay of the paper's chain) for a chain of joint ``axes``: itself for
    the paper's axes; else every pitch joint at 0 and the yaw joints, counted from the
    torso end, at the paper lay's largest yaw angle a with the signs + - - + repeated
    (the paper lay's S-curve: its yaw joints 7, 5, 4, 1 at +a, -a, -a, +a), the one
    nearest the outlet at 0 where their count is odd, so that the angles sum to 0 (the
    torso faces as the outlet does, as in the paper's lay). Named "<name>/<axes>", not
    registered: ``TETHER_LAYOUTS`` holds lays of the paper's chain."""
    if axes == PAPER_AXES:
        return layout
    if len(layout.start_angles) != len(PAPER_AXES):
        raise ValueError(f"tether layout {layout.name!r} has {len(layout.start_angles)} "
                         f"angles: only a lay of the paper's {len(PAPER_AXES)}-joint chain "
                         f"can be carried to another chain")
    paper = np.asarray(layout.start_angles)
    amp = float(np.abs(paper[[i for i, x in enumerate(PAPER_AXES) if x == "z"]]).max())
    yaws = [i for i, x in enumerate(axes) if x == "z"][::-1]  # from the torso end
    angles = np.zeros(len(axes))
    for k, i in enumerate(yaws[:len(yaws) - len(yaws) % 2]):
        angles[i] = (1.0, -1.0, -1.0, 1.0)[k % 4] * amp
    return TetherLayout(
        f"{layout.name}/{axes}", tuple(float(x) for x in angles),
        f"{layout.name} carried to a {len(axes)}-link chain of axes {axes}: pitch joints "
        f"at 0, yaw joints from the torso end at +-{amp:.3f} rad in the signs + - - + "
        f"repeated (summing to 0)")


def joint_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """The model's tether joints, joint 1 first (rwd_joint_1, rwd_joint_2, ... while the
    model has them); () for a model without a tether."""
    n = 0
    while mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"rwd_joint_{n + 1}") >= 0:
        n += 1
    return names.rwd_joints(n)


def link_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """The model's tether links, link 1 (at the outlet) first."""
    return names.rwd_links(len(joint_names(model)))


def is_yaw(model: mujoco.MjModel) -> np.ndarray:
    """(n,) bool, which of the model's tether joints turn about z (lay the chain on the
    floor plane), read from the joint axes."""
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joint_names(model)]
    return np.array([abs(model.jnt_axis[j, 2]) > 0.5 for j in ids], dtype=bool)


# Joint axes z y y z z y z (rwd_env.model.RWD_IS_YAW): the yaw joints 1, 4, 5, 7 lay the
# chain on the floor plane; the pitch joints start at 0 (the chain at the outlet's height).
TETHER_LAYOUTS: dict[str, TetherLayout] = {
    layout.name: layout
    for layout in (
        TetherLayout("s_curve", (1.0, 0.0, 0.0, -1.0, -1.0, 0.0, 1.0),
                     "the first layout (issue 1): an S-curve with the yaw joints at +-1.0 "
                     "rad, outlet 0.99 m behind and 0.15 m right of the torso"),
        TetherLayout("s_curve_wide", (1.1, 0.0, 0.0, -1.1, -1.1, 0.0, 1.1),
                     "the S-curve folded to +-1.1 rad, outlet 0.92 m behind and 0.16 m "
                     "right: the most room (0.44 m against 0.36 m) of the layouts searched "
                     "whose open loop walks and that leave MIN_START_DRAW of start "
                     "randomisation (python -m rwd_env.experiments.floor_room room)"),
    )
}
DEFAULT_LAYOUT = "s_curve_wide"  # the floor task's, since issue 18


def get_layout(name: str) -> TetherLayout:
    """The layout named ``name``; ValueError naming it and the known ones otherwise."""
    if not isinstance(name, str) or name not in TETHER_LAYOUTS:
        raise ValueError(f"unknown tether_layout {name!r}; expected one of "
                         f"{sorted(TETHER_LAYOUTS)}")
    return TETHER_LAYOUTS[name]


def register_layout(layout: TetherLayout) -> TetherLayout:
    """Add ``layout`` to ``TETHER_LAYOUTS`` (an experiment's candidate); a name already
    taken by another lay is a ValueError."""
    have = TETHER_LAYOUTS.get(layout.name)
    if have is not None and have.start_angles != layout.start_angles:
        raise ValueError(f"tether layout {layout.name!r} exists with other start angles")
    TETHER_LAYOUTS[layout.name] = layout
    return layout


def fitted_layout(layout: TetherLayout, joint_range: float) -> TetherLayout:
    """``layout`` itself if its start fits +-(``joint_range`` - margin); else its angles
    scaled into that range, registered as "<name>@<range>" (the sweeps over the range)."""
    a = np.asarray(layout.start_angles)
    lim = joint_range - START_MARGIN
    top = float(np.abs(a).max())
    if top <= lim + 1e-12:
        return layout
    if lim <= 0:
        raise ValueError(f"joint range {joint_range} rad leaves no start lay")
    return register_layout(TetherLayout(
        f"{layout.name}@{joint_range:.3f}", tuple(float(x) for x in a * (lim / top)),
        f"{layout.name} scaled into a +-{joint_range:.3f} rad joint range"))


def check_range(layout: TetherLayout, joint_range: float) -> None:
    """ValueError naming ``layout`` if a start angle is not inside +-(range - margin)."""
    a = np.asarray(layout.start_angles)
    bad = np.flatnonzero(np.abs(a) > joint_range - START_MARGIN + 1e-12)
    if len(bad):
        raise ValueError(f"tether layout {layout.name!r} starts tether joint(s) "
                         f"{(bad + 1).tolist()} at {a[bad].tolist()} rad, outside the joint "
                         f"range +-{joint_range} rad less the {START_MARGIN} rad start margin")


def start_offsets(layout_angles: np.ndarray, draws: np.ndarray, draw_bound: float,
                  joint_range: float) -> np.ndarray:
    """Start-angle offsets (n,) rad drawn in +-``draw_bound``, each scaled down where its
    joint's start would otherwise leave +-(range - margin): by (range - margin - |start|)
    / draw_bound, so every start stays inside the range and the draws keep their shape
    and their mean (the layout's own lay)."""
    a = np.abs(np.asarray(layout_angles, dtype=float))
    d = np.asarray(draws, dtype=float)
    if draw_bound <= 0:
        return np.zeros_like(d)
    scale = np.clip((joint_range - START_MARGIN - a) / draw_bound, 0.0, 1.0)
    return d * scale


def randomised_start(home_angles: np.ndarray, draws: np.ndarray, ranges,
                     joint_range: float) -> np.ndarray:
    """The tether's start angles (n,) rad for the offsets ``draws`` that
    ``rwd_env.model.sample_params`` drew from ``ranges.rwd_start_angle``, scaled into the
    joint range by ``start_offsets``: what the env's randomised reset does."""
    iv = ranges.rwd_start_angle
    return np.asarray(home_angles, dtype=float) + start_offsets(
        home_angles, draws, max(abs(iv.low), abs(iv.high)), joint_range)


def chain_length(model: mujoco.MjModel) -> float:
    """m, the chain's length from its first link (joint 1, at the outlet) to the torso
    frame: the most the two can be apart; 0 for a model without a tether."""
    first = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, names.RWD_LINKS[0])
    if first < 0:
        return 0.0
    length, b = 0.0, _body(model, names.TORSO)
    while b != first:
        length += float(np.linalg.norm(model.body_pos[b]))
        b = model.body_parentid[b]
    return length


def _body(model: mujoco.MjModel, name: str) -> int:
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if i < 0:
        raise KeyError(f"model has no body named {name!r}")
    return i


def _rwd_qadr(model: mujoco.MjModel) -> np.ndarray:
    return np.array([model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]
                     for j in joint_names(model)], dtype=int)


def _key(model: mujoco.MjModel) -> int:
    k = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, names.HOME_KEY)
    if k < 0:
        raise KeyError(f"model has no keyframe named {names.HOME_KEY!r}")
    return k


def apply_layout(model: mujoco.MjModel, layout: TetherLayout) -> mujoco.MjModel:
    """Lay the floor model's chain as ``layout`` in place: the home keyframe's tether
    angles, and the motor unit moved so that the torso's home pose is the scene's. A
    layout equal to the scene's own is left untouched (bit for bit). ValueError naming
    the layout if its start violates a joint range or puts a link inside the robot."""
    qadr = _rwd_qadr(model)
    key = _key(model)
    if len(layout.start_angles) != len(qadr):
        raise ValueError(f"tether layout {layout.name!r} has {len(layout.start_angles)} "
                         f"angles for a chain of {len(qadr)} joints")
    rng_ = model.jnt_range[[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)
                            for j in joint_names(model)]]
    check_range(layout, float(np.min(rng_[:, 1])))
    angles = np.asarray(layout.start_angles, dtype=float)
    if not np.array_equal(model.key_qpos[key, qadr], angles):
        mu = _body(model, names.MOTOR_UNIT)
        if model.body_parentid[mu] != 0:
            raise KeyError("the motor unit must be a child of the world")
        torso = _body(model, names.TORSO)
        d = mujoco.MjData(model)
        d.qpos[:] = model.key_qpos[key]
        mujoco.mj_kinematics(model, d)
        ref_pos, ref_mat = d.xpos[torso].copy(), d.xmat[torso].reshape(3, 3).copy()
        # the torso's pose in the motor unit's frame with the new angles
        d.qpos[qadr] = angles
        mujoco.mj_kinematics(model, d)
        mu_mat = d.xmat[mu].reshape(3, 3)
        rel_mat = mu_mat.T @ d.xmat[torso].reshape(3, 3)
        rel_pos = mu_mat.T @ (d.xpos[torso] - d.xpos[mu])
        # motor unit pose so that (motor unit) o (rel) = (reference torso pose)
        new_mat = ref_mat @ rel_mat.T
        new_pos = ref_pos - new_mat @ rel_pos
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, new_mat.ravel())
        model.body_pos[mu] = new_pos
        model.body_quat[mu] = quat
        model.key_qpos[key, qadr] = angles
    _check_links_clear(model, layout)
    return model


def _check_links_clear(model: mujoco.MjModel, layout: TetherLayout) -> None:
    """ValueError if a tether link's geom overlaps a geom of the robot at home (the torso
    and the legs; the last link is fixed to the torso's rear and exempt)."""
    d = mujoco.MjData(model)
    d.qpos[:] = model.key_qpos[_key(model)]
    mujoco.mj_kinematics(model, d)
    torso = _body(model, names.TORSO)
    robot = [g for g in range(model.ngeom) if _descends(model, model.geom_bodyid[g], torso)]
    for ln in link_names(model)[:-1]:
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, ln)
        for r in robot:
            dist = mujoco.mj_geomDistance(model, d, g, r, 0.05, None)
            if dist < 0:
                raise ValueError(f"tether layout {layout.name!r} puts {ln} inside the robot "
                                 f"(geom {model.geom(r).name or r}, {dist * 1e3:.1f} mm deep)")


def _descends(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = model.body_parentid[body]
    return False


def _start_frame(model: mujoco.MjModel):
    """What the kinematic probes of the chain share: (the home lay's tether angles a0 (n,)
    rad, the joint ranges [(lo, hi)] * n, frame), where frame(a) gives the torso of the lay
    ``a`` in the start frame: (progress along the home heading m, lateral m (+ left),
    height change m, rotation from the home attitude (3, 3), the chain's slack m)."""
    m = model
    d = mujoco.MjData(m)
    qadr = _rwd_qadr(m)
    jids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joint_names(m)]
    bounds = [tuple(m.jnt_range[j]) for j in jids]
    torso, first = _body(m, names.TORSO), _body(m, names.RWD_LINKS[0])
    length = chain_length(m)
    q0 = m.key_qpos[_key(m)].copy()
    a0 = q0[qadr].copy()

    def pose(a):
        d.qpos[:] = q0
        d.qpos[qadr] = a
        mujoco.mj_kinematics(m, d)
        return d.xpos[torso].copy(), d.xmat[torso].reshape(3, 3).copy(), d.xpos[first].copy()

    p0, r0, _ = pose(a0)
    h = np.array([r0[0, 0], r0[1, 0]]) / np.hypot(r0[0, 0], r0[1, 0])

    def frame(a):
        p, r, f = pose(a)
        dp = p - p0
        prog = dp[0] * h[0] + dp[1] * h[1]
        lat = -dp[0] * h[1] + dp[1] * h[0]
        rel = r0.T @ r  # rotation from the start attitude
        slack = length - float(np.linalg.norm(p - f))
        return prog, lat, dp[2], rel, slack

    return a0, bounds, frame


def walking_room(model: mujoco.MjModel, taut_slack: float,
                 lateral: float = ROOM_LATERAL, starts: int = 8,
                 seed: int = 0) -> dict:
    """How far the torso can go along its start heading from the home pose before the
    chain is straight (slack below ``taut_slack``): the largest progress over tether
    angles inside the joint ranges with the torso at its start height, level, heading
    held and within ``lateral`` m of its start line. A kinematic bound (no dynamics):
    local optimisation (SLSQP) from the start lay and ``starts`` - 1 perturbed ones.

    Returns {"room_m", "angles_rad" (n,) at the best, "slack_m" there, "start_slack_m",
    "start_angles_rad", "feasible_starts"}."""
    from scipy.optimize import minimize

    a0, bounds, frame = _start_frame(model)

    cons = [
        {"type": "ineq", "fun": lambda a: lateral - abs(frame(a)[1])},
        {"type": "eq", "fun": lambda a: frame(a)[2]},  # height held
        {"type": "eq", "fun": lambda a: frame(a)[3][1, 0]},  # heading held
        {"type": "eq", "fun": lambda a: frame(a)[3][2, 0]},  # level: pitch
        {"type": "eq", "fun": lambda a: frame(a)[3][2, 1]},  # level: roll
        {"type": "ineq", "fun": lambda a: frame(a)[4] - taut_slack},
    ]
    rng = np.random.default_rng(seed)
    best = None
    feasible = 0
    for k in range(starts):
        x0 = a0 if k == 0 else np.clip(a0 + rng.uniform(-0.2, 0.2, len(a0)),
                                       [lo for lo, _ in bounds], [hi for _, hi in bounds])
        res = minimize(lambda a: -frame(a)[0], x0, method="SLSQP", bounds=bounds,
                       constraints=cons, options={"maxiter": 300, "ftol": 1e-10})
        prog, lat, dz, rel, slack = frame(res.x)
        ok = (abs(lat) <= lateral + 1e-6 and abs(dz) < 1e-5 and abs(rel[1, 0]) < 1e-5
              and abs(rel[2, 0]) < 1e-5 and abs(rel[2, 1]) < 1e-5 and slack >= taut_slack - 1e-6)
        if not ok:
            continue
        feasible += 1
        if best is None or prog > best[0]:
            best = (prog, res.x.copy(), slack)
    if best is None:
        raise RuntimeError("the room probe found no feasible lay of the chain")
    return {"room_m": float(best[0]), "angles_rad": best[1].tolist(),
            "slack_m": float(best[2]), "start_slack_m": float(frame(a0)[4]),
            "start_angles_rad": a0.tolist(), "feasible_starts": feasible}


def yaw_room(model: mujoco.MjModel, points, taut_slack: float, starts: int = 6,
             seed: int = 0) -> np.ndarray:
    """The torso headings the chain allows at floor points: for each point (x, y) m of
    ``points`` (n, 2), in the start frame (the torso's home position at the origin, +x its
    home heading), the least and the most torso yaw (rad, against the home heading) over
    tether angles inside the joint ranges with the torso there, at its home height, level,
    and the chain's slack at least ``taut_slack``. A kinematic bound like
    ``walking_room`` (no dynamics, no feet): a heading outside it cannot be reached at
    that point by any command unless the local search missed a lay; both ends were
    reached by a lay (one inside may still lie between two separate lays' reaches).
    Local optimisation (SLSQP) from the home lay, ``starts`` - 2 perturbed lays and the
    best lay of the previous point, then once more from the next point's best lay (a pass
    back): order ``points`` so that neighbours follow each other. The room counts every
    lay found, also one the chain would have to fold over into from the lay it lies in.

    Returns (n, 2) rad, (least, most); NaN for a point no start reached."""
    from scipy.optimize import minimize

    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
        raise ValueError(f"points must be finite (n, 2) m, got shape {np.shape(points)}")
    if not (isinstance(starts, int) and starts >= 2):
        raise ValueError(f"starts must be an int >= 2, got {starts!r}")
    a0, bounds, frame = _start_frame(model)
    lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
    rng = np.random.default_rng(seed)
    out = np.full((len(pts), 2), np.nan)
    lays: list[list] = [[None, None] for _ in pts]  # the best lay of each extreme
    kicks = [rng.uniform(-0.3, 0.3, len(a0)) for _ in range(starts - 2)]

    def solve(i: int, col: int, x0s) -> None:
        target, sign = pts[i], (1.0, -1.0)[col]
        cons = [{"type": "eq", "fun": lambda a: np.array(frame(a)[:2]) - target},
                {"type": "eq", "fun": lambda a: frame(a)[2]},  # height held
                {"type": "eq", "fun": lambda a: frame(a)[3][2, :2]},  # level
                {"type": "ineq", "fun": lambda a: frame(a)[4] - taut_slack}]
        for x0 in x0s:
            res = minimize(lambda a: sign * np.arctan2(*frame(a)[3][[1, 0], 0]), x0,
                           method="SLSQP", bounds=bounds, constraints=cons,
                           options={"maxiter": 200, "ftol": 1e-10})
            prog, lat, dz, rel, slack = frame(res.x)
            ok = (max(abs(prog - target[0]), abs(lat - target[1])) < 1e-5 and abs(dz) < 1e-5
                  and np.abs(rel[2, :2]).max() < 1e-5 and slack >= taut_slack - 1e-6
                  and np.all(res.x >= lo - 1e-9) and np.all(res.x <= hi + 1e-9))
            yaw = float(np.arctan2(rel[1, 0], rel[0, 0]))
            if ok and (np.isnan(out[i, col]) or sign * yaw < sign * out[i, col]):
                out[i, col], lays[i][col] = yaw, res.x.copy()

    # forward over the points from the home lay, its kicks and the previous point's lay
    # of the same extreme, then back from the next point's: a lay branch found at one
    # point is carried to its neighbours both ways
    for i in range(len(pts)):
        for col in (0, 1):
            prev = [lays[i - 1][col]] if i and lays[i - 1][col] is not None else []
            solve(i, col, [a0, *prev, *(np.clip(a0 + k, lo, hi) for k in kicks)])
    for i in range(len(pts) - 2, -1, -1):
        for col in (0, 1):
            if lays[i + 1][col] is not None:
                solve(i, col, [lays[i + 1][col]])
    return out
