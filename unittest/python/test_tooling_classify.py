"""sph_slip.classify on synthetic body time series (no LAMMPS)."""
import math

import numpy as np
import pytest

from sph_slip.classify import classify, classify_traj

T = np.linspace(0.0, 40.0, 4001)
D = 0.7                      # half width (beta 1.4, a = 0.5)
B = 0.25                     # minor semi-axis


def series(y, theta, omega=None, gap_lower=None, gap_upper=None, rep=None):
    y = np.broadcast_to(np.asarray(y, float), T.shape)
    theta = np.broadcast_to(np.asarray(theta, float), T.shape)
    if omega is None:
        omega = np.gradient(theta, T)
    # gaps of a body of half-height B at Y (wall at -d, +d) unless given
    gl = (y * D + D - B) if gap_lower is None else np.broadcast_to(gap_lower, T.shape)
    gu = (D - y * D - B) if gap_upper is None else np.broadcast_to(gap_upper, T.shape)
    return dict(t=T, y=y, theta=theta, omega=omega, gap_lower=gl, gap_upper=gu, repulsion=rep)


def test_lying():
    """Centreline, theta oscillating about 0 with period 4: lying, period 4."""
    c = classify(**series(0.002 * np.sin(2 * math.pi * T / 4), 0.1 * np.sin(2 * math.pi * T / 4)))
    assert c.motion == "lying"
    assert c.period == pytest.approx(4.0, rel=1e-2) and c.period_resolved
    assert abs(c.y_eq) < 1e-3 and abs(c.theta_mean) < 1e-2


def test_standing():
    """Centreline, theta oscillating about pi/2 (+ one earlier full turn): standing."""
    th = 3 * math.pi / 2 + 0.2 * np.sin(2 * math.pi * T / 5)
    c = classify(**series(0.0, th))
    assert c.motion == "standing"
    assert c.period == pytest.approx(5.0, rel=1e-2)
    assert abs(abs(c.theta_mean) - math.pi / 2) < 1e-2


def test_tumbling():
    """Off-centre, theta advancing by pi every 3 time units: tumbling, period 3."""
    th = math.pi * T / 3 + 0.3 * np.sin(2 * math.pi * T / 3)
    c = classify(**series(0.3 + 0.02 * np.sin(2 * math.pi * T / 3), th))
    assert c.motion == "tumbling"
    assert c.period == pytest.approx(3.0, rel=1e-2) and c.period_resolved
    assert c.y_eq == pytest.approx(0.3, abs=5e-3)


def test_tumbling_clockwise_full_turn_option():
    """Negative rotation; with turn_angle = 2 pi the period doubles."""
    th = -math.pi * T / 3
    s = series(-0.3, th)
    assert classify(**s).period == pytest.approx(3.0, rel=1e-2)
    c = classify(**s, turn_angle=2 * math.pi)
    assert c.motion == "tumbling" and c.period == pytest.approx(6.0, rel=1e-2)


def test_rolling():
    """Full turns while the gap to the lower wall stays below the contact gap."""
    th = -math.pi * T / 6
    c = classify(**series(-0.6, th, gap_lower=0.02 + 0.01 * np.sin(T)))
    assert c.motion == "rolling"
    assert c.period == pytest.approx(6.0, rel=1e-2)
    assert c.contact_fraction == 1.0


def test_rolling_by_repulsion_flag():
    """The repulsion flag alone counts as contact."""
    rep = np.ones_like(T)
    c = classify(**series(-0.5, math.pi * T / 6, rep=rep))
    assert c.motion == "rolling"


def test_leaning():
    """Fixed tilt against a wall, in contact, no rotation: leaning, infinite period."""
    c = classify(**series(-0.62, -0.4, gap_lower=0.01, rep=np.ones_like(T)))
    assert c.motion == "leaning"
    assert math.isinf(c.period) and c.to_dict()["period"] is None
    assert c.theta_mean == pytest.approx(-0.4)


def test_inclined():
    """Off-centre, small fixed negative angle, no contact: inclined at Y/d 0.4."""
    noise = 1e-4 * np.sin(37 * T)
    c = classify(**series(0.4 + noise, -0.08 + noise, omega=37e-4 * np.cos(37 * T)))
    assert c.motion == "inclined"
    assert c.y_eq == pytest.approx(0.4, abs=1e-4)
    assert c.theta_mean == pytest.approx(-0.08, abs=1e-3)
    assert math.isinf(c.period)


