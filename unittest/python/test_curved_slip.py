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


def _spin_torque_ratio(wd, res, form):
    """Torque of the held cylinder (L = R) over the unbounded analytic of its
    form; R/dx = 10 runs on 2 ranks to t = 1.5 (steady from t = 1 on)."""
    wd.mkdir()
    tend, t0, np_ = (3.0, 2.0, 1) if res == 5 else (1.5, 1.0, 2)
    run_lmp(DECKS / "in.cylinder_spin", wd,
            {"common": COMMON, "Le": 1.0, "beta": 10, "Lfac": 20, "res": res, "tend": tend,
             "slip_opts": f"navier {form}"}, np=np_)
    d = np.loadtxt(wd / "spin.dat", comments="#")
    t, W, T = d[:, 0], d[:, 1], d[:, 2]
    assert np.all(np.isfinite(d))
    assert abs(W[t > t0].mean() / 0.1 - 1) < 1e-3
    return T[t > t0].mean() / analytic.spinning_cylinder_torque(R1, 0.1, R1, 1.0, form)


# measured (walls at 10 R, L = R), torque over the unbounded analytic:
#   gradient 0.953 (R/dx 5), 0.977 (R/dx 10, 2 ranks): errors 4.7%, 2.3%, order 1.0
#   traction 1.001, 1.006: at the level of the confinement (no slip: 1.023)
@pytest.mark.parametrize("form", ["gradient", "traction"])
def test_spinning_cylinder_with_slip(tmp_path, form):
    """A cylinder (R = 0.5) held at Omega = 0.1 with slip length L = R
    between walls at 10 R, at R/dx = 5 and 10: the torque is within 7% (R/dx
    5) and 3.5% (R/dx 10) of the unbounded analytic -4 pi eta Omega R^2/(1 +
    k L/R) of its form (k = 1 gradient, k = 2 traction; the confinement adds
    about +2%), and more than 25% from the other form's (the forms differ by
    1.5 times). The gradient form's discretisation error (5% at R/dx 5) at
    least shrinks by 0.7 (observed order >= 0.5; the boundary treatment is
    first order); the traction form's is below the confinement's, so no order
    is asserted for it."""
    r5 = _spin_torque_ratio(tmp_path / "res5", 5, form)
    r10 = _spin_torque_ratio(tmp_path / "res10", 10, form)
    assert abs(r5 - 1) < 0.07, (r5, r10)
    assert abs(r10 - 1) < 0.035, (r5, r10)
    if form == "gradient":
        assert abs(r10 - 1) < 0.7 * abs(r5 - 1), (r5, r10)
    other = "traction" if form == "gradient" else "gradient"
    k = analytic.spinning_cylinder_torque(R1, 0.1, R1, 1.0, form) / analytic.spinning_cylinder_torque(
        R1, 0.1, R1, 1.0, other)
    assert abs(r10 * k - 1) > 0.25, (r10, k)


def _free_rotation(wd, res, Le, form, tend, t0):
    wd.mkdir()
    run_lmp(DECKS / "in.cylinder_couette", wd,
            {"common": COMMON, "beta": 10, "Lfac": 20, "U": 1.0, "tend": tend, "Le": Le,
             "res": res, "slip_opts": f"navier {form}"}, np=1 if res == 5 else 2)
    d = np.loadtxt(wd / "traj.dat", comments="#")
    t, Y, W = d[:, 0], d[:, 2], d[:, 3]
    assert np.all(np.isfinite(d))
    # at the centreline the lateral force vanishes by symmetry: on 1 rank the
    # body stays put to round-off (bound 5e-6 as before); on 2 ranks the
    # summation order breaks the mirror symmetry (measured |Y| <= 2.3e-5 at
    # R/dx 10): well below a spacing
    bound = 5e-6 if res == 5 else 2e-3 * R1 / res
    assert np.abs(Y).max() < bound, np.abs(Y).max()
    return W[t >= t0].mean()


# measured (gamma = 0.2, walls at 10 R), Omega against the analytic:
#   L = R    gradient -0.0018 (R/dx 5), -0.00031 (R/dx 10, 2 ranks) vs 0: order 2.5
#            traction -0.0982, -0.0993 vs -0.1: errors 0.0018, 0.0007, order 1.4
@pytest.mark.parametrize("form", ["gradient", "traction"])
def test_free_cylinder_with_slip_in_shear(tmp_path, form):
    """A free cylinder (R = 0.5) with slip length L = R at the centre of
    Couette flow (gamma = 0.2, walls at 10 R), at R/dx = 5 and 10: the strain
    part of the flow exerts no torque on a circle, so the fluid at the surface
    turns at -gamma/2. With the traction form the body turns with it; with the
    gradient form rigid co-rotation is not free of slip (du_t/dn = Omega) and
    the body turns at -gamma/2 (1 - L/R) = 0. Within 4% of gamma/2 at R/dx 5
    and 2% at R/dx 10; the error at least shrinks by 0.7 (observed order >=
    0.5); the two forms differ by gamma/2, 25 times the coarse tolerance."""
    expected = analytic.free_cylinder_rotation(0.2, R1, R1, form)
    e5 = abs(_free_rotation(tmp_path / "res5", 5, 1.0, form, 3.0, 1.5) - expected)
    e10 = abs(_free_rotation(tmp_path / "res10", 10, 1.0, form, 2.0, 1.0) - expected)
    assert e5 < 0.04 * 0.1, (e5, e10)
    assert e10 < 0.02 * 0.1, (e5, e10)
    assert e10 < 0.7 * e5, (e5, e10)


# measured (R/dx = 5), Omega against the analytic:
#   L = 0.1 R  gradient -0.08976 vs -0.09, traction -0.09959 vs -0.1 (t >= 1.5 of 3)
#   L = 10 R   gradient +0.852 vs +0.9, traction -0.0921 vs -0.1 (t >= 3 of 8)
@pytest.mark.parametrize("Le,form", [(0.1, "gradient"), (0.1, "traction"),
                                     (10.0, "gradient"), (10.0, "traction")])
def test_free_cylinder_rotation_over_slip_lengths(tmp_path, Le, form):
    """The free cylinder of the test above (R/dx = 5) at L = 0.1 R and 10 R.
    L = 0.1 R: within 4% of gamma/2 of the analytic rate, as at L = R. L = 10
    R: the body couples to the fluid through a torque 1 + 2 L/R = 21 times
    (traction; 11 gradient) weaker than without slip, and a torque error of a
    fixed size moves its rate by that many times more: within 12% of the
    analytic rate (measured 5.3% gradient, 7.9% traction); the gradient form
    turns the body backwards at -gamma/2 (1 - L/R) = +0.9, which tells the
    forms apart by 10 times."""
    expected = analytic.free_cylinder_rotation(0.2, R1, Le * R1, form)
    tend, t0 = (3.0, 1.5) if Le < 1 else (8.0, 3.0)
    W = _free_rotation(tmp_path / "run", 5, Le, form, tend, t0)
    if Le < 1:
        assert abs(W - expected) < 0.04 * 0.1, (W, expected)
    else:
        assert abs(W / expected - 1) < 0.12, (W, expected)
