"""The formulas that the tests, bench and study scripts share, held once in
python/sph_slip (analytic.py, kernels.py), against closed forms written out
here."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from sph_slip import analytic, kernels

# ---------------------------------------------------------------- Jeffery
# Jeffery, G. B. (1922), "The motion of ellipsoidal particles immersed in a
# viscous fluid", Proc. R. Soc. Lond. A 102, 161-179: a torque-free ellipse
# of semi-axes a, b in simple shear u = gamma y (Stokes flow) turns, in the
# plane, as tan(theta) = -(b/a) tan(omega t) from theta = 0 at t = 0, with
# omega = gamma a b / (a^2 + b^2), i.e. the period of a full turn
# T = 2 pi (a/b + b/a) / gamma. The rate is the derivative of that orbit.


def closed_form_theta(t, gamma, a, b):
    """theta(t) = -arctan((b/a) tan(omega t)), continued through the poles."""
    w = gamma * a * b / (a * a + b * b)
    ph = w * np.asarray(t, float)
    k = np.floor(ph / math.pi + 0.5)                 # branch of tan
    return -(np.arctan(b / a * np.tan(ph - k * math.pi)) + k * math.pi)


@pytest.mark.parametrize("a,b,gamma", [(0.5, 0.25, 0.36), (1.0, 0.2, 1.0), (0.3, 0.3, 2.0)])
def test_jeffery_rate_is_the_derivative_of_the_closed_form_orbit(a, b, gamma):
    t = np.linspace(0.0, 40.0, 4001)
    th = closed_form_theta(t, gamma, a, b)
    h = 1e-5
    num = (closed_form_theta(t + h, gamma, a, b) - closed_form_theta(t - h, gamma, a, b)) / (2 * h)
    rate = analytic.jeffery_rate(th, gamma, a, b)
    assert np.abs(rate - num).max() <= 1e-7 * gamma
    assert np.all(rate < 0)                               # clockwise for gamma > 0
    # the extremes: -gamma b^2/(a^2+b^2) along the flow, -gamma a^2/(a^2+b^2) across it
    assert analytic.jeffery_rate(0.0, gamma, a, b) == pytest.approx(-gamma * b * b / (a * a + b * b),
                                                                    rel=1e-15)
    assert analytic.jeffery_rate(math.pi / 2, gamma, a, b) == pytest.approx(
        -gamma * a * a / (a * a + b * b), rel=1e-15)
    # the angle of sph_slip follows the same orbit (unwrapped)
    assert np.abs(analytic.jeffery_angle(t, gamma, a, b) - th).max() < 1e-12
    # also sampled coarsely and at single times (the branch from the closed
    # form, not from neighbouring samples): 0.6 T and every 0.45 T to 4 T
    T = analytic.jeffery_period(gamma, a, b)
    coarse = np.arange(0.0, 4 * T, 0.45 * T)
    assert np.abs(analytic.jeffery_angle(coarse, gamma, a, b)
                  - closed_form_theta(coarse, gamma, a, b)).max() < 1e-12
    assert float(analytic.jeffery_angle(0.6 * T, gamma, a, b)) == pytest.approx(
        float(closed_form_theta(np.array([0.6 * T]), gamma, a, b)[0]), abs=1e-12)


@pytest.mark.parametrize("a,b,gamma", [(0.5, 0.25, 0.36), (1.0, 0.2, 1.0), (0.3, 0.3, 2.0)])
def test_jeffery_period(a, b, gamma):
    T = analytic.jeffery_period(gamma, a, b)
    assert T == pytest.approx(2 * math.pi * (a / b + b / a) / gamma, rel=1e-15)
    # a half turn takes T/2: int_0^pi dtheta / |Omega(theta)|
    half = quad(lambda th: 1.0 / abs(analytic.jeffery_rate(th, gamma, a, b)), 0.0, math.pi,
                epsabs=0, epsrel=1e-12)[0]
    assert half == pytest.approx(T / 2, rel=1e-10)
    assert analytic.jeffery_period(-gamma, a, b) == T
    if a == b:                                            # a circle turns at half the vorticity
        assert analytic.jeffery_rate(0.7, gamma, a, b) == pytest.approx(-gamma / 2, rel=1e-15)


# ---------------------------------------------------------------- Poiseuille

SLIP_CASES = [(0.0, 0.0), (0.0, 0.5), (0.2, 0.3), (0.0, math.inf), (math.inf, 0.1), (2.0, 0.0)]


@pytest.mark.parametrize("Llo,Lup", SLIP_CASES)
def test_poiseuille_profile_solves_the_slip_problem(Llo, Lup):
    """The problem itself, not the formula: nu u'' = -fb in -d < y < d,
    Navier slip u = Llo u' at y = -d and u = -Lup u' at y = +d (u' = 0 on a
    free-slip wall, L = inf), with the derivatives taken by central
    differences of poiseuille_slip. Those are exact on a quadratic, so the
    tolerance is rounding: eps |u| / e for u' (e = 1e-4 d: 1e-12 |u|/d,
    asserted 1e-9) and eps |u| / e^2 for u'' (e = 1e-2 d: 1e-12, asserted
    1e-9 of fb/nu). The two conditions and the equation fix u."""
    d, fb, nu = 0.7, 3.0, 0.4
    u = lambda y: analytic.poiseuille_slip(y, d, fb, nu, Llo, Lup)  # noqa: E731
    umax = np.abs(u(np.linspace(-d, d, 41))).max()
    e1, e2 = 1e-4 * d, 1e-2 * d
    y = np.linspace(-0.9 * d, 0.9 * d, 19)
    upp = (u(y + e2) - 2 * u(y) + u(y - e2)) / (e2 * e2)
    assert np.abs(nu * upp + fb).max() <= 1e-9 * fb
    # one-sided at the walls would lose accuracy; the profile is a polynomial
    # defined beyond them, so central differences at y = -d, +d are exact too
    du_lo = (u(-d + e1) - u(-d - e1)) / (2 * e1)
    du_up = (u(d + e1) - u(d - e1)) / (2 * e1)
    tol = 1e-9 * umax / d
    if math.isinf(Llo):
        assert abs(du_lo) <= tol
    else:
        assert abs(float(u(-d)) - Llo * du_lo) <= tol * max(1.0, Llo)
    if math.isinf(Lup):
        assert abs(du_up) <= tol
    else:
        assert abs(float(u(d)) + Lup * du_up) <= tol * max(1.0, Lup)


@pytest.mark.parametrize("Llo,Lup", SLIP_CASES)
def test_poiseuille_coefficients_are_the_profile(Llo, Lup):
    """u = A + B s + C s^2 (s = y + d): the coefficients are those of the
    quadratic fitted through the profile (checked above against the slip
    problem), to rounding (1e-12 of the largest coefficient)."""
    d, fb, nu = 0.7, 3.0, 0.4
    A, B, C = analytic.poiseuille_slip_coefficients(d, fb, nu, Llo, Lup)
    y = np.linspace(-d, d, 41)
    fit = np.polyfit(y + d, analytic.poiseuille_slip(y, d, fb, nu, Llo, Lup), 2)   # C, B, A
    scale = max(abs(A), abs(B) * d, abs(C) * d * d)
    assert np.abs(np.array([C * d * d, B * d, A]) - fit * [d * d, d, 1.0]).max() <= 1e-12 * scale


def test_no_slip_profile_of_the_peer_benchmark():
    """bench/peer_poiseuille.py's scene (d = 1, nu = 1, fb = 2): 1 - y^2."""
    y = np.linspace(-1, 1, 21)
    assert np.abs(analytic.poiseuille_slip(y, 1.0, 2.0, 1.0) - (1 - y * y)).max() < 1e-15


