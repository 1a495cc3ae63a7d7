"""fix sph/slip validation: steady plane Poiseuille flow with Navier slip
against METHOD.md's analytic profile, 40 particles across the channel."""
import math
import sys

import numpy as np
import pytest

from conftest import EXAMPLES, ROOT, run_lmp

sys.path.insert(0, str(ROOT / "python"))
from sph_slip.analytic import near_wall_fit, poiseuille_slip, slip_length_from_profile  # noqa: E402

DECK = EXAMPLES / "poiseuille_slip" / "in.poiseuille_slip"
COMMON = EXAMPLES / "common" / "channel.lmp"
D, NU, N = 1.0, 1.0, 40
FB = 2 * NU / D ** 2
DX = 2 * D / N


def steady_profile(tmp_path, Llo, Lup, tend):
    run_lmp(DECK, tmp_path, {"N": N, "Llo": Llo, "Lup": Lup, "tend": tend, "common": COMMON})
    data = np.loadtxt(tmp_path / "profile.dump", skiprows=9)
    return data[:, 2], data[:, 3]


# (Llo, Lup, end time): several viscous times d^2/nu of the slowest mode
CASES = [(0.0, 0.0, 3.0), (0.0, 0.5, 4.0), (0.2, 0.2, 4.0), (0.0, math.inf, 10.0)]


@pytest.mark.parametrize("Llo,Lup,tend", CASES)
def test_steady_poiseuille_with_slip(tmp_path, Llo, Lup, tend):
    y, u = steady_profile(tmp_path, Llo, Lup, tend)
    ue = poiseuille_slip(y, D, FB, NU, Llo, Lup)
    l2 = math.sqrt(np.sum((u - ue) ** 2) / np.sum(ue ** 2))
    assert l2 <= 0.01, f"relative L2 error {l2:.4f}"
    # slip length measured from the near-wall profile: within 3% of the
    # prescribed one or 0.01 d, whichever is larger
    for wall, side, L in ((-D, -1, Llo), (D, 1, Lup)):
        if math.isinf(L):
            # free slip: no shear at the wall; the wall shear rate against
            # the no-slip one fb d / nu, to the same 1% as the profile
            _, dudn = near_wall_fit(y, u, wall, side, DX)
            assert abs(dudn) <= 0.01 * FB * D / NU, dudn
        else:
            Lm = slip_length_from_profile(y, u, wall, side, DX)
            assert abs(Lm - L) <= max(0.03 * L, 0.01 * D), (wall, Lm, L)
