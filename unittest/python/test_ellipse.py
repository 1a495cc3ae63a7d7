"""fix rigid/ellipse: torques on a circular cylinder (a = b = R = 0.5)
between walls at y = +-2.5 (d = 5 R), b/dx = 5."""
import pathlib
import re

import numpy as np
import pytest

from conftest import EXAMPLES, run_lmp
from sph_slip.analytic import jeffery_rate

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


FLAGSHIP = EXAMPLES / "ellipse" / "in.ellipse"


def _traj(path):
    return np.loadtxt(path, comments="#")


def test_trajectory_serial_equals_two_and_four_ranks(tmp_path):
    """The flagship deck (beta 1.4, b/dx 5) with the ellipse crossing the
    periodic boundary, which is also the boundary between the ranks'
    sub-domains: the trajectory (X, Y, theta, U, V, Omega every 100 steps)
    agrees on 1, 2 and 4 ranks (4 x 1 sub-domains 1.25 wide, so the body
    spans three of them) to 1e-8 relative over 2000 steps, and X is
    continuous (unwrapped) through the crossing. Only the order of the
    floating-point sums differs between rank counts."""
    vars_ = {"common": COMMON, "X0": 6.14, "Y0": 0.1, "theta0": 20.0, "tend": 1.25,
             "traj": "traj.dat"}  # dt = 6.25e-4: 2000 steps
    runs = []
    for np_ in (1, 2, 4):
        wd = tmp_path / f"np{np_}"
        wd.mkdir()
        out = run_lmp(FLAGSHIP, wd, vars_, np=np_)
        assert f"{np_} by 1 by 1 MPI processor grid" in out
        runs.append(_traj(wd / "traj.dat"))
    a = runs[0]
    assert all(b.shape == a.shape for b in runs) and a.shape[0] >= 20
    d = 0.7
    X = a[:, 1] * d
    assert X[0] + 0.5 < 5.0 < X[-1] + 0.5  # the leading tip crossed x = Lx = 5
    assert np.all(np.diff(X) >= 0) and np.abs(np.diff(X)).max() < 0.1  # continuous
    for b in runs[1:]:
        for col in range(1, 7):
            scale = np.abs(a[:, col]).max()
            assert np.abs(a[:, col] - b[:, col]).max() <= 1e-8 * max(scale, 1e-12), col


def test_restart_continues_body_state(tmp_path):
    """run 2N == run N, write_restart | read_restart (fixes redefined), run N:
    the body state (X, Y, theta, U, V, Omega) agrees to 1e-12 of its scale
    (the restart carries the body state, its accelerations and the fluid's)."""
    deck = DECKS / "in.restart_ellipse"
    outs = {m: run_lmp(deck, tmp_path, {"mode": m, "common": COMMON}) for m in ("full", "write", "read")}
    body = {m: np.array([float(v) for v in o.split("BODY")[-1].split()[:6]]) for m, o in outs.items()}
    full, cont, half = body["full"], body["read"], body["write"]
    assert np.abs(full - half).max() > 1e-3  # the body moved in the second half
    scale = np.array([2.0, 0.7, 1.0, 1.0, 1.0, 1.0])  # box, half width, rad, U0, U0, U0/a
    assert np.all(np.abs(full - cont) <= 1e-12 * scale), (full - cont)


def test_free_cylinder_turns_at_half_the_shear_rate(tmp_path):
    """A free circular cylinder (R = 0.5, R/dx = 5) at the centre of plane
    Couette flow (gamma = 0.2, particle Reynolds number gamma R^2/nu = 0.05),
    walls at 10 R, periodic length 20 R, the fluid started on the linear
    profile: Omega = -gamma/2 within 3% (issue spec; Stokes value for an
    unbounded shear, the confinement by walls and images is under 1%
    at these distances), and it stays on the centreline and in place."""
    out = run_lmp(DECKS / "in.cylinder_couette", tmp_path,
                  {"common": COMMON, "beta": 10, "Lfac": 20, "U": 1.0, "tend": 2.0})
    gamma = float(out.split("shear rate")[-1].split()[0])
    assert abs(gamma - 0.2) < 1e-12
    d = _traj(tmp_path / "traj.dat")
    t, X, Y, W = d[:, 0], d[:, 1], d[:, 2], d[:, 3]
    assert np.all(np.isfinite(d))
    late = t >= 1.0
    ratio = W[late].mean() / (-gamma / 2)
    assert abs(ratio - 1) < 0.03, ratio
    assert np.abs(Y).max() < 1e-6 * 5.0
    assert np.abs(X - X[0]).max() < 1e-6 * 5.0


