"""fix sph/slip validation beyond the steady Poiseuille profiles of
test_slip.py, with real lmp runs (doc/validation_slip.rst has the numbers):

* start-up Poiseuille flow with equal slip on both walls against the
  eigenfunction series of python/sph_slip/analytic.py,
* plane Couette flow with different slip lengths on a resting and a moving
  wall (examples/couette_slip),
* the d_E guard in a channel whose fluid is pressed onto the lower wall,
* 1 vs 2 MPI ranks with both walls split between the ranks.
"""
import math
import pathlib
import re
import warnings

import numpy as np
import pytest

from conftest import EXAMPLES, run_lmp

from sph_slip.analytic import couette_slip, near_wall_fit, startup_poiseuille

COMMON = EXAMPLES / "common" / "channel.lmp"
D, NU = 1.0, 1.0


# ---------------------------------------------------------------------------
# 1. start-up Poiseuille flow, slip length b on both walls
# ---------------------------------------------------------------------------

STARTUP_N = 40
STARTUP_FB = 2 * NU / D ** 2          # U0 = fb d^2 / (2 nu) = 1
# The slowest mode decays with nu lambda_1^2 = 2.47 (b = 0) and 1.73 (b = 0.2):
# the four times run from the early, wall-free acceleration (u ~ fb t) to
# 97% (b = 0) and 92% (b = 0.2) of the steady centreline velocity.  They are
# multiples of the 50-step output interval of the deck (50 dt = 1/32).
STARTUP_TIMES = (0.125, 0.375, 0.75, 1.5)
# Measured on 18 Dec 2026 at the default step (doc/studies/startup_couette.py):
# at most 0.086% (b = 0, t = 1.5; 0.082% at METHOD.md's step, where the bound
# was 0.25%); the bound is 3 times that, rounded up. (The method's own claim at
# Mach 0.1-0.14 is O(Ma^2) ~ 1-2%: a tenfold loss would still pass it.)
STARTUP_TOL = 0.0026


@pytest.mark.parametrize("b", [0.0, 0.2])
def test_startup_poiseuille_centreline(tmp_path, b):
    run_lmp(EXAMPLES / "poiseuille_slip" / "in.poiseuille_slip", tmp_path,
            {"N": STARTUP_N, "Llo": b, "Lup": b, "tend": max(STARTUP_TIMES), "common": COMMON})
    series = np.loadtxt(tmp_path / "centre.dat")
    assert np.all(np.isfinite(series))
    dx = 2 * D / STARTUP_N
    for t in STARTUP_TIMES:
        k = np.flatnonzero(np.abs(series[:, 0] - t) < 1e-9)
        assert k.size, f"t = {t} not in centre.dat"
        u = series[k[-1], 1]
        with warnings.catch_warnings():  # quad's round-off notes on high modes
            warnings.simplefilter("ignore")
            ue = float(startup_poiseuille(dx / 2, t, D, b, STARTUP_FB, NU))
        assert abs(u / ue - 1) <= STARTUP_TOL, (b, t, u, ue)


# ---------------------------------------------------------------------------
# 2. plane Couette flow with slip on both walls, upper wall moving
# ---------------------------------------------------------------------------

COUETTE = dict(N=40, Llo=0.1, Lup=0.3, U=1.0)   # the deck's defaults (tend 8)
# 3 times the errors measured on 17 Dec 2026 (doc/validation_slip.rst),
# rounded up: L2 0.012%, shear rate 0.0015%, lower-wall velocity 0.088%,
# upper-wall 0.0037%, slip velocity 0.026%
COUETTE_TOL = dict(l2=4e-4, shear=5e-5, lower=3e-3, upper=1.2e-4, slip=8e-4)


