"""The paper's open-loop gait pipeline (Sec. II-B, Eqs. 1-5, Fig. system).

target comb foot path -> IK -> (design optimisation, Eq. 3) -> stance leg on the ground
by IK, swing leg by coupling (Eq. 2), FK -> the two stance halves concatenated -> drive
wire series l -> time insertion under a drum speed limit -> periodic C2 spline -> time
scaling by the walking-scale command.

Units: m, rad, s. The paper's tendon Jacobians are in mm/rad; ``PAPER_*_DESIGN`` hold them
in m/rad. Joint convention: see ``rwd_env.kinematics``.

``python -m rwd_env.experiments.gait_figures --plot results/gait`` regenerates the figures
and ``gait.json``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize

from rwd_env import kinematics as kin
from rwd_env.params import DRUM_RADIUS, DRUM_SPEED_LIMIT, GROUND_DEPTH, LEG_LINK_LENGTH

WIRE_NAMES = ("left_1", "left_2", "right_1", "right_2")
MM = 1e-3  # m per mm, for the paper's mm/rad Jacobians
WALKING_SCALE_MAX = 10.0  # accepted (0, 10]; above it the drum limit is exceeded 10x
TURN_MAX = 2.0  # accepted [-2, 2]: past +-1 the inner side runs its cycle backward
PIVOT_TURN = 1.0  # the turn at which the inner side stands still (its amplitude is 0)


def _ro(a, dtype=float) -> np.ndarray:
    a = np.array(a, dtype=dtype)
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class GaitDesign:
    """Tendon Jacobians (2x2, m/rad) and tied-state joint angles (2, rad) of both legs."""

    G_front: np.ndarray
    G_back: np.ndarray
    q0_front: np.ndarray
    q0_back: np.ndarray

    def __post_init__(self) -> None:
        for name in ("G_front", "G_back"):
            object.__setattr__(self, name, _ro(kin.check_jacobian(getattr(self, name), name)))
        for name in ("q0_front", "q0_back"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (2,) or not np.all(np.isfinite(v)):
                raise ValueError(f"{name} must be 2 finite angles in rad, got {v!r}")
            object.__setattr__(self, name, _ro(v))

    def to_dict(self) -> dict:
        """JSON-ready dict (m/rad and rad)."""
        return {k: getattr(self, k).tolist() for k in ("G_front", "G_back", "q0_front", "q0_back")}

    @classmethod
    def from_dict(cls, d: dict) -> GaitDesign:
        """Inverse of ``to_dict``."""
        return cls(**{k: np.asarray(d[k]) for k in ("G_front", "G_back", "q0_front", "q0_back")})

    def wire_from_front(self, q_front: np.ndarray) -> np.ndarray:
        """Drive-wire displacement (..., 2) m from front-leg angles (Eq. 1)."""
        return kin.wire_displacement(self.G_front, q_front, self.q0_front)

    def wire_from_back(self, q_back: np.ndarray) -> np.ndarray:
        """Drive-wire displacement (..., 2) m from back-leg angles (Eq. 1)."""
        return kin.wire_displacement(self.G_back, q_back, self.q0_back)

    def back_from_front(self, q_front: np.ndarray) -> np.ndarray:
        """Back-leg angles coupled to front-leg angles (Eq. 2)."""
        return kin.couple(q_front, self.G_front, self.q0_front, self.G_back, self.q0_back)

    def front_from_back(self, q_back: np.ndarray) -> np.ndarray:
        """Front-leg angles coupled to back-leg angles (Eq. 2)."""
        return kin.couple(q_back, self.G_back, self.q0_back, self.G_front, self.q0_front)


# Eq. 5, the robot as built: the default everywhere.
PAPER_FINAL_DESIGN = GaitDesign(
    G_front=np.array([[35.0, 0.0], [7.5, -35.0]]) * MM,
    G_back=np.array([[-35.0, 0.0], [7.5, 35.0]]) * MM,
    q0_front=np.array([2.6, 1.0]),
    q0_back=np.array([1.7, 2.6]),
)
# Eq. 4, the optimiser's result in the paper.
PAPER_OPTIMISED_DESIGN = GaitDesign(
    G_front=np.array([[40.0, 0.0], [20.0, -40.0]]) * MM,
    G_back=np.array([[-40.0, 0.0], [-20.0, 40.0]]) * MM,
    q0_front=np.array([2.2, 1.9]),
    q0_back=np.array([2.2, 1.7]),
)


@dataclass(frozen=True)
class FootPathParams:
    """The comb-shaped target foot path (the paper's dimensions are not stated)."""

    stride_length: float = 0.050  # m; stance travel. The final design keeps the coupled
    # swing foot clear of the ground for strides up to ~60 mm centred under the shoulder.
    stride_center: float = 0.0  # m; stance midpoint, forward of the shoulder axis
    swing_height: float = 0.030  # m; comb tooth height above the ground
    ground_z: float = -GROUND_DEPTH  # m; ground plane relative to the shoulder axis
    n_samples: int = 50  # N: samples per phase (swing and stance each)
    branch_front: int = 1  # elbow branch (sign of q2) of the front-leg IK
    branch_back: int = 1  # elbow branch (sign of q2) of the back-leg IK
    # the leg the path is planned for (rwd_env.design.RobotDesign): link lengths, m
    thigh_length: float = LEG_LINK_LENGTH
    shank_length: float = LEG_LINK_LENGTH

    def __post_init__(self) -> None:
        kin.leg_lengths((self.thigh_length, self.shank_length))
        for name in ("stride_length", "swing_height"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0 < v < 0.25):
                raise ValueError(f"{name} must be in (0, 0.25) m, got {v}")
        for name in ("stride_center", "ground_z"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)}")
        if not -0.5 < self.ground_z < 0:
            raise ValueError(f"ground_z must be in (-0.5, 0) m, got {self.ground_z}")
        if not isinstance(self.n_samples, int) or self.n_samples < 4:
            raise ValueError(f"n_samples must be an int >= 4, got {self.n_samples!r}")
        for name in ("branch_front", "branch_back"):
            if getattr(self, name) not in kin.BRANCHES:
                raise ValueError(f"{name} must be +1 or -1, got {getattr(self, name)!r}")

    @property
    def lengths(self) -> tuple[float, float]:
        """(thigh, shank) m."""
        return (self.thigh_length, self.shank_length)