def test_wall_interaction_keeps_the_ellipse_off_the_wall(tmp_path):
    """beta = 1.1 (the gap is 0.22 = 4.4 dx at theta0 = 30 deg), free slip on the
    upper wall, the ellipse pressed onto the lower no-slip wall by an external
    force of 40 (about 100 times its weight M g at g = 1): with the wall
    interaction (SPH contact and repulsion) the gap stays positive and both
    flags show in the output; without it the ellipse overlaps the wall."""
    # c = 10 U0 (csound 10): with the scene's own c = 40 the fluid in the gap
    # is four times stiffer and holds the body off the wall (min gap 0.050
    # with and without the interaction, measured): nothing to keep off.
    # METHOD.md's step (dtac 0.25, dtvisc 0.125): at this soft c the fluid
    # under the pressed body is far from weakly compressible (density
    # deviation 13% at step 100, 32% at step 200, a fluid atom inside the
    # body at step 700, at this step), and no step holds it for long
    # (METHOD.md's stops at t = 1.9, the default's at t = 0.63); within this
    # test's t = 1.2 the interaction still keeps the body off the wall. At
    # the scene's own c the default runs: the next test.
    vars_ = {"common": COMMON, "beta": 1.1, "Lup": 100, "Y0": 0.0, "theta0": 30.0,
             "tend": 1.2, "traj": "traj.dat", "csound": 10.0, "dtac": 0.25, "dtvisc": 0.125}
    runs = {}
    for mode, opts in (("on", "force 0 -40"), ("off", "force 0 -40 repulsion no wall/sph no")):
        wd = tmp_path / mode
        wd.mkdir()
        try:
            run_lmp(FLAGSHIP, wd, dict(vars_, body_opts=opts))
        except RuntimeError as err:
            # without the interaction the overlapping body pushes fluid
            # through the wall: LAMMPS stops with its lost-atoms error
            assert mode == "off" and "Lost atoms" in str(err), err
        runs[mode] = _traj(wd / "traj.dat")
    on, off = runs["on"], runs["off"]
    dx = 0.25 / 5
    assert np.all(np.isfinite(on))
    assert on[:, 7].min() > 0.0, on[:, 7].min()       # gap to the lower wall
    assert on[:, 9].max() == 1 and on[:, 10].max() == 1  # repulsion, wall SPH flags
    assert on[:, 7].min() < dx                          # it did get within the repulsion range
    assert off[:, 7].min() < 0.0, off[:, 7].min()     # overlap without the interaction
    assert off[:, 9].max() == 0 and off[:, 10].max() == 0


@pytest.mark.parametrize("factor", [1.0, 1.3])
def test_pressed_ellipse_runs_at_the_default_step_with_its_sound_speed(tmp_path, factor):
    """The press of the previous test (100 times the weight, beta 1.1, free
    slip above) with the scene's own sound speed (c = 39.2, Mach with the
    free-slip peak): the default step, and 1.3 times both of its
    coefficients (issue 12's safety margin), run to t = 3 with the body
    held off the wall by the interaction. Measured 18 Dec 2026 to t = 8:
    gap >= 0.0452 at dt/viscous 0.125, 0.25, 0.325 and 0.4 (without the
    interaction 0.0033); at c = 10 every step stops (doc/integration.rst,
    "The default step")."""
    dtac, dtvisc = 0.5 * factor, 0.25 * factor
    wd = tmp_path / "run"
    wd.mkdir()
    out = run_lmp(FLAGSHIP, wd, {"common": COMMON, "beta": 1.1, "Lup": 100, "Y0": 0.0,
                                 "theta0": 30.0, "tend": 3.0, "traj": "traj.dat",
                                 "dtac": dtac, "dtvisc": dtvisc, "body_opts": "force 0 -40"})
    assert "binding criterion: Mach" in out
    m = re.search(r"timestep (\S+) = 1 x min\(acoustic (\S+), viscous (\S+),", out)
    assert float(m.group(1)) == float(m.group(3))      # the viscous limit binds
    on = _traj(wd / "traj.dat")
    # ran to the end (traj.dat every 100 steps)
    assert np.all(np.isfinite(on)) and 3.0 - on[-1, 0] < 100 * float(m.group(1)) + 1e-9
    assert on[:, 7].min() > 0.0, on[:, 7].min()
    assert on[:, 9].max() == 1 and on[:, 10].max() == 1  # pressed into the interaction's range


