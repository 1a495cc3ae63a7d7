"""The torque of a body with slip, and the two forms of the Navier condition
of fix sph/slip on a curved surface (navier gradient, METHOD.md's form and
the default, and navier traction), against analytic solutions
(sph_slip.analytic; derivations in doc/validation_curved_slip.rst).

Tolerances come from the measured errors of doc/validation_curved_slip.rst
(body-fitted bands, R/dx = 5 and 10) with a margin of about 1.5 times the
largest measured error in each group: a loss of accuracy by a factor of two
fails."""
import pathlib

import numpy as np
import pytest

from conftest import EXAMPLES, run_lmp
from sph_slip import analytic

DECKS = pathlib.Path(__file__).parent / "decks"
COMMON = EXAMPLES / "common" / "ellipse_channel.lmp"
TC = EXAMPLES / "taylor_couette" / "in.taylor_couette"
R1, R2, OMEGA = 0.5, 1.0, 1.0


def _dump_columns(path):
    lines = path.read_text().split("ITEM: ATOMS")[-1].strip().splitlines()[1:]
    return np.array([[float(v) for v in s.split()] for s in lines]).T


def _taylor_couette(tmp_path, res, Ls, form):
    wd = tmp_path / f"res{res}"
    wd.mkdir()
    run_lmp(TC, wd, {"res": res, "Ls": Ls, "navier": form})
    d = np.loadtxt(wd / "tc.dat", comments="#")
    t, T = d[:, 0], d[:, 2]
    assert np.all(np.isfinite(d))
    torque = T[t >= 1.0].mean()
    exact = -4 * np.pi * analytic.taylor_couette_B(R1, R2, OMEGA, Ls * R1, form)
    # the profile averaged in 10 radial bins (removes the particles' scatter)
    x, y, vx, vy = _dump_columns(wd / "profile.dump")
    r = np.hypot(x, y)
    ut = (-vx * y + vy * x) / r
    edges = np.linspace(R1, R2, 11)
    k = np.clip(np.digitize(r, edges) - 1, 0, 9)
    rb = np.array([r[k == i].mean() for i in range(10)])
    ub = np.array([ut[k == i].mean() for i in range(10)])
    ue = analytic.taylor_couette_velocity(rb, R1, R2, OMEGA, Ls * R1, form)
    perr = np.sqrt(np.mean((ub - ue) ** 2) / np.mean(ue ** 2))
    return torque / exact - 1.0, perr


# measured at R1/dx = 5 / 10 (torque error; binned profile error):
#   0.1 gradient  -1.7% / -0.7%;  3.3% / 0.66%
#   1   gradient  -3.2% / -1.6%;  5.3% / 0.93%
#   1   traction  +0.2% / -0.55%; 3.4% / 0.87%
#   10  traction  +17%  /  0.0%;  21%  / 1.1%
@pytest.mark.parametrize("Ls,form", [(0.1, "gradient"), (1.0, "gradient"), (1.0, "traction"),
                                     (10.0, "traction")])
def test_taylor_couette_with_inner_slip(tmp_path, Ls, form):
    """Circular Couette flow, inner cylinder R1 = 0.5 spinning at Omega = 1
    with slip length Ls R1, no-slip container R2 = 1: at R1/dx = 10 the torque
    on the inner cylinder is within 2.5% of -4 pi eta B and the binned
    velocity profile within 1.7% (RMS); from R1/dx = 5 to 10 the profile
    error at least halves (observed order >= 1)."""
    e5, p5 = _taylor_couette(tmp_path, 5, Ls, form)
    e10, p10 = _taylor_couette(tmp_path, 10, Ls, form)
    assert abs(e10) < 0.025, (e5, e10)
    assert p10 < 0.017, (p5, p10)
    assert p10 < 0.5 * p5, (p5, p10)


def test_taylor_couette_forms_differ_as_predicted(tmp_path):
    """At L = R1 the two forms predict torques 1.33 : 1 (gradient : traction);
    each run matches its own form within 2.5% and the other's not within 20%,
    so the test tells the forms apart."""
    res = {}
    for form in ("gradient", "traction"):
        wd = tmp_path / form
        wd.mkdir()
        run_lmp(TC, wd, {"res": 10, "Ls": 1.0, "navier": form})
        d = np.loadtxt(wd / "tc.dat", comments="#")
        res[form] = d[d[:, 0] >= 1.0, 2].mean()
    ex = {f: -4 * np.pi * analytic.taylor_couette_B(R1, R2, OMEGA, R1, f) for f in res}
    for f in res:
        other = "traction" if f == "gradient" else "gradient"
        assert abs(res[f] / ex[f] - 1) < 0.025, (f, res[f], ex[f])
        assert abs(res[f] / ex[other] - 1) > 0.2, (f, res[f], ex[other])


# measured (R/dx = 5, walls at 10 R): 0.953 (gradient), 0.9996 (traction)
# of the unbounded value at L = R; no slip 1.023 (walls and images raise it)
@pytest.mark.parametrize("form", ["gradient", "traction"])
def test_spinning_cylinder_with_slip(tmp_path, form):
    """A cylinder (R = 0.5, R/dx = 5) held at Omega = 0.1 with slip length
    L = R between walls at 10 R: the torque is within 7% of the unbounded
    analytic -4 pi eta Omega R^2/(1 + k L/R) of its form (k = 1 gradient,
    k = 2 traction)."""
    run_lmp(DECKS / "in.cylinder_spin", tmp_path,
            {"common": COMMON, "Le": 1.0, "beta": 10, "Lfac": 20, "slip_opts": f"navier {form}"})
    d = np.loadtxt(tmp_path / "spin.dat", comments="#")
    t, W, T = d[:, 0], d[:, 1], d[:, 2]
    assert np.all(np.isfinite(d))
    assert abs(W[t > 2].mean() / 0.1 - 1) < 1e-3
    ratio = T[t > 2.0].mean() / analytic.spinning_cylinder_torque(R1, 0.1, R1, 1.0, form)
    assert abs(ratio - 1) < 0.07, ratio


# measured (R/dx = 5, L = R): Omega = -0.0015 (gradient, analytic 0),
# -0.0978 (traction, analytic -0.1); L = 0.1 R: -0.0897 / -0.0995
@pytest.mark.parametrize("form", ["gradient", "traction"])
def test_free_cylinder_with_slip_in_shear(tmp_path, form):
    """A free cylinder (R = 0.5, R/dx = 5) with slip length L = R at the
    centre of Couette flow (gamma = 0.2, walls at 10 R): the strain part of
    the flow exerts no torque on a circle, so the fluid at the surface turns
    at -gamma/2. With the traction form the body turns with it; with the
    gradient form rigid co-rotation is not free of slip (du_t/dn = Omega) and the body turns at
    -gamma/2 (1 - L/R) = 0. Within 4% of gamma/2 of the analytic rate; the
    two forms differ by gamma/2, 25 times that."""
    run_lmp(DECKS / "in.cylinder_couette", tmp_path,
            {"common": COMMON, "beta": 10, "Lfac": 20, "U": 1.0, "tend": 3.0, "Le": 1.0,
             "slip_opts": f"navier {form}"})
    d = np.loadtxt(tmp_path / "traj.dat", comments="#")
    t, Y, W = d[:, 0], d[:, 2], d[:, 3]
    assert np.all(np.isfinite(d))
    expected = analytic.free_cylinder_rotation(0.2, R1, R1, form)
    assert abs(W[t >= 1.5].mean() - expected) < 0.04 * 0.1, (W[t >= 1.5].mean(), expected)
    assert np.abs(Y).max() < 1e-6 * 5.0
