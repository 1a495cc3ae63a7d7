"""fix rigid/ellipse: torques on a circular cylinder (a = b = R = 0.5)
between walls at y = +-2.5 (d = 5 R), b/dx = 5."""
import pathlib

import numpy as np

from conftest import EXAMPLES, run_lmp

DECKS = pathlib.Path(__file__).parent / "decks"
COMMON = EXAMPLES / "common" / "ellipse_channel.lmp"
R, ETA = 0.5, 1.0


def test_rotating_cylinder_torque(tmp_path):
    """Held at Omega = 0.1 (rho_s 1e6) in quiescent fluid: the steady torque
    against the unbounded Stokes value -4 pi eta R^2 Omega. Walls at 5 R and
    periodic images at 10 R only raise it (by a few percent); below it by at
    most the 3% of the discretisation."""
    run_lmp(DECKS / "in.cylinder_spin", tmp_path, {"common": COMMON})
    d = np.loadtxt(tmp_path / "spin.dat", comments="#")
    t, W, T = d[:, 0], d[:, 1], d[:, 2]
    assert np.all(np.isfinite(d))
    late = t > 2.0
    assert abs(W[late].mean() / 0.1 - 1) < 1e-3  # the heavy body keeps its spin
    ratio = T[late].mean() / (-4 * np.pi * ETA * R ** 2 * 0.1)
    assert 0.97 <= ratio <= 1.10, ratio


FLAGSHIP = EXAMPLES / "ellipse" / "in.ellipse"


def _traj(path):
    return np.loadtxt(path, comments="#")


def test_trajectory_serial_equals_two_ranks(tmp_path):
    """The flagship deck (beta 1.4, b/dx 5) with the ellipse crossing the
    periodic boundary, which is also the boundary between the two ranks'
    sub-domains: the trajectory (X, Y, theta, U, V, Omega every 100 steps)
    agrees on 1 and 2 ranks to 1e-8 relative over 2000 steps, and X is
    continuous (unwrapped) through the crossing."""
    vars_ = {"common": COMMON, "X0": 6.14, "Y0": 0.1, "theta0": 20.0, "tend": 0.625,
             "traj": "traj.dat"}  # dt = 3.125e-4: 2000 steps
    runs = []
    for np_ in (1, 2):
        wd = tmp_path / f"np{np_}"
        wd.mkdir()
        run_lmp(FLAGSHIP, wd, vars_, np=np_)
        runs.append(_traj(wd / "traj.dat"))
    a, b = runs
    assert a.shape == b.shape and a.shape[0] >= 20
    d = 0.7
    X = a[:, 1] * d
    assert X[0] + 0.5 < 5.0 < X[-1] + 0.5  # the leading tip crossed x = Lx = 5
    assert np.all(np.diff(X) >= 0) and np.abs(np.diff(X)).max() < 0.1  # continuous
    for col in range(1, 7):
        scale = np.abs(a[:, col]).max()
        assert np.abs(a[:, col] - b[:, col]).max() <= 1e-8 * max(scale, 1e-12), col


def test_restart_continues_body_state(tmp_path):
    """run 2N == run N, write_restart | read_restart (fixes redefined), run N:
    the body state (X, Y, theta, U, V, Omega) agrees to 1e-12 of its scale
    (the restart carries the body state, its accelerations and the fluid's)."""
    deck = DECKS / "in.restart_ellipse"
    outs = {m: run_lmp(deck, tmp_path, {"mode": m, "common": COMMON}) for m in ("full", "write", "read")}
    body = {m: np.array([float(v) for v in o.split("BODY")[-1].split()[:6]]) for m, o in outs.items()}
    full, cont, half = body["full"], body["read"], body["write"]
    assert np.abs(full - half).max() > 1e-3  # the body moved in the second half
    scale = np.array([2.0, 0.7, 1.0, 1.0, 1.0, 1.0])  # box, half width, rad, U0, U0, U0/a
    assert np.all(np.abs(full - cont) <= 1e-12 * scale), (full - cont)


def test_free_cylinder_turns_at_half_the_shear_rate(tmp_path):
    """A free circular cylinder (R = 0.5, R/dx = 5) at the centre of plane
    Couette flow (gamma = 0.2, particle Reynolds number gamma R^2/nu = 0.05),
    walls at 10 R, periodic length 20 R, the fluid started on the linear
    profile: Omega = -gamma/2 within 3% (issue spec; Stokes value for an
    unbounded shear, the confinement by walls and images is under 1%
    at these distances), and it stays on the centreline and in place."""
    out = run_lmp(DECKS / "in.cylinder_couette", tmp_path,
                  {"common": COMMON, "beta": 10, "Lfac": 20, "U": 1.0, "tend": 2.0})
    gamma = float(out.split("shear rate")[-1].split()[0])
    assert abs(gamma - 0.2) < 1e-12
    d = _traj(tmp_path / "traj.dat")
    t, X, Y, W = d[:, 0], d[:, 1], d[:, 2], d[:, 3]
    assert np.all(np.isfinite(d))
    late = t >= 1.0
    ratio = W[late].mean() / (-gamma / 2)
    assert abs(ratio - 1) < 0.03, ratio
    assert np.abs(Y).max() < 1e-6 * 5.0
    assert np.abs(X - X[0]).max() < 1e-6 * 5.0