def test_ellipse_in_shear_follows_jeffery(tmp_path):
    """A free 2:1 ellipse (a = 0.5, b/dx = 5) at the centre of plane Couette
    flow (walls at 6 a, periodic length 20 a, gamma = 0.36: particle
    Reynolds number gamma a^2/nu = 0.09), started at four angles. In Stokes
    flow Omega depends on theta alone; once the start-up has decayed (t in
    [1, 2]) the measured Omega(theta(t)) is within 5% of Jeffery's, so a
    period (the integral of dtheta/Omega) is within 5% too, and its extremes
    (theta = 0 and 90 deg) within the issue's 10%. Measured at the default
    step (dt/viscous 0.25, late on 17 Dec 2026), largest deviation per start:
    4.0% slow near theta = 175 deg (0 deg start; with walls at 4 a: 10%; the
    flow-aligned ellipse feels the confinement most), 4.5% slow at 29 deg
    (45 deg start), 1.2% and 2.4% fast (90 and 135 deg starts); at METHOD.md's
    step 4.1%, 4.2%, 1.3% and 2.2%."""
    from concurrent.futures import ThreadPoolExecutor

    a, b, gamma, beta = 0.5, 0.25, 0.36, 6.0
    d = beta * a

    def one(theta0):
        wd = tmp_path / f"t{int(theta0)}"
        wd.mkdir()
        run_lmp(DECKS / "in.cylinder_couette", wd,
                {"common": COMMON, "alpha": 2.0, "beta": beta, "Lfac": 20, "U": gamma * d,
                 "theta0": theta0, "tend": 2.0})
        return _traj(wd / "traj.dat")

    angles = (0.0, 45.0, 90.0, 135.0)
    with ThreadPoolExecutor(2) as pool:
        trajs = list(pool.map(one, angles))
    for theta0, tr in zip(angles, trajs):
        t, W = tr[:, 0], tr[:, 3]
        theta = np.radians(theta0) + np.concatenate(
            [[0.0], np.cumsum(0.5 * (W[1:] + W[:-1]) * np.diff(t))])
        late = t >= 1.0
        ref = jeffery_rate(theta[late], gamma, a, b)
        err = np.abs(W[late] / ref - 1).max()
        assert err < 0.05, (theta0, err)


@pytest.mark.parametrize("force,message", [
    # finite, but far beyond a step's reach
    ("1e30", "ERROR: Fix rigid/ellipse body: step 1: the body would move"),
    # 1e200 reached inf before 17 Dec 2026 only through the boundary density
    # (the body's acceleration in the extrapolation drove it negative and the
    # body atoms counted as fluid); bounded, it stays finite and stops as
    # "would move". With 1e308 the acceleration overflows: the extrapolated
    # boundary density is NaN, and the fluid's own check stops the run first
    ("1e200", "ERROR: Fix rigid/ellipse body: step 1: the body would move"),
    ("1e308", "has a non-finite velocity or density at step 1"),
])
def test_runaway_body_stops_with_a_message_in_the_log(tmp_path, force, message):
    """An absurd external force on the ellipse (issue 13: 'force 1e308 0'
    aborted in LAMMPS' binning, and with output redirected no message
    survived): fix rigid/ellipse stops the run in its first step, on every
    rank, with its message in log.lammps, before the body particles reach
    the binning (no 'Lost atoms')."""
    with pytest.raises(RuntimeError) as err:
        run_lmp(FLAGSHIP, tmp_path, {"common": COMMON, "res": 3, "tend": 0.05,
                                     "body_opts": f"force {force} 0"}, np=2)
    assert "Lost atoms" not in str(err.value)
    log = (tmp_path / "log.lammps").read_text()
    assert message in log
    assert "the run is unstable" in log


def test_unfix_and_define_again_between_runs(tmp_path):
    """decks/in.refix (issue 13): fix sph/slip and fix rigid/ellipse unfixed
    and defined again between two runs crashed (the new fix sph/slip, at the
    freed address of the old one, filed a neighbour request LAMMPS took for
    the old one's, and was never handed its list). Now: the walls redefined
    with the same settings continue exactly like no redefinition (1e-14:
    the fixes hold no state); the body redefined from its current state runs
    to the end with a finite state."""
    body = {}
    for mode in ("none", "walls", "body"):
        wd = tmp_path / mode
        wd.mkdir()
        out = run_lmp(DECKS / "in.refix", wd, {"mode": mode, "common": COMMON})
        body[mode] = np.array([float(v) for v in out.split("BODY")[-1].split()[:6]])
    assert np.all(np.isfinite(body["body"]))
    assert np.abs(body["walls"] - body["none"]).max() <= 1e-14, body["walls"] - body["none"]


