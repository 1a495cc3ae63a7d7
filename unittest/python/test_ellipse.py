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