@dataclass(frozen=True)
class TimingParams:
    """Time insertion (Fig. system): no drum faster than ``drum_speed_limit``."""

    drum_radius: float = DRUM_RADIUS  # m; wire speed = drum speed * radius
    drum_speed_limit: float = DRUM_SPEED_LIMIT  # rad/s at the drum
    min_sample_dt: float = 0.02  # s; no sample shorter than one 50 Hz control period

    def __post_init__(self) -> None:
        for name in ("drum_radius", "drum_speed_limit", "min_sample_dt"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v}")


def stance_line(p: FootPathParams) -> np.ndarray:
    """(N, 2) stance foot path: along the ground from front to back of the stride."""
    x = np.linspace(p.stride_center + p.stride_length / 2, p.stride_center - p.stride_length / 2,
                    p.n_samples)
    return np.stack([x, np.full_like(x, p.ground_z)], axis=-1)


def swing_comb(p: FootPathParams) -> np.ndarray:
    """(N, 2) target swing path: straight up, forward at swing height, straight down."""
    back = p.stride_center - p.stride_length / 2
    front = p.stride_center + p.stride_length / 2
    h = p.swing_height
    total = 2 * h + p.stride_length
    # N samples strictly inside the tooth, evenly spaced in arc length
    s = (np.arange(p.n_samples) + 0.5) / p.n_samples * total
    x = np.where(s < h, back, np.where(s < h + p.stride_length, back + (s - h), front))
    z = np.where(
        s < h, p.ground_z + s,
        np.where(s < h + p.stride_length, p.ground_z + h, p.ground_z + (total - s)),
    )
    return np.stack([x, z], axis=-1)


def target_foot_paths(p: FootPathParams) -> tuple[np.ndarray, np.ndarray]:
    """Ideal (2N, 2) foot paths: front = stance then swing; back = swing then stance."""
    st, sw = stance_line(p), swing_comb(p)
    return np.concatenate([st, sw]), np.concatenate([sw, st])


def target_joint_sequences(p: FootPathParams) -> tuple[np.ndarray, np.ndarray]:
    """Q^f, Q^b (2N, 2) rad by IK of the target paths (Fig. target_joint_seq)."""
    ff, fb = target_foot_paths(p)
    return kin.ik(ff, p.branch_front, p.lengths), kin.ik(fb, p.branch_back, p.lengths)


# ---------------------------------------------------------------------------------
# Design optimisation, Eq. 3
# ---------------------------------------------------------------------------------
# Norm readings: the paper's optimum G^f = [[40, 0], [20, -40]] sits exactly on both
# bounds only if ||G||_2 is the Frobenius (entrywise 2-) norm, = 60, and ||G||_inf the
# largest absolute entry, = 40. The induced norms give 51.2 (spectral) and 60 (max row
# sum), which violate "> 60" and "< 40". So we read them entrywise, and as >= / <=
# (the optimum is on the boundary, which strict inequalities would exclude).
NORM_2_MIN = 60.0  # mm/rad, Frobenius norm lower bound (Eq. 3)
NORM_INF_MAX = 40.0  # mm/rad, largest |entry| upper bound (Eq. 3)


