"""Stability of the default method and the reporting of its known failures
(doc/stability.rst; the full map is bench/stability_map.py).

1. The flagship deck (examples/ellipse/in.ellipse) with the default method
   (transport velocity, density reset every 10 steps, chi_eos = 0, d_E guard,
   wall interaction, automatic time step) at coarse resolution (b/dx = 3),
   short runs, across the paper's range: beta 1.1, 1.4, 2.0 at Re 1 and 10,
   and a case with a large slip length on the upper wall.  No error, finite
   output, fluid density within 3% of rho0, the fluid between the walls and
   the ellipse off both walls.
2. Known failures stop with a message or show in the output, and the judge
   of bench/stability_map.py names them.
"""
import importlib.util
import pathlib

import numpy as np
import pytest

from conftest import EXAMPLES, ROOT, run_lmp

FLAGSHIP = EXAMPLES / "ellipse" / "in.ellipse"
ELLIPSE_COMMON = EXAMPLES / "common" / "ellipse_channel.lmp"
A = 0.5            # semi-major axis of the flagship scene (2a = 1)
DRHO_MAX = 0.03    # the weakly compressible limit of the study (Mach 0.1 gives ~1%)


def _bench():
    spec = importlib.util.spec_from_file_location("stability_map", ROOT / "bench" / "stability_map.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _dump_frames(path):
    """(step, array[id type x y vx vy rho]) of every frame of flow.dump."""
    lines = path.read_text().splitlines()
    frames, i = [], 0
    while i < len(lines):
        assert lines[i].startswith("ITEM: TIMESTEP")
        step = int(lines[i + 1])
        n = int(lines[i + 3])
        data = np.array([[float(x) for x in l.split()] for l in lines[i + 9:i + 9 + n]])
        frames.append((step, data))
        i += 9 + n
    return frames


# ---------------------------------------------------------------------------
# 1. the default method across the paper's range, coarse and short
# ---------------------------------------------------------------------------

# (beta, Re, Lup/d, tend): tend covers the start-up over about one viscous
# time d^2/nu at Re 1 and 2 a / U0 ... (see doc/stability.rst)
RANGE = [
    (1.1, 1, 0.0, 1.0), (1.4, 1, 0.0, 1.0), (2.0, 1, 0.0, 1.0),
    (1.1, 10, 0.0, 0.2), (1.4, 10, 0.0, 0.2), (2.0, 10, 0.0, 0.2),
    (1.4, 1, 1e6, 1.0),
]


@pytest.mark.parametrize("beta,Re,Lup,tend", RANGE)
def test_default_method_is_stable_across_the_range(tmp_path, beta, Re, Lup, tend):
    out = run_lmp(FLAGSHIP, tmp_path, {"common": ELLIPSE_COMMON, "res": 3, "beta": beta, "Re": Re,
                                        "Lup": Lup, "tend": tend, "dump": 100})
    assert "ERROR" not in out and "WARNING" not in out
    traj = np.loadtxt(tmp_path / "traj.dat")
    assert abs(traj[-1, 0] - tend) < 0.01 * tend
    assert np.all(np.isfinite(traj))
    assert traj[:, 7].min() > 0 and traj[:, 8].min() > 0, (traj[:, 7].min(), traj[:, 8].min())
    d = beta * A
    for step, f in _dump_frames(tmp_path / "flow.dump"):
        fluid = f[f[:, 1] == 1]
        assert np.all(np.isfinite(fluid))
        drho = np.abs(fluid[:, 6] - 1).max()
        assert drho < DRHO_MAX, (step, drho)
        assert fluid[:, 3].min() > -d and fluid[:, 3].max() < d, step


# ---------------------------------------------------------------------------
# 2. known failures are reported, not silent
# ---------------------------------------------------------------------------