# ---------------------------------------------------------------- kernels

# The shapes of the kernels as published, without their constants: the
# normalisation is what makes the 2D integral of W one, computed here by
# quadrature (not copied from kernels.py).
# quintic: Morris, Fox & Zhu (1997), J. Comput. Phys. 136, 214, support 3h;
# Wendland C2 and C4 (Wendland 1995, in the form of Dehnen & Aly 2012,
# MNRAS 425, 1068), support 2h.
SHAPES = {
    "quintic": (lambda q: sum(c * max(k - q, 0.0) ** 5
                              for c, k in ((1.0, 3.0), (-6.0, 2.0), (15.0, 1.0))), 3.0),
    "wendland/c2": (lambda q: max(1 - q / 2, 0.0) ** 4 * (2 * q + 1), 2.0),
    "wendland/c4": (lambda q: max(1 - q / 2, 0.0) ** 6 * (35 / 12 * q * q + 3 * q + 1), 2.0),
}


def normalisation_2d(shape, support):
    """1 / int_0^support shape(q) 2 pi q dq (quad, relative error 1e-13)."""
    breaks = [1.0, 2.0] if support > 2 else [1.0]
    return 1.0 / quad(lambda q: shape(q) * 2 * math.pi * q, 0.0, support, points=breaks,
                      epsabs=0, epsrel=1e-13)[0]


@pytest.mark.parametrize("name", list(SHAPES))
def test_kernel_values_are_the_published_shape_normalised(name):
    """W(r, h) = norm / h^2 * shape(r / h), norm from the integral; the
    tolerance is quad's 1e-13 plus rounding (asserted 1e-12, and 1e-12 of
    the peak near the edge of the support, where r / h rounds)."""
    W, _, support = kernels.KERNELS[name]
    shape, published_support = SHAPES[name]
    assert support == published_support
    norm = normalisation_2d(shape, support)
    for h in (0.37, 1.0):
        for q in (0.0, 0.3, 1.0, 1.5, 2.0, 2.7, 3.0, 3.2):
            assert float(W(q * h, h)) == pytest.approx(norm / (h * h) * shape(q),
                                                       rel=1e-12, abs=1e-12 * norm / (h * h))


@pytest.mark.parametrize("name", list(kernels.KERNELS))
def test_kernels_integrate_to_one_in_2d(name):
    """int W(r, h) 2 pi r dr = 1 over the support, for two h (quad to 1e-13)."""
    W, _, support = kernels.KERNELS[name]
    for h in (0.37, 1.3):
        total = quad(lambda r: float(W(r, h)) * 2 * math.pi * r, 0.0, support * h,
                     points=[h, 2 * h] if support > 2 else [h], epsabs=0, epsrel=1e-13)[0]
        assert total == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("name", list(kernels.KERNELS))
def test_kernel_derivatives_match_finite_differences(name):
    W, dW, support = kernels.KERNELS[name]
    h = 0.37
    r = np.linspace(1e-3, support * h * 1.1, 401)
    e = 1e-6 * h
    fd = (W(r + e, h) - W(r - e, h)) / (2 * e)
    assert np.abs(dW(r, h) - fd).max() <= 1e-6 * np.abs(fd).max()
    beyond = np.array([support * h * (1 + 1e-12), support * h * 1.5])
    assert not dW(beyond, h).any() and not W(beyond, h).any()
    assert kernels.SUPPORT[name] == support