@dataclass(frozen=True)
class OptimisationResult:
    """Result of ``optimise_design``: the design and the Eq. 3 cost in mm^2."""

    design: GaitDesign
    cost_mm2: float
    signs: tuple[int, int, int, int]
    constraint_values: dict = field(default_factory=dict)


def _design_from_x(x: np.ndarray, signs) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    a, cf, cb = x[:3]
    sf1, sf2, sb1, sb2 = signs
    Gf = np.array([[sf1 * a, 0.0], [cf, sf2 * a]])
    Gb = np.array([[sb1 * a, 0.0], [cb, sb2 * a]])
    return Gf, Gb, x[3:5], x[5:7]


def eq3_cost(Gf_mm, Gb_mm, q0f, q0b, Qf, Qb) -> float:
    """Eq. 3 objective in mm^2: sum_i |G^f(Q^f_i - q0^f) - G^b(Q^b_i - q0^b)|^2."""
    r = (Qf - q0f) @ np.asarray(Gf_mm).T - (Qb - q0b) @ np.asarray(Gb_mm).T
    return float(np.sum(r * r))


def design_constraints(design: GaitDesign) -> dict:
    """Eq. 3 constraint values for a design (mm/rad), as read above."""
    out = {}
    for leg, G in (("front", design.G_front / MM), ("back", design.G_back / MM)):
        out[f"frobenius_{leg}"] = float(np.linalg.norm(G))
        out[f"max_abs_{leg}"] = float(np.abs(G).max())
        out[f"G01_{leg}"] = float(G[0, 1])
        out[f"diag_abs_diff_{leg}"] = float(abs(abs(G[0, 0]) - abs(G[1, 1])))
    out["G00_abs_diff"] = float(abs(abs(design.G_front[0, 0]) - abs(design.G_back[0, 0])) / MM)
    return out


def optimise_design(
    p: FootPathParams | None = None,
    q0_regulariser: float = 1e-3,
    n_starts: int = 3,
    diag_fixed: float | None = None,
) -> OptimisationResult:
    """Solve Eq. 3 with SLSQP over every sign pattern of the diagonal entries.

    Structure imposed exactly by the parametrisation: G(0,1) = 0, |G(0,0)| = |G(1,1)|,
    |G^f(0,0)| = |G^b(0,0)| (all four diagonal magnitudes equal ``a``). The cost fixes
    only G^f q0^f - G^b q0^b, so q0 has two free directions; a small regulariser pulls q0
    toward the mean of the target joint sequence (the middle of the stroke, where one
    would tie the wires) to make the answer unique.
    """
    p = p or FootPathParams()
    Qf, Qb = target_joint_sequences(p)
    mf, mb = Qf.mean(axis=0), Qb.mean(axis=0)

    def objective(x, signs):
        """Cost and its exact gradient in x = (a, cf, cb, q0f, q0b)."""
        Gf, Gb, q0f, q0b = _design_from_x(x, signs)
        df, db = Qf - q0f, Qb - q0b
        r = df @ Gf.T - db @ Gb.T  # (2N, 2) residuals
        sf1, sf2, sb1, sb2 = signs
        grad = np.empty(7)
        grad[0] = 2 * np.sum(r[:, 0] * (sf1 * df[:, 0] - sb1 * db[:, 0])
                             + r[:, 1] * (sf2 * df[:, 1] - sb2 * db[:, 1]))
        grad[1] = 2 * np.sum(r[:, 1] * df[:, 0])
        grad[2] = -2 * np.sum(r[:, 1] * db[:, 0])
        grad[3:5] = -2 * r.sum(axis=0) @ Gf + 2 * q0_regulariser * (q0f - mf)
        grad[5:7] = 2 * r.sum(axis=0) @ Gb + 2 * q0_regulariser * (q0b - mb)
        reg = q0_regulariser * (np.sum((q0f - mf) ** 2) + np.sum((q0b - mb) ** 2))
        return float(np.sum(r * r)) + reg, grad

    def norm_jac(k):
        def jac(x):
            g = np.zeros(7)
            g[0], g[k] = 4 * x[0], 2 * x[k]
            return g
        return jac

    cons = [
        {"type": "ineq", "fun": lambda x: 2 * x[0] ** 2 + x[1] ** 2 - NORM_2_MIN**2,
         "jac": norm_jac(1)},
        {"type": "ineq", "fun": lambda x: 2 * x[0] ** 2 + x[2] ** 2 - NORM_2_MIN**2,
         "jac": norm_jac(2)},
    ]
    a_bounds = (1.0, NORM_INF_MAX) if diag_fixed is None else (diag_fixed, diag_fixed)
    bounds = [a_bounds, (-NORM_INF_MAX, NORM_INF_MAX), (-NORM_INF_MAX, NORM_INF_MAX)]
    bounds += [(-2 * np.pi, 2 * np.pi)] * 4
    rng = np.random.default_rng(0)
    best = None
    for signs in itertools.product((1, -1), repeat=4):
        for _ in range(n_starts):
            a0 = rng.uniform(35, 40) if diag_fixed is None else diag_fixed
            x0 = np.concatenate([[a0], rng.uniform(-40, 40, 2), mf, mb])
            r = minimize(objective, x0, args=(signs,), jac=True, method="SLSQP",
                         bounds=bounds, constraints=cons, options={"maxiter": 500, "ftol": 1e-12})
            feas = all(c["fun"](r.x) >= -1e-6 for c in cons)
            if feas and (best is None or r.fun < best[0]):
                best = (r.fun, r.x, signs)
    if best is None:
        raise RuntimeError("Eq. 3 optimisation found no feasible design")
    _, x, signs = best
    Gf, Gb, q0f, q0b = _design_from_x(x, signs)
    design = GaitDesign(Gf * MM, Gb * MM, q0f, q0b)
    return OptimisationResult(design, eq3_cost(Gf, Gb, q0f, q0b, Qf, Qb), signs,
                              design_constraints(design))


