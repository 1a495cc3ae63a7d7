"""Motion classification of the rigid ellipse (METHOD.md section 5).

Input: the body time series written by examples/ellipse/in.ellipse (traj.dat):
time, X/d, Y/d, theta (rad, unwrapped), U, V, Omega, gap_lower, gap_upper
(lengths, units 2a = 1), repulsion flag. Only the last part of the series
(``tail``, default the last half in time) is used, so the start-up transient
is ignored.

Decision rules and thresholds (all keyword arguments of :func:`classify`):

1. Wall contact: a sample is "in contact" when the repulsion flag is set or
   the smaller of the two gaps is below ``gap_contact`` (default 0.05, i.e.
   0.1 a). ``contact_fraction`` = fraction of tail samples in contact.
2. Rotation through full turns: the ellipse is symmetric under a rotation by
   pi, so one "turn" is ``turn_angle`` = pi by default (pass 2 pi for full
   geometric turns). The body rotates when |theta(end) - theta(start)| over
   the tail is at least ``turn_angle``.
   Slow rotation that does not complete a turn within the tail (the boundary
   between slow tumbling and inclined): it still counts as rotating when
   Omega keeps one sign on at least ``drift_sign_fraction`` (0.9) of the tail
   samples and theta drifts by at least ``drift_min`` (0.2 rad) over the tail;
   the period is then extrapolated as turn_angle / |mean Omega| and
   ``period_resolved`` is False. Slower drift than that is taken as a
   non-rotating state: run longer to resolve it.
3. Rotating: ``rolling`` when contact_fraction >= ``contact_most`` (0.5,
   "in contact for most of its period"), otherwise ``tumbling``.
   Period: mean interval between successive crossings of multiples of
   turn_angle by theta (at least two crossings), else the extrapolation above.
4. Not rotating:
   - ``leaning`` when contact_fraction >= contact_most (fixed tilt against a
     wall, infinite period);
   - on the centreline (|<Y/d>| < ``y_centre_tol``, 0.05) it oscillates:
     ``lying`` when the mean orientation, folded into (-pi/2, pi/2], has
     |theta| < pi/4 (major axis about the flow), ``standing`` otherwise
     (minor axis about the flow); the period is the mean interval between
     upward crossings of the mean theta (None/inf if fewer than two);
   - off the centreline: ``inclined`` when the angle is fixed (the folded
     theta's amplitude at most ``angle_fixed_tol``, 0.1 rad; theta_mean
     reports the tilt, usually small and negative), else ``oscillating``:
     an off-centre swing that none of METHOD.md's six types describes (a
     transient that has not settled in the window, or a state of its own;
     the period as for lying and standing).

Equilibrium position ``y_eq``: time average (trapezoidal) of Y/d over the tail.
"""
from dataclasses import dataclass, asdict, field
import math

import numpy as np

_trapz = getattr(np, "trapezoid", None) or np.trapz

MOTION_TYPES = ("lying", "standing", "tumbling", "leaning", "rolling", "inclined")
# what the classifier may also say: an off-centre swing (not a METHOD.md type)
OTHER_TYPES = ("oscillating",)
ALL_TYPES = MOTION_TYPES + OTHER_TYPES

DEFAULTS = dict(tail=0.5, gap_contact=0.05, turn_angle=math.pi, contact_most=0.5,
                drift_min=0.2, drift_sign_fraction=0.9, y_centre_tol=0.05, angle_fixed_tol=0.1)


@dataclass
class Classification:
    motion: str
    period: float            # inf for a non-periodic (steady) state
    period_resolved: bool    # False: extrapolated or undetermined
    y_eq: float              # time-averaged Y/d over the tail
    y_amplitude: float       # (max - min)/2 of Y/d over the tail
    theta_mean: float        # folded into (-pi/2, pi/2] when not rotating
    theta_amplitude: float
    omega_mean: float
    contact_fraction: float
    min_gap: float
    turns: float             # |delta theta| / turn_angle over the tail
    t_window: tuple = field(default=(0.0, 0.0))
    thresholds: dict = field(default_factory=dict)

    def to_dict(self):
        """JSON-safe dict (inf/nan become None)."""
        out = asdict(self)
        for k, v in out.items():
            if isinstance(v, float) and not math.isfinite(v):
                out[k] = None
        out["t_window"] = list(self.t_window)
        return out


def _time_mean(t, y):
    if len(t) < 2 or t[-1] == t[0]:
        return float(np.mean(y))
    return float(_trapz(y, t) / (t[-1] - t[0]))


def _crossing_times(t, f, level):
    """Times where f crosses `level` upwards (linear interpolation)."""
    g = f - level
    idx = np.nonzero((g[:-1] < 0) & (g[1:] >= 0))[0]
    return t[idx] - g[idx] * (t[idx + 1] - t[idx]) / (g[idx + 1] - g[idx])