def test_off_centre_swing_is_not_inclined():
    """Off the centreline, no rotation, no contact, but theta swinging by 60
    deg (period 10) about 1 rad: not METHOD.md's inclined (a fixed angle),
    so 'oscillating', with the swing's period; the same body swinging by
    0.1 rad (the tolerance) is inclined, by 0.11 rad oscillating."""
    c = classify(**series(0.1 + 0.1 * np.sin(2 * math.pi * T / 10),
                          1.0 + math.radians(60) * np.sin(2 * math.pi * T / 10)))
    assert c.motion == "oscillating"
    assert c.period == pytest.approx(10.0, rel=1e-2) and c.period_resolved
    assert c.theta_amplitude == pytest.approx(math.radians(60), rel=1e-3)
    for amp, motion in ((0.0999, "inclined"), (0.11, "oscillating")):
        c = classify(**series(0.2, -0.1 + amp * np.sin(2 * math.pi * T / 10)))
        assert c.motion == motion, (amp, c.motion)


def test_boundary_slow_tumbling_vs_inclined():
    """Slow tumbling with a period (pi/0.02 ~ 157) far longer than the 20-unit
    window: less than a turn, but Omega keeps one sign and theta drifts by
    0.4 rad, so it is tumbling with an extrapolated (unresolved) period. The
    same body held at a fixed angle with Omega jittering about zero is
    inclined. Slower still (drift below drift_min) it counts as inclined:
    the documented resolution limit of a finite window."""
    slow = classify(**series(0.4, -0.3 + 0.02 * T, omega=np.full_like(T, 0.02)))
    assert slow.motion == "tumbling"
    assert not slow.period_resolved
    assert slow.period == pytest.approx(math.pi / 0.02, rel=1e-6)
    assert slow.turns < 1

    fixed = classify(**series(0.4, -0.3 + 1e-4 * np.sin(T), omega=1e-4 * np.cos(T)))
    assert fixed.motion == "inclined"

    slower = classify(**series(0.4, -0.3 + 0.005 * T, omega=np.full_like(T, 0.005)))
    assert slower.motion == "inclined"   # 0.1 rad drift < drift_min 0.2
    assert classify(**series(0.4, -0.3 + 0.005 * T, omega=np.full_like(T, 0.005)),
                    drift_min=0.05).motion == "tumbling"


def test_boundary_lying_vs_inclined_by_centre_tolerance():
    """Y/d 0.03 counts as on the centreline (tol 0.05), 0.08 does not."""
    th = 0.05 * np.sin(2 * math.pi * T / 4)
    assert classify(**series(0.03, th)).motion == "lying"
    assert classify(**series(0.08, th)).motion == "inclined"


def test_tail_ignores_transient():
    """A transient of full turns in the first half does not count."""
    th = np.where(T < 15, math.pi * T / 3, math.pi * 5)
    c = classify(**series(0.4, th))
    assert c.motion == "inclined"


def test_unknown_threshold_rejected():
    with pytest.raises(TypeError):
        classify(**series(0.0, 0.0), gap=1.0)


def test_classify_traj_file(tmp_path):
    """Reads the traj.dat layout of in.ellipse (header, duplicated t = 0 row)."""
    th = math.pi * T / 3
    rows = np.column_stack([T, 2 + T, np.full_like(T, 0.3), th, np.ones_like(T), 0 * T,
                            np.full_like(T, math.pi / 3), np.full_like(T, 0.6), np.full_like(T, 0.2),
                            0 * T])
    rows = np.vstack([rows[:1], rows])
    p = tmp_path / "traj.dat"
    np.savetxt(p, rows, header="time X/d Y/d theta U V Omega gap_lower gap_upper repulsion")
    c = classify_traj(p)
    assert c.motion == "tumbling" and c.period == pytest.approx(3.0, rel=1e-2)
    d = c.to_dict()
    assert d["motion"] == "tumbling" and isinstance(d["thresholds"], dict)