# ---------------------------------------------------------------------------------
# The plan with a given design
# ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class GaitSamples:
    """One cycle of 2N samples: front stance half then back stance half (left side)."""

    q_front: np.ndarray  # (2N, 2) rad
    q_back: np.ndarray  # (2N, 2) rad
    foot_front: np.ndarray  # (2N, 2) m
    foot_back: np.ndarray  # (2N, 2) m
    wire: np.ndarray  # (2N, 2) m, left_1 and left_2 displacement
    front_in_stance: np.ndarray  # (2N,) bool


def stance_halves(design: GaitDesign, p: FootPathParams) -> GaitSamples:
    """Stance leg on the ground by IK, swing leg by coupling, concatenated (Fig. swing_calc)."""
    st = stance_line(p)
    qf_a = kin.ik(st, p.branch_front, p.lengths)
    qb_a = design.back_from_front(qf_a)
    qb_b = kin.ik(st, p.branch_back, p.lengths)
    qf_b = design.front_from_back(qb_b)
    qf = np.concatenate([qf_a, qf_b])
    qb = np.concatenate([qb_a, qb_b])
    wire = np.concatenate([design.wire_from_front(qf_a), design.wire_from_back(qb_b)])
    n = p.n_samples
    return GaitSamples(qf, qb, kin.fk(qf, p.lengths), kin.fk(qb, p.lengths), wire,
                       np.concatenate([np.ones(n, bool), np.zeros(n, bool)]))


def swing_clearance(samples: GaitSamples, p: FootPathParams) -> tuple[float, float]:
    """Minimum height (m) of the swing foot above the ground: (front swing, back swing)."""
    s = samples.front_in_stance
    return (float(samples.foot_front[~s, 1].min() - p.ground_z),
            float(samples.foot_back[s, 1].min() - p.ground_z))


def insert_time(wire: np.ndarray, t: TimingParams, n_half: int) -> np.ndarray:
    """Segment durations (2N,) s so that no drum exceeds the speed limit on any wire.

    ``wire`` is the left side's (2N, 2) cyclic series; the right side runs the same series
    half a cycle (``n_half`` samples) later, so each duration takes the worse of both and
    the durations stay symmetric under that shift.
    """
    dl = np.abs(np.roll(wire, -1, axis=0) - wire).max(axis=1)  # segment k: k -> k+1
    dl = np.maximum(dl, np.roll(dl, -n_half))
    return np.maximum(t.min_sample_dt, dl / (t.drum_radius * t.drum_speed_limit))


def _periodic_spline(times: np.ndarray, values: np.ndarray) -> CubicSpline:
    tk = np.concatenate([[0.0], np.cumsum(times)])
    vk = np.concatenate([values, values[:1]])
    return CubicSpline(tk, vk, bc_type="periodic", axis=0)