def test_couette_slip(tmp_path):
    c = COUETTE
    run_lmp(EXAMPLES / "couette_slip" / "in.couette_slip", tmp_path,
            {"N": c["N"], "Llo": c["Llo"], "Lup": c["Lup"], "U": c["U"], "common": COMMON})
    data = np.loadtxt(tmp_path / "profile.dump", skiprows=9)
    y, u = data[:, 2], data[:, 3]
    assert np.all(np.isfinite(u))
    dx = 2 * D / c["N"]
    gamma = c["U"] / (2 * D + c["Llo"] + c["Lup"])
    ue = couette_slip(y, D, c["U"], c["Llo"], c["Lup"])
    l2 = math.sqrt(np.sum((u - ue) ** 2) / np.sum(ue ** 2))
    assert l2 <= COUETTE_TOL["l2"], l2
    slope = np.polyfit(y, u, 1)[0]
    assert abs(slope / gamma - 1) <= COUETTE_TOL["shear"], (slope, gamma)
    # fluid velocity extrapolated to each wall
    uw_lo, _ = near_wall_fit(y, u, -D, -1, dx)
    uw_up, _ = near_wall_fit(y, u, D, 1, dx)
    assert abs(uw_lo / (gamma * c["Llo"]) - 1) <= COUETTE_TOL["lower"], (uw_lo, gamma * c["Llo"])
    assert abs(uw_up / (c["U"] - gamma * c["Lup"]) - 1) <= COUETTE_TOL["upper"], uw_up
    # and the slip velocity of the moving wall, wall minus fluid
    assert abs((c["U"] - uw_up) / (gamma * c["Lup"]) - 1) <= COUETTE_TOL["slip"], uw_up


# ---------------------------------------------------------------------------
# 3. the d_E guard: fluid pressed onto the lower wall
# ---------------------------------------------------------------------------

CROWD_DECK = """
variable N       index 20
variable Llo     index 0.0
variable Lup     index 0.0
variable c       index 10.0
variable reset   index 10
variable dtfrac  index 1.0
variable vup     index 0.0
variable fb      index 2.0
variable fby     index -15.0
variable tend    index 3.0
variable d       equal 1.0
variable dx      equal 2*${d}/${N}
variable Lx      equal 10*${dx}
variable nu      equal 1.0
include         ${common}
compute         rho fluid sph/rho/atom
variable        t equal time
variable        ke equal f_tvf[3]
variable        drho equal f_tvf[2]
variable        ng equal f_lower[2]
variable        dE equal f_lower[3]
variable        na equal atoms
thermo_modify   lost error
run             0
fix             series all print 10 "${t} ${ke} ${drho} ${ng} ${dE} ${na}" file series.dat screen no
run             $(floor(v_tend/dt+0.5))
dump            fin fluid custom 1 final.dump id y vx vy c_rho
dump_modify     fin sort id format float %.15g
run             0 post no
"""
CROWD = dict(N=20, g=15.0, c=10.0, fb=2.0, tend=3.0)


