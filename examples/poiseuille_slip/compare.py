#!/usr/bin/python3
"""Compare the profile of in.poiseuille_slip with the analytic slip profile.
   python3 compare.py profile.dump Llo Lup [N]   (as in the run; N = 40)"""
import math
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "python"))
from sph_slip.analytic import poiseuille_slip, slip_length_from_profile  # noqa: E402


def main(dump, Llo, Lup, N=40, d=1.0, nu=1.0):
    fb = 2 * nu / d ** 2
    data = np.loadtxt(dump, skiprows=9)
    y, u = data[:, 2], data[:, 3]
    ue = poiseuille_slip(y, d, fb, nu, Llo, Lup)
    l2 = math.sqrt(np.sum((u - ue) ** 2) / np.sum(ue ** 2))
    print(f"relative L2 error of the profile: {100 * l2:.3f}%")
    for name, wall, side, L in (("lower", -d, -1, Llo), ("upper", d, 1, Lup)):
        Lm = slip_length_from_profile(y, u, wall, side, 2 * d / N)
        print(f"{name} wall: slip length prescribed {L:g}, measured {Lm:.4f}")
    return l2


if __name__ == "__main__":
    f = lambda s: math.inf if s == "inf" else float(s)
    main(sys.argv[1], f(sys.argv[2]), f(sys.argv[3]), *(int(a) for a in sys.argv[4:5]))
