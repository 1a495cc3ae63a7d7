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
from sph_slip import analysis, analytic

DECKS = pathlib.Path(__file__).parent / "decks"
COMMON = EXAMPLES / "common" / "ellipse_channel.lmp"
TC = EXAMPLES / "taylor_couette" / "in.taylor_couette"
R1, R2, OMEGA = 0.5, 1.0, 1.0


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
    perr = analysis.swirl_profile_error(
        wd / "profile.dump", R1, R2,
        lambda r: analytic.taylor_couette_velocity(r, R1, R2, OMEGA, Ls * R1, form))
    return torque / exact - 1.0, perr


# measured at R1/dx = 5 / 10 (torque error; binned profile error):
#   0.1 gradient  -1.7% / -0.67%; 3.3% / 0.66%
#   1   gradient  -3.1% / -1.6%;  5.3% / 0.93%
#   1   traction  +0.4% / -0.46%; 3.4% / 0.87%
# (L = 10 R1 is left out: its traction torque goes from +17% to 0.0%, a
# cancellation a bound would not test)
@pytest.mark.parametrize("Ls,form", [(0.1, "gradient"), (1.0, "gradient"), (1.0, "traction")])
def test_taylor_couette_with_inner_slip(tmp_path, Ls, form):
    """Circular Couette flow, inner cylinder R1 = 0.5 spinning at Omega = 1
    with slip length Ls R1, no-slip container R2 = 1: at R1/dx = 10 the torque
    on the inner cylinder is within 2.5% of -4 pi eta B and the binned
    velocity profile within 1.7% (RMS); from R1/dx = 5 to 10 the profile
    error at least halves (observed order >= 1). At L = R1 the forms predict
    torques 1.375 : 1 (gradient : traction): each run is more than 20% from
    the other form's torque, so the test tells them apart."""
    e5, p5 = _taylor_couette(tmp_path, 5, Ls, form)
    e10, p10 = _taylor_couette(tmp_path, 10, Ls, form)
    assert abs(e10) < 0.025, (e5, e10)
    assert p10 < 0.017, (p5, p10)
    assert p10 < 0.5 * p5, (p5, p10)
    if Ls == 1.0:
        other = "traction" if form == "gradient" else "gradient"
        ratio = analytic.taylor_couette_B(R1, R2, OMEGA, R1, form) / analytic.taylor_couette_B(
            R1, R2, OMEGA, R1, other)
        assert abs((1 + e10) * ratio - 1) > 0.2, (e10, ratio)


# measured (b/dx = 5, slip L = a/2, the last half turn of t <= 3.5): the
# torques on the body and on the container cancel to 0.52% (gradient) and
# 0.90% (traction) of the body torque; without slip 0.49% / 0.78%; the slip
# part of the torque correction is 16% (gradient) and 25% (traction) of it
@pytest.mark.parametrize("form", ["gradient", "traction"])
def test_ellipse_with_slip_spinning_in_a_container_balances_torque(tmp_path, form):
    """A 2:1 ellipse (a = 0.5, b/dx = 5) held spinning at Omega = 1 with
    slip length a/2 inside a resting no-slip container R = 1: over a half turn
    (the period of the flow) the fluid's angular momentum returns, so the
    torque on the body (pair torque minus eta times the circulation, whose
    slip part comes from the slip fix's mean slip velocity) and the torque on
    the container (its pair torque; no slip, at rest: no correction) cancel.
    Within 2% of the body torque: an error of 10% in the slip estimate
    (2.5% of the torque) fails."""
    run_lmp(TC, tmp_path, {"res": 10, "alpha": 2.0, "Ls": 0.5, "navier": form, "tend": 3.5})
    d = np.loadtxt(tmp_path / "tc.dat", comments="#")
    assert np.all(np.isfinite(d))
    last = d[:, 0] >= 3.5 - np.pi / 2 - 1e-9
    Tb, Tw = d[last, 2].mean(), d[last, 3].mean()
    assert Tb < 0 and Tw > 0
    assert abs(Tb + Tw) < 0.02 * abs(Tb), (Tb, Tw)


# measured (R/dx = 5, walls at 10 R): 0.953 (gradient), 1.001 (traction)
# of the unbounded value at L = R; no slip 1.023 (walls and images raise it)
@pytest.mark.parametrize("form", ["gradient", "traction"])
def test_spinning_cylinder_with_slip(tmp_path, form):
    """A cylinder (R = 0.5, R/dx = 5) held at Omega = 0.1 with slip length
    L = R between walls at 10 R: the torque is within 7% of the unbounded
    analytic -4 pi eta Omega R^2/(1 + k L/R) of its form (k = 1 gradient,
    k = 2 traction; the confinement adds about +2%, the discretisation of the
    gradient form -5% at this resolution) and more than 25% from the other
    form's (the forms differ by 1.5 times)."""
    run_lmp(DECKS / "in.cylinder_spin", tmp_path,
            {"common": COMMON, "Le": 1.0, "beta": 10, "Lfac": 20, "slip_opts": f"navier {form}"})
    d = np.loadtxt(tmp_path / "spin.dat", comments="#")
    t, W, T = d[:, 0], d[:, 1], d[:, 2]
    assert np.all(np.isfinite(d))
    assert abs(W[t > 2].mean() / 0.1 - 1) < 1e-3
    ratio = T[t > 2.0].mean() / analytic.spinning_cylinder_torque(R1, 0.1, R1, 1.0, form)
    assert abs(ratio - 1) < 0.07, ratio
    other = "traction" if form == "gradient" else "gradient"
    assert abs(T[t > 2.0].mean() / analytic.spinning_cylinder_torque(R1, 0.1, R1, 1.0, other) - 1) > 0.25


# measured (R/dx = 5, L = R): Omega = -0.0018 (gradient, analytic 0),
# -0.0982 (traction, analytic -0.1); L = 0.1 R: -0.0898 / -0.0996
@pytest.mark.parametrize("form", ["gradient", "traction"])
def test_free_cylinder_with_slip_in_shear(tmp_path, form):
    """A free cylinder (R = 0.5, R/dx = 5) with slip length L = R at the
    centre of Couette flow (gamma = 0.2, walls at 10 R): the strain part of
    the flow exerts no torque on a circle, so the fluid at the surface turns
    at -gamma/2. With the traction form the body turns with it; with the
    gradient form rigid co-rotation is not free of slip (du_t/dn = Omega)
    and the body turns at -gamma/2 (1 - L/R) = 0. Within 4% of gamma/2 of
    the analytic rate; the two forms differ by gamma/2, 25 times that."""
    run_lmp(DECKS / "in.cylinder_couette", tmp_path,
            {"common": COMMON, "beta": 10, "Lfac": 20, "U": 1.0, "tend": 3.0, "Le": 1.0,
             "slip_opts": f"navier {form}"})
    d = np.loadtxt(tmp_path / "traj.dat", comments="#")
    t, Y, W = d[:, 0], d[:, 2], d[:, 3]
    assert np.all(np.isfinite(d))
    expected = analytic.free_cylinder_rotation(0.2, R1, R1, form)
    assert abs(W[t >= 1.5].mean() - expected) < 0.04 * 0.1, (W[t >= 1.5].mean(), expected)
    assert np.abs(Y).max() < 1e-6 * 5.0