def test_guard_keeps_crowded_wall_stable(tmp_path):
    """Body force g = 15 toward the lower wall besides the driving fb along x:
    hydrostatic compression eps = g d / c^2 = 0.15, so the first fluid layers
    are pushed toward the wall and d_E of the boundary particles falls far
    below its uncrowded value (~0.5 h).  With the default guard (0.5 h) the run
    stays finite and physical."""
    p = CROWD
    deck = tmp_path / "in.crowd"
    deck.write_text(CROWD_DECK)
    run_lmp(deck, tmp_path, {"N": p["N"], "fby": -p["g"], "c": p["c"], "fb": p["fb"],
                             "tend": p["tend"], "common": COMMON})
    s = np.loadtxt(tmp_path / "series.dat")
    t, ke, drho, nguard, dE, natoms = s.T
    assert abs(t[-1] - p["tend"]) < 1e-9
    assert np.all(np.isfinite(s))
    n0 = p["N"] * 10 + 2 * 3 * 10
    assert np.all(natoms == n0)

    dx = 2 * D / p["N"]
    h = dx                       # quintic kernel, cutoff 3 dx
    eps = p["g"] * D / p["c"] ** 2
    # the guard was active, and not only on grazing deep particles: d_E fell
    # below half the guard, yet no fluid entered the wall (d_E > 0: the
    # Shepard average of the fluid neighbours stays on the fluid side)
    assert nguard.max() > 0
    assert dE.min() < 0.25 * h, dE.min() / h
    assert dE.min() > 0.0, dE.min() / h

    # bounded kinetic energy: steady no-slip Poiseuille energy of the x flow
    # (start-up stays below it) plus the largest kinetic energy a linear
    # acoustic response released from rest can take from the body force,
    # half the potential energy released at hydrostatic equilibrium
    Lx = 10 * dx
    U0 = p["fb"] * D ** 2 / (2 * NU)
    ke_x = 0.5 * Lx * U0 ** 2 * 16 / 15 * D
    yc = -(D / math.tanh(eps) - D / eps)              # centroid of rho ~ exp(-eps y/d)
    ke_y = 0.5 * (2 * D * Lx) * p["g"] * abs(yc)
    assert ke.max() <= ke_x + ke_y, (ke.max(), ke_x, ke_y)
    # bounded density: the hydrostatic deviation at the wall,
    # rho/rho0 = eps/sinh(eps) exp(eps), at most doubled by the dynamic
    # overshoot of a linear response started from rest
    static = eps / math.sinh(eps) * math.exp(eps) - 1
    assert drho.max() <= 2 * static, (drho.max(), static)

    # and the end state is hydrostatic: c^2 d(ln rho)/dy = -g (linear EOS);
    # t = 3 is many viscous times (2d)^2/(pi^2 nu) = 0.4 of the lowest
    # acoustic mode, which is down to a few percent or less
    f = np.loadtxt(tmp_path / "final.dump", skiprows=9)
    slope = np.polyfit(f[:, 1], np.log(f[:, 4]), 1)[0]
    assert abs(slope * p["c"] ** 2 / -p["g"] - 1) <= 0.05, slope


# ---------------------------------------------------------------------------
# 4. 1 vs 2 MPI ranks, each wall split between the ranks
# ---------------------------------------------------------------------------

MPI_DECK = """
variable N       index 20
variable Llo     index 0.1
variable Lup     index 0.3
variable c       index 10.0
variable reset   index 10
variable dtfrac  index 1.0
variable vup     index 1.0
variable fb      index 2.0
variable nsteps  index 500
variable np      index 1
variable procs   index "2 1 1"
variable d       equal 1.0
variable dx      equal 2*${d}/${N}
variable Lx      equal 20*${dx}
variable nu      equal 1.0
if "${np} > 1" then "processors ${procs}"
include         ${common}
# IDs by position, so that they name the same particles on any processor count
reset_atom_ids  sort yes
thermo_modify   lost error
thermo          100
run             ${nsteps}
write_dump      all custom state.dump id type x y vx vy modify sort id format float %.17g
"""


def _two_runs(tmp_path, reset, procs):
    deck = tmp_path / "in.split"
    deck.write_text(MPI_DECK)
    states = []
    for np_ in (1, 2):
        wd = tmp_path / f"np{np_}"
        wd.mkdir()
        out = run_lmp(deck, wd, {"reset": reset, "np": np_, "procs": procs, "common": COMMON},
                      np=np_)
        if np_ == 2:
            assert f"{procs.replace(' ', ' by ')} MPI processor grid" in out
        states.append(np.loadtxt(wd / "state.dump", skiprows=9))
    return states


def _max_rel_dvx(a, b):
    assert a.shape == b.shape and a.shape[0] == 20 * 20 + 2 * 3 * 20
    np.testing.assert_array_equal(a[:, :2], b[:, :2])        # same ids and types
    fluid = a[:, 1] == 1
    assert np.abs(a[fluid, 4]).max() > 0.5                   # the flow has started
    return np.abs(a[fluid, 4] - b[fluid, 4]).max() / np.abs(a[fluid, 4]).max()