def _fold(theta):
    """Orientation modulo pi, in (-pi/2, pi/2]."""
    return -((-np.asarray(theta) + math.pi / 2) % math.pi - math.pi / 2)


def classify(t, y, theta, omega, gap_lower, gap_upper, repulsion=None, **kw):
    """Classify a body time series; see the module docstring for the rules."""
    unknown = set(kw) - set(DEFAULTS)
    if unknown:
        raise TypeError(f"unknown threshold(s): {sorted(unknown)}")
    p = dict(DEFAULTS, **kw)
    t = np.asarray(t, float)
    arrs = [np.asarray(a, float) for a in (y, theta, omega, gap_lower, gap_upper)]
    rep = np.zeros_like(t) if repulsion is None else np.asarray(repulsion, float)
    if len(t) < 3:
        raise ValueError("need at least 3 samples")
    # drop repeated time stamps (the deck prints t = 0 twice)
    keep = np.concatenate([[True], np.diff(t) > 0])
    t, rep = t[keep], rep[keep]
    y, theta, omega, gl, gu = (a[keep] for a in arrs)
    t0 = t[-1] - p["tail"] * (t[-1] - t[0])
    w = t >= t0
    t, y, theta, omega, gl, gu, rep = (a[w] for a in (t, y, theta, omega, gl, gu, rep))

    gap = np.minimum(gl, gu)
    contact = (rep > 0) | (gap < p["gap_contact"])
    cfrac = float(np.mean(contact))
    turn = p["turn_angle"]
    dtheta = float(theta[-1] - theta[0])
    turns = abs(dtheta) / turn
    omega_mean = _time_mean(t, omega)
    y_eq = _time_mean(t, y)
    y_amp = float(np.ptp(y) / 2)

    sign_frac = max(np.mean(omega > 0), np.mean(omega < 0))
    full = turns >= 1.0
    slow = (not full) and abs(dtheta) >= p["drift_min"] and sign_frac >= p["drift_sign_fraction"]

    if full or slow:
        motion = "rolling" if cfrac >= p["contact_most"] else "tumbling"
        sgn = 1.0 if dtheta > 0 else -1.0
        k0 = math.ceil(sgn * theta[0] / turn)
        k1 = math.floor(sgn * theta[-1] / turn)
        cross = [np.interp(k * turn, sgn * theta, t) for k in range(k0, k1 + 1)] if full else []
        if len(cross) >= 2:
            period, resolved = float(np.mean(np.diff(cross))), True
        else:
            period = turn / abs(omega_mean) if omega_mean != 0 else math.inf
            resolved = False
        th_mean = float(np.mean(theta))
        th_amp = float(np.ptp(theta) / 2)
    else:
        folded = np.unwrap(2 * _fold(theta)) / 2       # continuous, modulo pi
        th_mean = float(_fold(_time_mean(t, folded)))
        th_amp = float(np.ptp(folded) / 2)
        if cfrac >= p["contact_most"]:
            motion, period, resolved = "leaning", math.inf, True
        elif abs(y_eq) >= p["y_centre_tol"] and th_amp <= p["angle_fixed_tol"]:
            motion, period, resolved = "inclined", math.inf, True
        else:
            if abs(y_eq) < p["y_centre_tol"]:
                motion = "lying" if abs(th_mean) < math.pi / 4 else "standing"
            else:
                motion = "oscillating"
            up = _crossing_times(t, folded, _time_mean(t, folded))
            if len(up) >= 2:
                period, resolved = float(np.mean(np.diff(up))), True
            else:
                period, resolved = math.inf, False

    return Classification(motion=motion, period=period, period_resolved=resolved, y_eq=y_eq,
                          y_amplitude=y_amp, theta_mean=th_mean, theta_amplitude=th_amp,
                          omega_mean=omega_mean, contact_fraction=cfrac, min_gap=float(gap.min()),
                          turns=turns, t_window=(float(t[0]), float(t[-1])), thresholds=p)


def load_traj(path):
    """traj.dat of in.ellipse as a dict of columns (wall_sph, the flag of the
    body-wall SPH interaction, only in files that have it)."""
    d = np.loadtxt(path, comments="#", ndmin=2)
    names = ("time", "X", "Y", "theta", "U", "V", "Omega", "gap_lower", "gap_upper", "repulsion",
             "wall_sph")
    return {n: d[:, i] for i, n in enumerate(names[:d.shape[1]])}


def classify_traj(path, **kw):
    """Classify the traj.dat written by examples/ellipse/in.ellipse."""
    c = load_traj(path)
    return classify(c["time"], c["Y"], c["theta"], c["Omega"], c["gap_lower"], c["gap_upper"],
                    c["repulsion"], **kw)