def subdivide(
    wire: np.ndarray, durations: np.ndarray, max_dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split segments longer than ``max_dt`` into equal linear pieces.

    The inserted time of a large jump (the hand-over between the two stance halves) gets
    intermediate samples on the straight line, so the spline follows the ramp instead of
    swinging far outside the planned wire range. Returns (wire', durations', frac) where
    ``frac`` is each new sample's position in the original sample index (k + fraction).
    """
    n = len(wire)
    pieces = np.maximum(1, np.ceil(durations / max_dt - 1e-9).astype(int))
    nxt = np.roll(wire, -1, axis=0)
    out_w, out_d, frac = [], [], []
    for k in range(n):
        m = pieces[k]
        u = np.arange(m)[:, None] / m
        out_w.append(wire[k] + u * (nxt[k] - wire[k]))
        out_d.append(np.full(m, durations[k] / m))
        frac.append(k + u[:, 0])
    return np.concatenate(out_w), np.concatenate(out_d), np.concatenate(frac)


def segment_peak_speed(sp: CubicSpline) -> np.ndarray:
    """Exact max |dl/dt| (m/s) of each spline segment over all wires.

    The velocity of a cubic piece is a quadratic, so its extremes are at the segment ends
    or at the vertex of the quadratic.
    """
    c = sp.c  # (4, nseg, ndim): c0 tau^3 + c1 tau^2 + c2 tau + c3
    h = np.diff(sp.x)[:, None]
    vel = lambda tau: 3 * c[0] * tau**2 + 2 * c[1] * tau + c[2]  # noqa: E731
    with np.errstate(divide="ignore", invalid="ignore"):
        tv = np.where(c[0] != 0, -c[1] / (3 * c[0]), 0.0)
    tv = np.clip(tv, 0.0, h)
    peak = np.maximum(np.abs(vel(0.0)), np.abs(vel(h)))
    return np.maximum(peak, np.abs(vel(tv))).max(axis=1)


def fit_timed_spline(
    wire: np.ndarray, durations: np.ndarray, t: TimingParams, max_iter: int = 100
) -> tuple[np.ndarray, CubicSpline]:
    """Periodic C2 spline through timed samples, segments stretched until it obeys the limit.

    A cubic through knots that respect the limit can still overshoot between them, so each
    segment whose spline speed exceeds the limit is lengthened by the excess and the spline
    refitted, until every segment is within the limit. The series must be symmetric under
    a shift by half its length (the right side's half-cycle offset).
    """
    n_half = len(wire) // 2
    d = np.asarray(durations, dtype=float).copy()
    vmax = t.drum_radius * t.drum_speed_limit  # m/s of wire
    for _ in range(max_iter):
        sp = _periodic_spline(d, wire)
        seg = segment_peak_speed(sp)
        seg = np.maximum(seg, np.roll(seg, -n_half))
        if seg.max() <= vmax * (1 + 1e-9):
            return d, sp
        d = np.where(seg > vmax, d * np.minimum(seg / vmax, 2.0) * 1.001, d)
    raise RuntimeError(f"time insertion did not converge in {max_iter} iterations")


@dataclass(frozen=True)
class GaitPlan:
    """One planned gait cycle and the continuous wire command.

    ``t`` (T,) s, sample times over one cycle from 0 (after time insertion and walking
    scale); ``wire_lengths`` (T, 4) m, drive-wire displacement from the tied state
    (l = G (q - q0), leg side: positive pays wire out) in ``wire_names`` order;
    ``q_front``, ``q_back`` (T, 2) rad and ``foot_front``, ``foot_back`` (T, 2) m of the
    left side; ``front_in_stance`` (T,) bool of the left side, True on the front-stance
    half's samples (the samples inserted in the hand-over ramps are False, as are the
    back-stance half's). The right side runs the same
    cycle half a period later (trot), with its own turn scaling.
    """

    t: np.ndarray
    period: float
    wire_names: tuple[str, ...]
    wire_lengths: np.ndarray
    q_front: np.ndarray
    q_back: np.ndarray
    foot_front: np.ndarray
    foot_back: np.ndarray
    front_in_stance: np.ndarray
    design: GaitDesign
    walking_scale: float
    turn: float
    side_scale: tuple[float, float]  # amplitude factor (left, right)
    wire_mean: np.ndarray  # (2,) m, cycle mean of left_1, left_2 (turn scaling pivot)
    foot_path: FootPathParams  # the target path (and the leg it is planned for)
    _spline: CubicSpline = field(repr=False)
    _base_period: float = field(repr=False)
    _g_inv: tuple[np.ndarray, np.ndarray] = field(repr=False)  # G^f^-1, G^b^-1

    def phase_at(self, t) -> np.ndarray:
        """Gait phase in [0, 1) of the left side at time(s) t s."""
        t = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(t)):
            raise ValueError(f"t must be finite, got {t!r}")
        return np.mod(t / self.period, 1.0)

    def side_time(self, tau, side: int, k: float | np.ndarray):
        """``side_time`` of this plan's base cycle."""
        return side_time(tau, side, k, self._base_period)

    def _side(self, tau, deriv: int) -> np.ndarray:
        if deriv == 0:
            return self._values(np.mod(tau, self._base_period))
        return self._spline(np.mod(tau, self._base_period), deriv)

    def _values(self, tau: np.ndarray) -> np.ndarray:
        """Spline value (..., 2) at times (...) in [0, base period): Horner on the PPoly
        coefficients, several times cheaper than a scipy call (the env's hot path); one
        formula for one time and for a batch, so both give the same bits."""
        tau = np.asarray(tau, dtype=float)
        x, c = self._spline.x, self._spline.c
        i = np.clip(np.searchsorted(x, tau, side="right") - 1, 0, len(x) - 2)
        h = (tau - x[i])[..., None]
        c = c[:, i, :]
        return ((c[0] * h + c[1]) * h + c[2]) * h + c[3]

    def wire_length_at(self, t) -> np.ndarray:
        """Drive-wire displacement (..., 4) m at time(s) t s; periodic in ``period``."""
        tau = self.phase_at(t) * self._base_period
        kl, kr = self.side_scale
        left = self._side(self.side_time(tau, 0, kl), 0)
        right = self._side(self.side_time(tau, 1, kr), 0)
        m = self.wire_mean
        return np.concatenate([m + abs(kl) * (left - m), m + abs(kr) * (right - m)], axis=-1)

    def wire_envelope(self, margin: float) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) (4,) m: the planned wire range widened by ``margin`` m, the clamp
        that the env, the export and the hardware runner all apply."""
        return self.wire_lengths.min(axis=0) - margin, self.wire_lengths.max(axis=0) + margin

    def joint_angles_from_wire(self, w: np.ndarray) -> np.ndarray:
        """Leg angles (..., 4, 2) rad for wire commands (..., 4) m through the inverse of
        Eq. 1 (no stretch); legs front_left, back_left, front_right, back_right."""
        d = self.design
        gf, gb = self._g_inv

        def solve(l: np.ndarray, g: np.ndarray) -> np.ndarray:
            # l @ g.T written out: the same bits for any batch shape (BLAS may not be)
            return np.stack([l[..., 0] * g[0, 0] + l[..., 1] * g[0, 1],
                             l[..., 0] * g[1, 0] + l[..., 1] * g[1, 1]], axis=-1)

        return np.stack([solve(w[..., :2], gf) + d.q0_front, solve(w[..., :2], gb) + d.q0_back,
                         solve(w[..., 2:], gf) + d.q0_front, solve(w[..., 2:], gb) + d.q0_back],
                        axis=-2)

    def joint_angles_at(self, t) -> np.ndarray:
        """Planned leg angles (..., 4, 2) rad at time(s) t, same leg order."""
        return self.joint_angles_from_wire(self.wire_length_at(t))

    def feet_at(self, t) -> np.ndarray:
        """Planned feet (..., 4, 2) m (x, z) relative to each shoulder, same leg order."""
        return self.feet_from_angles(self.joint_angles_at(t))

    def feet_from_angles(self, q: np.ndarray) -> np.ndarray:
        """Feet (..., 2) m (x, z) from each shoulder for leg angles (..., 2) rad, by the
        forward kinematics of the leg this plan is for."""
        return kin.fk(q, self.foot_path.lengths)

    @property
    def ground_z(self) -> float:
        """m, the planned ground plane relative to the shoulder axes."""
        return self.foot_path.ground_z

    def wire_velocity_at(self, t) -> np.ndarray:
        """Time derivative (..., 4) m/s of ``wire_length_at``."""
        tau = self.phase_at(t) * self._base_period
        s = self._base_period / self.period
        kl, kr = self.side_scale
        # run backward (k < 0) a side's time falls as t rises: d/dt = -|k| w' = k w'
        return s * np.concatenate([kl * self._side(self.side_time(tau, 0, kl), 1),
                                   kr * self._side(self.side_time(tau, 1, kr), 1)], axis=-1)


def side_time(tau, side: int, k, base_period: float) -> np.ndarray:
    """Base-cycle time(s) at which side ``side`` (0 left, 1 right) of amplitude factor
    ``k`` samples the left side's cycle (of ``base_period`` s) at base time(s) ``tau``:
    tau (left) or tau + half a period (right) run forward, and for k < 0 the same side's
    time mirrored about its front-stance half's middle, T/2 - (that time). Run backward, a
    side's front foot is in stance over the same half period as run forward, so the
    diagonal pair (front left with back right) still stands together: the trot holds and
    its stance feet push the body backward on that side."""
    fwd = np.asarray(tau, dtype=float) + 0.5 * base_period * side
    return np.where(np.asarray(k) < 0, 0.5 * base_period - fwd, fwd)


def turn_scales(turn):
    """(left, right) amplitude factors for a turn (or an array of turns) in [-2, 2]: only
    the inner side changes. Up to |turn| = 1 (``PIVOT_TURN``) its amplitude shrinks to 0
    (the inner side stands still: a pivot about it); past it the factor goes negative, the
    inner side running its cycle backward at amplitude |turn| - 1, up to a full cycle
    backward against the outer side's forward at |turn| = 2: a turn on the spot."""
    return 1.0 - np.maximum(turn, 0.0), 1.0 + np.minimum(turn, 0.0)


def open_loop_command(plan: GaitPlan, tau: float, turn: float) -> np.ndarray:
    """Open-loop wire command (4,) m at gait-clock time ``tau`` with a live turn input.

    ``plan`` is a turn-free plan; the turn scales the inner side's amplitude about its
    cycle mean, and past +-1 runs it backward, as in ``plan_gait``. The hardware runner
    calls this, the envs call ``open_loop_commands`` for a batch; both are one formula, so
    they command the same bits.
    """
    return open_loop_commands(plan, np.array([tau], dtype=float),
                              np.array([turn], dtype=float))[0]


def open_loop_commands(plan: GaitPlan, tau: np.ndarray, turn: np.ndarray,
                       wire: np.ndarray | None = None) -> np.ndarray:
    """Open-loop wire commands (n, 4) m at gait-clock times ``tau`` (n,) s with turn
    inputs ``turn`` (n,) in [-2, 2]; a zero turn gives ``plan.wire_length_at`` exactly.
    ``wire``: ``plan.wire_length_at(tau)`` if the caller has it already (a turn past +-1
    samples the plan's cycle at the inner side's backward time instead, ``side_time``)."""
    w = plan.wire_length_at(tau) if wire is None else wire
    turn = np.asarray(turn, dtype=float)
    if not turn.any():
        return w
    kl, kr = turn_scales(np.asarray(turn, dtype=float))
    if (np.abs(turn) > PIVOT_TURN).any():  # the inner side's wires at its backward time
        w = np.array(w, dtype=float)
        tb = plan.phase_at(np.asarray(tau, dtype=float)) * plan._base_period
        for side, k in ((0, kl), (1, kr)):
            rev = np.flatnonzero(k < 0)
            w[rev, 2 * side:2 * side + 2] = plan._side(plan.side_time(tb[rev], side, -1.0), 0)
    k = np.abs(np.stack([kl, kl, kr, kr], axis=-1))
    m = np.tile(plan.wire_mean, 2)
    return np.where((turn == 0.0)[:, None], w, m + k * (w - m))


def _check_scalar(name: str, v, lo: float, hi: float, lo_open: bool) -> float:
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {v!r}") from None
    ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and v <= hi
    if not ok:
        br = "(" if lo_open else "["
        raise ValueError(f"{name} = {v} is outside the accepted range {br}{lo}, {hi}]")
    return v


def plan_gait(
    design: GaitDesign = PAPER_FINAL_DESIGN,
    walking_scale: float = 1.0,
    turn: float = 0.0,
    foot_path: FootPathParams | None = None,
    timing: TimingParams | None = None,
) -> GaitPlan:
    """The paper's open-loop plan for ``design``.

    ``walking_scale`` s in (0, 10] divides the period by s (the drum limit holds at s <= 1).
    ``turn`` in [-2, 2]: positive turns left by shrinking the left side's wire amplitude
    about its cycle mean by (1 - turn); negative shrinks the right side by (1 + turn).
    Past +-1 the inner side runs its cycle backward at amplitude |turn| - 1 (``turn_scales``;
    +-2 turns on the spot). Only the inner side changes, and run backward it takes the
    same wire values, so every command stays inside the turn-free plan's envelope.
    """
    walking_scale = _check_scalar("walking_scale", walking_scale, 0.0, WALKING_SCALE_MAX, True)
    turn = _check_scalar("turn", turn, -TURN_MAX, TURN_MAX, False)
    if not isinstance(design, GaitDesign):
        raise ValueError(f"design must be a GaitDesign, got {type(design).__name__}")
    p = foot_path or FootPathParams()
    tp = timing or TimingParams()
    s = stance_halves(design, p)
    d0 = insert_time(s.wire, tp, p.n_samples)
    wire, d, frac = subdivide(s.wire, d0, 5 * tp.min_sample_dt)
    d, sp = fit_timed_spline(wire, d, tp)
    base_period = float(d.sum())
    t_knots = np.concatenate([[0.0], np.cumsum(d)[:-1]])
    side = turn_scales(turn)
    mean = s.wire.mean(axis=0)
    # each side at its own time (side_time: run backward past a turn of +-1)
    left = wire if side[0] >= 0 else sp(np.mod(side_time(t_knots, 0, side[0], base_period),
                                               base_period))
    right = sp(np.mod(side_time(t_knots, 1, side[1], base_period), base_period))
    wl = np.concatenate([mean + abs(side[0]) * (left - mean),
                         mean + abs(side[1]) * (right - mean)], axis=1)
    # joint angles of every knot from its wire displacement (inverse of Eq. 1)
    qf = kin.joint_angles(design.G_front, wire, design.q0_front)
    qb = kin.joint_angles(design.G_back, wire, design.q0_back)
    src = np.floor(frac).astype(int)
    exact = frac == src
    qf[exact], qb[exact] = s.q_front[src[exact]], s.q_back[src[exact]]
    return GaitPlan(
        t=_ro(t_knots / walking_scale),
        period=base_period / walking_scale,
        wire_names=WIRE_NAMES,
        wire_lengths=_ro(wl),
        q_front=_ro(qf),
        q_back=_ro(qb),
        foot_front=_ro(kin.fk(qf, p.lengths)),
        foot_back=_ro(kin.fk(qb, p.lengths)),
        front_in_stance=_ro(s.front_in_stance[src] & exact, bool),
        design=design,
        walking_scale=walking_scale,
        turn=turn,
        side_scale=side,
        wire_mean=_ro(mean),
        foot_path=p,
        _spline=sp,
        _base_period=base_period,
        _g_inv=(np.linalg.inv(design.G_front), np.linalg.inv(design.G_back)),
    )


def rest_pose(plan: GaitPlan) -> np.ndarray:
    """The wire command (4,) m of a four-foot rest: on each side the wire pair that puts
    the front and the back foot at one height, as far below the shoulders as the coupling
    lets both go (the same pair on both sides, so the torso rests level).

    No gait pose has four feet down: the two legs of a side share their two wires
    (``GaitDesign.back_from_front``), and wherever one foot stands on the planned ground
    the other is above it by at least this pose's height over that ground (3.9 cm for the
    paper's design), so the gait always stands on one diagonal pair and a robot halted in any gait
    pose tips. At this pose the torso sits that much lower on all four feet. Solved on the
    plan's kinematics (no wire stretch); raises ValueError if the design has no such pose
    within +-0.06 m of wire.
    """
    from scipy.optimize import brentq, minimize_scalar

    def heights(w1, w2) -> tuple[np.ndarray, np.ndarray]:  # (front z, back z), broadcast
        w1, w2 = np.broadcast_arrays(np.asarray(w1, dtype=float), np.asarray(w2, dtype=float))
        q = plan.joint_angles_from_wire(np.stack([w1, w2, w1, w2], axis=-1))
        f = plan.feet_from_angles(q)
        return f[..., 0, 1], f[..., 1, 1]

    grid = np.linspace(-0.06, 0.06, 241)

    def level(w1: float) -> float | None:
        """w2 (m) that puts both feet at one height for this w1, None if none (or several)."""
        gap = np.subtract(*heights(w1, grid))
        k = np.flatnonzero(np.isfinite(gap[:-1]) & np.isfinite(gap[1:])
                           & (np.sign(gap[:-1]) != np.sign(gap[1:])))
        if len(k) != 1:
            return None
        return brentq(lambda w2: float(np.subtract(*heights(w1, w2))), grid[k[0]],
                      grid[k[0] + 1], xtol=1e-12)

    def depth(w1: float) -> float:  # the level feet's height (m, negative below), to minimise
        w2 = level(w1)
        return np.inf if w2 is None else float(heights(w1, w2)[0])

    coarse = np.linspace(-0.06, 0.06, 61)
    z = np.array([depth(w) for w in coarse])
    if not np.isfinite(z).any():
        raise ValueError("this design has no wire pair that puts both feet of a side at one "
                         "height within +-0.06 m of wire")
    k = int(np.argmin(z))
    lo, hi = coarse[max(k - 1, 0)], coarse[min(k + 1, len(coarse) - 1)]
    w1 = float(minimize_scalar(depth, bounds=(lo, hi), method="bounded",
                               options={"xatol": 1e-7}).x)
    w2 = level(w1)
    return np.array([w1, w2, w1, w2])


def rest_feet(plan: GaitPlan, wire: np.ndarray) -> np.ndarray:
    """Feet (..., 4, 2) m (x, z) from each shoulder at wire commands ``wire`` (..., 4) m, by
    the plan's kinematics (no stretch); legs front_left, back_left, front_right, back_right."""
    return plan.feet_from_angles(plan.joint_angles_from_wire(np.asarray(wire, dtype=float)))