# Couette + Poiseuille (fb = 2, upper wall at U = 1), Llo = 0.1, Lup = 0.3,
# 20 across, box 20 dx long: with "processors 2 1 1" each wall spans both
# ranks and the moving wall's particles cross the rank boundary during the
# 500 steps.  Only the summation order may differ: 1e-10 relative.
MPI_TOL = 1e-10


def test_two_ranks_walls_split_no_density_reset(tmp_path):
    a, b = _two_runs(tmp_path, 0, "2 1 1")
    rel = _max_rel_dvx(a, b)
    assert rel <= MPI_TOL, rel


def test_two_ranks_walls_split_with_density_reset(tmp_path):
    a, b = _two_runs(tmp_path, 10, "2 1 1")
    rel = _max_rel_dvx(a, b)
    assert rel <= MPI_TOL, rel


def test_two_ranks_walls_unsplit_with_density_reset(tmp_path):
    """Control: split across the channel (y), each wall
    lies on one rank and its boundary particles see the same ghost
    neighbours as in serial (the periodic images): identical again."""
    a, b = _two_runs(tmp_path, 10, "1 2 1")
    rel = _max_rel_dvx(a, b)
    assert rel <= MPI_TOL, rel


# ---------------------------------------------------------------------------
# 5. restart with slip walls (one of them moving)
# ---------------------------------------------------------------------------

def test_restart_with_slip_walls(tmp_path):
    """run 2N == run N, write_restart | read_restart (fixes redefined), run N:
    the walls keep no state of their own, the fluid's restart data does the
    rest; bit for bit up to 1e-13 relative."""
    deck = pathlib.Path(__file__).parent / "decks" / "in.restart_channel"
    for mode in ("full", "write", "read"):
        run_lmp(deck, tmp_path, {"mode": mode})
    full = np.loadtxt(tmp_path / "state.full", skiprows=9)
    cont = np.loadtxt(tmp_path / "state.read", skiprows=9)
    assert full.shape == cont.shape
    np.testing.assert_array_equal(full[:, 0], cont[:, 0])
    dx = full[:, 1] - cont[:, 1]
    dx -= np.round(dx)  # periodic in x (length 1)
    assert np.abs(dx).max() <= 1e-13
    assert np.abs(full[:, 2] - cont[:, 2]).max() <= 1e-13
    assert np.abs(full[:, 3:] - cont[:, 3:]).max() <= 1e-13 * np.abs(full[:, 3:]).max()


def test_guard_off_divides_by_nothing_and_the_health_check_stops_it(tmp_path):
    """guard 0 (off) with a strong body force toward the wall (g = 25): before
    17 Dec 2026 d_E reached 0 and the division by it gave NaN at t < 1 (fix
    sph/tvf then stopped at the first non-finite velocity). d_E is now kept at
    1e-6 h even without a guard, so the run stays finite; what is wrong with it
    (a hydrostatic compression g d / c^2 = 0.25 at c = 10, measured 28.7%
    density deviation at step 100; guard 0.5: 29.0%) is what the health check
    reports: with 'check 100 0.03 error' the run stops there with an ERROR
    naming the deviation, and no NaN reaches LAMMPS. At METHOD.md's step
    (dtac 0.25, dtvisc 0.125): at the default's twice that step the guard-off
    run stops at the drift check at t = 0.2 instead, before step 100."""
    from sph_slip import launch
    deck = tmp_path / "in.crowd"
    deck.write_text(CROWD_DECK)
    res = launch.run(deck, tmp_path, dict(N=20, fby=-25, guard=0, tend="1.0", common=COMMON,
                                          dtac=0.25, dtvisc=0.125,
                                          fluid_opts="check 100 0.03 error"),
                     log="none", timeout=600)
    assert res.rc != 0
    assert "ERROR" in res.stdout and "step 100: the fluid density deviates" in res.stdout
    assert "non-finite" not in res.stdout
    assert not re.search(r"\bnan\b", res.stdout, re.IGNORECASE)


