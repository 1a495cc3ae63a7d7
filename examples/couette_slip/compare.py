#!/usr/bin/python3
"""Compare the profile of in.couette_slip with steady Couette flow with slip.
   python3 compare.py profile.dump Llo Lup [U] [N]   (as in the run; U = 1, N = 40)"""
import math
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "python"))
from sph_slip.analytic import couette_slip, near_wall_fit  # noqa: E402


def main(dump, Llo, Lup, U=1.0, N=40, d=1.0):
    data = np.loadtxt(dump, skiprows=9)
    y, u = data[:, 2], data[:, 3]
    dx = 2 * d / N
    ue = couette_slip(y, d, U, Llo, Lup)
    gamma = U / (2 * d + Llo + Lup)
    l2 = math.sqrt(np.sum((u - ue) ** 2) / np.sum(ue ** 2))
    slope, icept = np.polyfit(y, u, 1)
    print(f"relative L2 error of the profile: {100 * l2:.4f}%")
    print(f"shear rate: exact {gamma:.6f}, fitted {slope:.6f} ({100 * (slope / gamma - 1):+.4f}%)")
    # fluid velocity extrapolated to each wall (quadratic fit to the six
    # nearest particle layers)
    uw_lo, _ = near_wall_fit(y, u, -d, -1, dx)
    uw_up, _ = near_wall_fit(y, u, d, 1, dx)
    res = {}
    for name, uw, exact, slipv, slipe in (
            ("lower", uw_lo, gamma * Llo, uw_lo, gamma * Llo),
            ("upper", uw_up, U - gamma * Lup, U - uw_up, gamma * Lup)):
        print(f"{name} wall: fluid velocity at the wall {uw:.6f}, exact {exact:.6f} "
              f"({100 * (uw / exact - 1):+.4f}%); slip velocity {slipv:.6f}, "
              f"exact {slipe:.6f} ({100 * (slipv / slipe - 1):+.4f}%)")
        res[name] = (uw, exact, slipv, slipe)
    return l2, slope, gamma, res


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]), float(sys.argv[3]),
         *(float(a) for a in sys.argv[4:5]), *(int(a) for a in sys.argv[5:6]))