@pytest.mark.parametrize("Le", [0.0, 1.0])
def test_body_created_across_the_periodic_boundary(tmp_path, Le):
    """The flagship scene with the ellipse centred on x = 0 (X0 = 0: half of
    it across the periodic boundary when it is cut out; issue 13: 'particles
    lie outside the declared ellipse') runs, with the lattice band (Le = 0)
    and the fitted one (Le = 1): the same number of body atoms and the same
    trajectory, shifted by 2 d, as the ellipse at X0 = 2 d, to 1e-10 over
    2000 steps (the scene is periodic in x; the lattice is the same relative to
    both centres; only the summation order may differ)."""
    runs = {}
    for X0 in (2.0, 0.0):
        wd = tmp_path / f"X{X0:g}"
        wd.mkdir()
        out = run_lmp(FLAGSHIP, wd, {"common": COMMON, "X0": X0, "Le": Le, "tend": 1.25,
                                     "traj": "traj.dat"})    # dt = 6.25e-4: 2000 steps
        runs[X0] = (_traj(wd / "traj.dat"), re.search(r"(\d+) atoms in group body", out).group(1))
    (a, na), (b, nb) = runs[2.0], runs[0.0]
    assert na == nb and a.shape == b.shape and a.shape[0] >= 5
    assert np.abs((a[:, 1] - 2.0) - b[:, 1]).max() <= 1e-10 * 2.0
    for col in range(2, 7):
        scale = max(np.abs(a[:, col]).max(), 1e-12)
        assert np.abs(a[:, col] - b[:, col]).max() <= 1e-10 * scale, col


def test_viscous_bound_step_is_step_independent_above_the_reference(tmp_path):
    """Above the reference step the transport shift and the density reset
    follow time, not steps. Where the viscous limit binds (here Re 1), the
    reference is METHOD.md's viscous step 0.125 h^2/nu (dt/reference/viscous,
    default 0.125): beta 1.1, slip 0.2 d on both walls, b/dx 5, from Y0 =
    0.2 d; the body drifts to Y/d 0.145 by t = 8. The default step (dt/viscous
    0.25, twice METHOD.md's) against METHOD.md's run, measured 17 Dec 2026:
    with the acoustic reference alone (METHOD.md's step-tied shift and reset)
    Y/d moves by 5.4e-3, 8.9e-3, 1.14e-2 at t = 4, 6, 8; with the viscous
    reference by 6e-4, 2e-4, 7e-4 (a twin of METHOD.md's run started 1e-6 d
    higher: 0, 7e-4, 8e-4), at most 0.11 of the step-tied difference.
    Asserted: at most a quarter of it at each time."""
    base = {"common": COMMON, "beta": 1.1, "Lup": 0.2, "Llo": 0.2, "Re": 1, "X0": 2.0,
            "Y0": 0.2, "theta0": 0.0, "tend": 8.0, "traj": "traj.dat"}
    cases = {"method": {"dtac": 0.25, "dtvisc": 0.125},
             "double": {},    # the default step, dt/viscous 0.25
             "tied": {"fluid_opts": "dt/reference/viscous none"}}
    from concurrent.futures import ThreadPoolExecutor

    def one(name):
        wd = tmp_path / name
        wd.mkdir()
        run_lmp(FLAGSHIP, wd, dict(base, **cases[name]))
        return _traj(wd / "traj.dat"), (wd / "log.lammps").read_text()

    with ThreadPoolExecutor(2) as pool:
        res = dict(zip(cases, pool.map(one, cases)))
    assert "> dt/reference/viscous 0.0003125: transport shift over 0.0003125, " \
           "density summation every 5 steps" in res["double"][1]
    assert "> dt/reference" not in res["method"][1]
    for t in (4.0, 6.0, 8.0):
        Y = {k: np.interp(t, tr[:, 0], tr[:, 2]) for k, (tr, _) in res.items()}
        tied = abs(Y["tied"] - Y["method"])
        assert tied > 2e-3, (t, Y)                      # the step-tied settings do move it
        assert abs(Y["double"] - Y["method"]) < 0.25 * tied, (t, Y)