def test_the_guard_limits_the_crowding_at_the_wall(tmp_path):
    """The same crowded wall (g = 25 toward it) to t = 1 with the health
    check off, guard 0 (d_E floor 1e-6 h) against the default 0.5: the guard
    keeps the largest density deviation of the fluid (sampled every 10 steps)
    at 0.70 against 2.37 without it (measured 17 Dec 2026, a ratio of 0.30);
    asserted: below half of the unguarded one, and the guard active. At
    METHOD.md's step (dtac 0.25, dtvisc 0.125), where it was measured: at
    the default's twice that step guard 0 stops at the drift check by
    t = 0.2 (the guarded run: 0.61, doc/integration.rst)."""
    deck = tmp_path / "in.crowd"
    deck.write_text(CROWD_DECK)
    worst, guarded = {}, {}
    for g in (0.0, 0.5):
        wd = tmp_path / f"g{g:g}"
        wd.mkdir()
        run_lmp(deck, wd, {"N": 20, "fby": -25, "guard": g, "tend": 1.0, "common": COMMON,
                           "dtac": 0.25, "dtvisc": 0.125, "fluid_opts": "check no"})
        s = np.loadtxt(wd / "series.dat")     # t KE drho nguarded dE natoms
        assert np.all(np.isfinite(s[:, :4]))   # (dE is inf while no particle is active)
        worst[g], guarded[g] = s[:, 2].max(), s[:, 3].max()
    assert guarded[0.5] > 0 and worst[0.5] < 0.5 * worst[0.0], (worst, guarded)


def test_four_ranks_walls_split(tmp_path):
    """The Couette-Poiseuille channel of the two-rank tests on 4 ranks
    ("4 1 1": each wall spans four sub-domains, the moving wall's particles
    cross three rank boundaries in 500 steps) against serial: 1e-10 relative
    in vx, the summation order alone differing."""
    deck = tmp_path / "in.split"
    deck.write_text(MPI_DECK)
    states = []
    for np_, procs in ((1, "1 1 1"), (4, "4 1 1")):
        wd = tmp_path / f"np{np_}"
        wd.mkdir()
        out = run_lmp(deck, wd, {"reset": 10, "np": np_, "procs": procs, "common": COMMON}, np=np_)
        if np_ == 4:
            assert "4 by 1 by 1 MPI processor grid" in out
        states.append(np.loadtxt(wd / "state.dump", skiprows=9))
    rel = _max_rel_dvx(*states)
    assert rel <= MPI_TOL, rel


def test_restart_written_on_two_ranks_continues_on_one_and_four(tmp_path):
    """The slip-wall restart deck: run N on 2 ranks, write_restart; read it on
    1 and on 4 ranks and run N more: each agrees with the uninterrupted serial
    2N run to 1e-10 relative in v and 1e-12 in x (only the summation order
    differs between rank counts; the restart carries the whole state)."""
    deck = pathlib.Path(__file__).parent / "decks" / "in.restart_channel"
    run_lmp(deck, tmp_path, {"mode": "full"})
    run_lmp(deck, tmp_path, {"mode": "write"}, np=2)
    full = np.loadtxt(tmp_path / "state.full", skiprows=9)
    for np_ in (1, 4):
        out = run_lmp(deck, tmp_path, {"mode": "read"}, np=np_)
        grid = re.findall(r"(\d+) by (\d+) by (\d+) MPI processor grid", out)[-1]
        assert math.prod(int(g) for g in grid) == np_, grid
        cont = np.loadtxt(tmp_path / "state.read", skiprows=9)
        assert full.shape == cont.shape
        np.testing.assert_array_equal(full[:, 0], cont[:, 0])
        dx = full[:, 1] - cont[:, 1]
        dx -= np.round(dx)
        assert np.abs(dx).max() <= 1e-12, np_
        assert np.abs(full[:, 2] - cont[:, 2]).max() <= 1e-12, np_
        assert np.abs(full[:, 3:] - cont[:, 3:]).max() <= 1e-10 * np.abs(full[:, 3:]).max(), np_
