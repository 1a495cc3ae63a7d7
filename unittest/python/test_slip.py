"""fix sph/slip validation: steady plane Poiseuille flow with Navier slip
against METHOD.md's analytic profile, 40 particles across the channel."""
import math

import numpy as np
import pytest

from conftest import EXAMPLES, run_lmp

from sph_slip.analytic import near_wall_fit, poiseuille_slip, slip_length_from_profile

DECK = EXAMPLES / "poiseuille_slip" / "in.poiseuille_slip"
COMMON = EXAMPLES / "common" / "channel.lmp"
D, NU, N = 1.0, 1.0, 40
FB = 2 * NU / D ** 2
DX = 2 * D / N


def steady_profile(tmp_path, Llo, Lup, tend):
    run_lmp(DECK, tmp_path, {"N": N, "Llo": Llo, "Lup": Lup, "tend": tend, "common": COMMON})
    data = np.loadtxt(tmp_path / "profile.dump", skiprows=9)
    return data[:, 2], data[:, 3]


# (Llo, Lup, end time, L2 bound): several viscous times d^2/nu of the slowest
# mode. Tolerances: 3 times the error measured on 17 Dec 2026 at these end
# times (doc/validation_slip.rst, table40), rounded up: L2 0.064%, 0.055%,
# 0.029%, 0.147%; slip lengths at most 5.6e-4 d off (the no-slip walls act
# as L = 0.16 dx^2/d = 4e-4 d); free-slip wall shear 7.3e-4 of fb d/nu.
CASES = [(0.0, 0.0, 3.0, 0.002), (0.0, 0.5, 4.0, 0.002), (0.2, 0.2, 4.0, 0.001),
         (0.0, math.inf, 10.0, 0.005)]
SLIP_TOL = 2e-3 * D        # 3.5 x the largest measured 5.6e-4 d
FREE_TOL = 3e-3            # 4 x the measured 7.3e-4, in units of fb d / nu


@pytest.mark.parametrize("Llo,Lup,tend,l2tol", CASES)
def test_steady_poiseuille_with_slip(tmp_path, Llo, Lup, tend, l2tol):
    y, u = steady_profile(tmp_path, Llo, Lup, tend)
    ue = poiseuille_slip(y, D, FB, NU, Llo, Lup)
    l2 = math.sqrt(np.sum((u - ue) ** 2) / np.sum(ue ** 2))
    assert l2 <= l2tol, f"relative L2 error {l2:.5f}"
    # slip length measured from the near-wall profile
    for wall, side, L in ((-D, -1, Llo), (D, 1, Lup)):
        if math.isinf(L):
            # free slip: no shear at the wall; the wall shear rate against
            # the no-slip one fb d / nu
            _, dudn = near_wall_fit(y, u, wall, side, DX)
            assert abs(dudn) <= FREE_TOL * FB * D / NU, dudn
        else:
            Lm = slip_length_from_profile(y, u, wall, side, DX)
            assert abs(Lm - L) <= SLIP_TOL, (wall, Lm, L)


def test_boundary_fixes_need_no_neighbour_list_of_their_own(tmp_path):
    """Issue 14: fix sph/slip extrapolates from sums that fix sph/tvf takes
    over the pair style's half list, so a scene with three slip boundaries
    (both walls with slip and the ellipse with slip) builds one perpetual
    list, the pair style's half list, straight from the bins (no full list
    for the half list to be derived from). The flagship deck at b/dx 3 for
    40 steps; what the sums give is checked by the slip tests above and by
    the serial-against-MPI and newton on/off tests."""
    out = run_lmp(EXAMPLES / "ellipse" / "in.ellipse", tmp_path,
                  {"common": EXAMPLES / "common" / "ellipse_channel.lmp", "res": 3, "tend": 0.02,
                   "Lup": 0.3, "Llo": 0.3, "Le": 0.5})
    info = out[out.index("Neighbor list info"):]
    info = info[:info.index("Setting up")]
    assert "1 neighbor lists, perpetual/occasional/extra = 1 0 0" in info, info
    assert "(1) pair sph/tvf, perpetual" in info and "half/bin/atomonly/newton" in info, info
    assert "fix sph/slip" not in info, info
