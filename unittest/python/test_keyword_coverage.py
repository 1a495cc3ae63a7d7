"""Keywords and errors that no other test ran with a non-default value or
triggered (issue 16; the audited table is in doc/testing.rst, "Keyword
coverage"). Each test asserts a physical or numerical fact the keyword
implies, with a tolerance from the method or from a stated measurement.

Every scene here is built in this file with an explicit `timestep` (no
dt/auto), so nothing depends on the default time-step coefficients of fix
sph/tvf. Real LAMMPS through the Python module, serial, coarse (b/dx = 3,
20 particles across), a few hundred steps each.
"""
import math
import warnings

import numpy as np
import pytest

from conftest import expect_error
from sph_slip import analytic


def _lammps(log=None):
    from sph_slip import launch
    return launch.instance(log)


def _per_atom(lmp, name, count, kind=1):
    """A per-atom property sorted by atom id: (n,) or (n, count)."""
    n = lmp.get_natoms()
    ids = np.array(lmp.gather_atoms("id", 0, 1)[:])
    a = np.array(lmp.gather_atoms(name, kind, count)[:])
    a = a.reshape(n, count) if count > 1 else a
    return a[np.argsort(ids)]


def _body(lmp):
    """The 13 values of fix rigid/ellipse body."""
    return np.array([lmp.extract_fix("body", 0, 1, k) for k in range(13)])


# ---------------------------------------------------------------------------
# the scene: a 2:1 ellipse (a = 0.5, b = 0.25) in a channel between plane
# walls at y = +-d (d = 0.7, beta 1.4), periodic in x (10 a), b/dx = 3,
# quintic kernel r_c = 3 dx, lattice band (METHOD.md sections 1-4)
# ---------------------------------------------------------------------------

A_, B_, D_ = 0.5, 0.25, 0.7
DX = D_ / round(D_ / (B_ / 3))                 # 0.0875
NX = round(10 * A_ / DX)
LX = NX * DX
DT = 9e-4      # below 0.125 h^2/nu = 9.6e-4 (nu = 1) and 0.25 h/c = 2.2e-3 (c = 10)


def ellipse_scene(rho0=1.0, newton="on", fb=1.0, Xc=1.4, Yc=0.0, theta0=20.0, body_opts="",
                  fluid_opts="", c=10.0, nu=1.0):
    """Commands of the scene. rho0 scales the masses, the densities and the
    dynamic viscosities (eta = rho0 nu), so the kinematics do not change."""
    ct, st = math.cos(math.radians(theta0)), math.sin(math.radians(theta0))
    rc = 3 * DX
    return [
        "units lj", "dimension 2", "atom_style sph", "boundary p f p", f"newton {newton}",
        "comm_modify vel yes", f"lattice sq {1 / DX ** 2:.17g} origin 0.5 0.5 0.0",
        f"region box block 0 {LX:.17g} {-D_ - 3 * DX:.17g} {D_ + 3 * DX:.17g} "
        f"{-DX / 2:.17g} {DX / 2:.17g} units box",
        "create_box 4 box", "create_atoms 1 box",
        f"region rlower block INF INF INF {-D_} INF INF units box",
        f"region rupper block INF INF {D_} INF INF INF units box",
        "set region rlower type 2", "set region rupper type 3",
        f"variable xb atom (x-{Xc})*{ct:.17g}+(y-{Yc})*{st:.17g}",
        f"variable yb atom -(x-{Xc})*{st:.17g}+(y-{Yc})*{ct:.17g}",
        f"variable inside atom (v_xb/{A_})^2+(v_yb/{B_})^2<=1.0",
        "group inside variable inside", "set group inside type 4",
        "group fluid type 1", "group lower type 2", "group upper type 3", "group body type 4",
        f"mass * {rho0 * DX * DX:.17g}", f"set group all sph/rho {rho0}",
        f"pair_style sph/tvf {rc:.17g} c {c} rho0 {rho0}", f"pair_coeff * * {rho0 * nu}",
        f"neighbor {0.3 * DX:.17g} bin", "neigh_modify every 1 delay 0 check yes",
        f"timestep {DT}",
        f"fix tvf fluid sph/tvf bodyforce {fb} 0 0 {fluid_opts}",
        f"fix lower lower sph/slip plane 0 {-D_} 0 0 1 0",
        f"fix upper upper sph/slip plane 0 {D_} 0 0 -1 0",
        f"fix body body rigid/ellipse {A_} {B_} {Xc} {Yc} {theta0} {body_opts}",
        "fix bslip body sph/slip surface body", "fix 2d all enforce2d",
    ]


def _run_scene(nsteps, log=None, **kw):
    lmp = _lammps(log)
    try:
        lmp.commands_list(ellipse_scene(**kw) + [f"run {nsteps}"])
        return dict(v=_per_atom(lmp, "v", 3), rho=_per_atom(lmp, "rho", 1),
                    x=_per_atom(lmp, "x", 3), body=_body(lmp),
                    drho=lmp.extract_fix("tvf", 0, 1, 1),
                    press=lmp.get_thermo("press"))
    finally:
        lmp.close()


# ---------------------------------------------------------------------------
# pair sph/tvf rho0 (and the rho0 defaults of fix sph/slip, fix rigid/ellipse)
# ---------------------------------------------------------------------------

def test_rho0_two_scales_density_and_pressure_and_keeps_the_flow():
    """rho0 = 2 with the masses, densities and dynamic viscosities doubled
    (eta = rho0 nu) against rho0 = 1: the equations of METHOD.md are
    invariant (every force and the mass scale by rho0, p = c^2 (rho - rho0)
    and the default pb = rho0 c^2 too; the body's rho_s defaults to rho0, so
    its mass and inertia scale as well), and a factor of 2 is exact in
    binary floating point. Over 300 steps of the ellipse channel (walls with
    extrapolated boundary densities, the body driven by M g): velocities,
    positions and the body's motion equal to 1e-12 (relative; measured
    identical), every density, the pressure (thermo press) and the force
    and torque on the body exactly twice (1e-12), the health
    check's max|rho/rho0 - 1| the same, and within 3% (the weakly
    compressible limit of fix sph/tvf's check). Any rho0 = 1 left in the
    code (the boundary density floor 0.5 rho0, the spacing sqrt(m/rho0),
    the body's mass) breaks the equality."""
    one = _run_scene(300, rho0=1.0)
    two = _run_scene(300, rho0=2.0)
    vscale = np.abs(one["v"]).max()
    assert vscale > 0.01                                  # it flows
    assert np.abs(two["v"] - one["v"]).max() <= 1e-12 * vscale
    assert np.abs(two["x"] - one["x"]).max() <= 1e-12 * LX
    assert np.abs(two["rho"] / one["rho"] - 2).max() <= 1e-12
    assert abs(two["press"] / one["press"] - 2) <= 1e-12, (one["press"], two["press"])
    scale = np.maximum(np.abs(one["body"][:6]), 1e-6)          # X Y theta U V Omega
    assert np.all(np.abs(two["body"][:6] - one["body"][:6]) <= 1e-12 * scale)
    assert np.abs(two["body"][6:9] / one["body"][6:9] - 2).max() <= 1e-12   # Fx Fy torque
    assert abs(two["drho"] - one["drho"]) <= 1e-12 and 0 < one["drho"] < 0.03


# ---------------------------------------------------------------------------
# newton off with walls and the ellipse
# ---------------------------------------------------------------------------

def test_newton_off_with_walls_and_ellipse_equals_newton_on():
    """newton off (ghost pairs computed on both sides, no reverse
    communication of the pair forces, the boundary particles' lever torque
    and the body forces gathered from owned atoms only) against newton on,
    300 steps of the ellipse channel, serial: the same trajectory, the
    summation order alone differing: fluid positions and velocities and the
    body state within 1e-10 of their scales (the bound of the package's
    other exact checks; measured <= 4e-15 of the scale)."""
    on = _run_scene(300, newton="on")
    off = _run_scene(300, newton="off")
    vscale = np.abs(on["v"]).max()
    assert np.abs(off["v"] - on["v"]).max() <= 1e-10 * vscale
    assert np.abs(off["x"] - on["x"]).max() <= 1e-10 * LX
    # scales of the body state: box, box, 1 rad, the fluid's velocity, the
    # same over a, the force, the force times a
    F = np.abs(on["body"][6:8]).max()
    scale = np.array([LX, LX, 1.0, vscale, vscale, vscale / A_, F, F, F * A_])
    assert np.all(np.abs(off["body"][:9] - on["body"][:9]) <= 1e-10 * scale), off["body"] - on["body"]
    assert on["body"][3] > 0.1 and F > 0.1                # the body is carried along


# ---------------------------------------------------------------------------
# fix sph/tvf check no
# ---------------------------------------------------------------------------

def test_check_no_prints_no_warning_where_check_warns(tmp_path):
    """The ellipse channel started from rest: the first density summations
    move the density by ~1e-3 (max|rho/rho0 - 1|, f_tvf[2]). With 'check 10
    1e-5 warn' fix sph/tvf prints its density WARNING; with 'check no' the
    same run (the same deviation, to round-off: the check only reads) prints
    no WARNING of fix sph/tvf or fix rigid/ellipse."""
    logs = {}
    drho = {}
    for name, opts in (("warn", "check 10 1e-5 warn"), ("no", "check no")):
        log = tmp_path / f"{name}.log"
        drho[name] = _run_scene(50, log=log, fluid_opts=opts)["drho"]
        logs[name] = log.read_text()
    assert drho["warn"] > 1e-5 and drho["no"] == pytest.approx(drho["warn"], rel=1e-12)
    assert "WARNING: Fix sph/tvf tvf: step" in logs["warn"] and "the fluid density deviates" in logs["warn"]
    assert "WARNING: Fix sph/tvf" not in logs["no"] and "WARNING: Fix rigid/ellipse" not in logs["no"]


# ---------------------------------------------------------------------------
# fix rigid/ellipse keywords
# ---------------------------------------------------------------------------

def test_bodyforce_yes_and_no():
    """Fluid and body at rest, body force fb = 1 from t = 0, the ellipse on
    the centreline. bodyforce yes (default): a neutrally buoyant body in a
    uniformly accelerating fluid moves with it, U = fb t, until the shear
    from the no-slip walls (0.45 = 5 dx away) reaches it: after 20 steps
    (t = 0.018, diffusion length sqrt(nu t) = 0.13) U/(fb t) is 1 within
    3.5e-3 (measured 17 Dec 2026: 0.99898 at 20 steps; 1.0020, 1.0005 at 5
    and 10; 0.988 at 40, when the walls are felt; bound 3 times the 20-step
    error, rounded up). bodyforce no: the body is only dragged by the fluid
    streaming past it and lags: U/(fb t) < 0.5 (measured 0.40)."""
    t = 20 * DT
    ratio = {}
    for opt in ("yes", "no"):
        r = _run_scene(20, theta0=0.0, Yc=0.0, body_opts=f"bodyforce {opt}")
        ratio[opt] = r["body"][3] / (1.0 * t)
    assert abs(ratio["yes"] - 1) < 3.5e-3, ratio
    assert 0 < ratio["no"] < 0.5, ratio


GAP = 0.03     # below dr = dx = 0.0875 and r_c = 0.2625


def _setup_state(theta0, body_opts, fb=1.0):
    """Body state after 'run 0' (the forces of the setup, fluid at rest),
    the ellipse at gap GAP above the lower wall."""
    th = math.radians(theta0)
    S = math.sqrt(A_ ** 2 * math.sin(th) ** 2 + B_ ** 2 * math.cos(th) ** 2)
    Yc = -D_ + S + GAP
    lmp = _lammps()
    try:
        # (fix rigid/ellipse warns that the gap starts inside the repulsion range)
        lmp.commands_list(ellipse_scene(fb=fb, Xc=2.0, Yc=Yc, theta0=theta0, body_opts=body_opts)
                          + ["run 0"])
        return _body(lmp), S
    finally:
        lmp.close()


@pytest.mark.parametrize("theta0", [0.0, 30.0])
def test_repulsion_cm_eps_dr_umax(theta0):
    """The wall repulsion of METHOD.md 4.2, f = C_m/eps ((gap - dr)/dr)^2
    along the wall normal at the ellipse's point closest to the wall, for an
    ellipse GAP = 0.03 above the lower wall (theta0 0 and 30 deg; the gap is
    y_c - sqrt(a^2 sin^2 + b^2 cos^2) + d, the closest point lies at
    x_e - X = -(a^2 - b^2) sin cos / sqrt(a^2 sin^2 + b^2 cos^2) from the
    centre, so the torque is (x_e - X) f). At setup (run 0) the fluid and
    the SPH contact give the same force in every run; the difference to
    'repulsion no' is the repulsion alone: within 1e-9 of the formula (the
    round-off of subtracting the fluid force) for cm 2, cm 2 with eps 2e-4
    (half), cm 2 with dr 0.06, umax 0.3 (C_m = M umax^2/(2a)) and the
    defaults (umax = |g| d^2/(2 nu), eps 1e-4, dr = dx); dr 0.02 < gap acts
    not at all (flag 0, force as without repulsion). The repulsion flag
    (f_body[12]) is 1 exactly where it acts; the SPH contact flag (f_body[13])
    is 1 with the default wall/sph yes and 0 with wall/sph no."""
    M = math.pi * A_ * B_                          # rho_s = rho0 = 1
    base, S = _setup_state(theta0, "repulsion no")
    assert base[11] == 0 and base[12] == 1       # no repulsion, SPH contact on
    th = math.radians(theta0)
    lever = -(A_ ** 2 - B_ ** 2) * math.sin(th) * math.cos(th) / S
    assert abs(base[9] - GAP) <= 1e-12            # the gap output: the geometry above
    umax_default = 1.0 * D_ ** 2 / (2 * 1.0)
    cases = [("cm 2", 2.0, 1e-4, DX), ("cm 2 eps 2e-4", 2.0, 2e-4, DX),
             ("cm 2 dr 0.06", 2.0, 1e-4, 0.06), ("umax 0.3", M * 0.3 ** 2 / (2 * A_), 1e-4, DX),
             ("", M * umax_default ** 2 / (2 * A_), 1e-4, DX), ("cm 2 dr 0.02", 2.0, 1e-4, 0.02)]
    for opts, cm, eps, dr in cases:
        st, _ = _setup_state(theta0, opts)
        f = cm / eps * ((GAP - dr) / dr) ** 2 if GAP < dr else 0.0
        assert st[11] == (1 if f > 0 else 0), opts
        dF = st[7] - base[7]
        assert abs(dF - f) <= 1e-9 * max(f, abs(base[7]), 1.0), (opts, dF, f)
        assert abs(st[6] - base[6]) <= 1e-9 * max(f, 1.0), opts     # along the normal only
        assert abs((st[8] - base[8]) - lever * f) <= 1e-9 * max(f, 1.0), (opts, st[8] - base[8], lever * f)
    # the two parts of the wall interaction switch separately
    nosph, _ = _setup_state(theta0, "wall/sph no")
    assert nosph[11] == 1 and nosph[12] == 0
    neither, _ = _setup_state(theta0, "wall/sph no repulsion no")
    assert neither[11] == 0 and neither[12] == 0


def test_heavy_body_keeps_its_initial_velocity_vx_vy(tmp_path):
    """vx 0.2, vy 0.05 on a body 1e8 times as dense as the fluid at rest
    (no body force): over 300 steps (t = 0.27) it moves by vx t, vy t, the
    fluid's force changing its path by at most max|F|/M t (t + dt)/2 (M =
    rho_s pi a b; max|F| over every step, from the body's own output; the
    kick-drift-kick sum of dt^2 F/M). Measured 3.2e-9 against vx t = 0.054:
    a displacement that did not follow vx, vy fails by orders of magnitude."""
    rho_s = 1e8
    M = rho_s * math.pi * A_ * B_
    force_file = tmp_path / "F.dat"
    lmp = _lammps()
    try:
        lmp.commands_list(ellipse_scene(fb=0.0, theta0=0.0, body_opts=f"rho_s {rho_s:g} vx 0.2 vy 0.05 umax 1")
                          + ["variable fx equal f_body[7]", "variable fy equal f_body[8]",
                             f"fix fp all print 1 \"${{fx}} ${{fy}}\" file {force_file} screen no",
                             "run 0 post no"])
        X0, Y0 = lmp.extract_fix("body", 0, 1, 0), lmp.extract_fix("body", 0, 1, 1)
        lmp.command("run 300 post no")
        st = _body(lmp)
    finally:
        lmp.close()
    fmax = np.abs(np.loadtxt(force_file, comments="#")).max()
    t = 300 * DT
    bound = fmax / M * t * (t + DT) / 2 + 1e-12
    assert fmax > 0
    assert abs(st[0] - X0 - 0.2 * t) <= bound, (st[0] - X0, 0.2 * t, bound)
    assert abs(st[1] - Y0 - 0.05 * t) <= bound, (st[1] - Y0, 0.05 * t, bound)
    assert abs(st[3] - 0.2) <= fmax / M * t and abs(st[4] - 0.05) <= fmax / M * t


def test_torque_correct_no_leaves_out_eta_times_the_circulation():
    """torque/correct removes eta Gamma from the Laplacian-form torque,
    Gamma = 2 A Omega for a rigid no-slip surface (A = pi a b; the slip part
    is zero at slip 0). A body spinning at Omega = 0.3 in fluid at rest, at
    setup (run 0, the same state in both runs): torque(yes) - torque(no) =
    -eta 2 pi a b Omega within 1e-10 of the no-slip Stokes torque scale
    4 pi eta a b Omega (round-off of the difference)."""
    Om, eta = 0.3, 1.0
    T = {}
    for opt in ("yes", "no"):
        lmp = _lammps()
        try:
            lmp.commands_list(ellipse_scene(fb=0.0, body_opts=f"rho_s 1e8 omega {Om} umax 1 torque/correct {opt}")
                              + ["run 0"])
            T[opt] = lmp.extract_fix("body", 0, 1, 8)
        finally:
            lmp.close()
    scale = 4 * math.pi * eta * A_ * B_ * Om
    assert abs((T["yes"] - T["no"]) - (-eta * 2 * math.pi * A_ * B_ * Om)) <= 1e-10 * scale, T
    assert T["yes"] < 0                                  # the fluid resists the spin


# ---------------------------------------------------------------------------
# viscosity mixing between types: a two-viscosity Couette layer
# ---------------------------------------------------------------------------

def _two_layer_couette(eta1, eta2, explicit12=None, n=20, tend=2.0, dt=3e-4, U=1.0, c=10.0):
    """Walls at y = +-1/2 (n particles across), lower at rest, upper at U;
    fluid type 1 below y = 0 (eta1), type 2 above (eta2); wall types 3 and 4
    take eta1 and eta2. Pair 1-2 mixed by the style, or set explicitly.
    Started on the single-viscosity line U (y + 1/2)."""
    dx = 1.0 / n
    rc = 3 * dx
    lmp = _lammps()
    try:
        cmds = [
            "units lj", "dimension 2", "atom_style sph", "boundary p f p", "comm_modify vel yes",
            f"lattice sq {1 / dx ** 2:.17g} origin 0.5 0.5 0.0",
            f"region box block 0 {10 * dx:.17g} {-0.5 - 3 * dx:.17g} {0.5 + 3 * dx:.17g} "
            f"{-dx / 2:.17g} {dx / 2:.17g} units box",
            "create_box 4 box", "create_atoms 1 box",
            "region up block INF INF 0 INF INF INF units box",
            "region wl block INF INF INF -0.5 INF INF units box",
            "region wu block INF INF 0.5 INF INF INF units box",
            "set region up type 2", "set region wl type 3", "set region wu type 4",
            "group fluid type 1 2", "group lower type 3", "group upper type 4",
            f"mass * {dx * dx:.17g}", "set group all sph/rho 1.0",
            f"pair_style sph/tvf {rc:.17g} c {c}",
            f"pair_coeff 1 1 {eta1}", f"pair_coeff 2 2 {eta2}",
            f"pair_coeff 3 3 {eta1}", f"pair_coeff 4 4 {eta2}",
        ]
        if explicit12 is not None:
            cmds.append(f"pair_coeff 1 2 {explicit12:.17g}")
        cmds += [
            f"neighbor {0.3 * dx:.17g} bin", "neigh_modify every 1 delay 0 check yes",
            f"timestep {dt}", "fix tvf fluid sph/tvf",
            "fix lower lower sph/slip plane 0 -0.5 0 0 1 0",
            f"fix upper upper sph/slip plane 0 0.5 0 0 -1 0 velocity {U} 0 0",
            "fix 2d all enforce2d",
            f"variable u0 atom {U}*(y+0.5)", "velocity fluid set v_u0 0 0 units box",
            f"run {round(tend / dt)}",
        ]
        lmp.commands_list(cmds)
        t = _per_atom(lmp, "type", 1, kind=0)
        x, v = _per_atom(lmp, "x", 3), _per_atom(lmp, "v", 3)
        fluid = t <= 2
        return x[fluid, 1], v[fluid, 0]
    finally:
        lmp.close()


# measured 17 Dec 2026 (n = 20, eta 1 / 0.1, t = 5; t = 10 the same to 2
# digits): relative L2 error of the profile 0.196%, interface velocity (the
# layers within 0.16 of y = 0 fitted by a line on each side, extrapolated to
# y = 0, averaged) +0.69% off U/11; asserted 3 times, rounded up. The
# arithmetic mean 0.55 set as the 1-2 viscosity: L2 4.1%, interface -14.8%.
TWO_LAYER_TOL = dict(l2=6e-3, interface=2.1e-2)


def _interface_velocity(y, u):
    lo = np.polyfit(y[(y < 0) & (y > -0.16)], u[(y < 0) & (y > -0.16)], 1)
    hi = np.polyfit(y[(y > 0) & (y < 0.16)], u[(y > 0) & (y < 0.16)], 1)
    return 0.5 * (np.polyval(lo, 0.0) + np.polyval(hi, 0.0))


def test_two_viscosity_couette_layer():
    """Plane Couette flow through two layers of equal thickness and
    viscosities eta1 = 1 (below) and eta2 = 0.1 (above), the 1-2 pair
    viscosity left to the style's harmonic mean (Morris 1997's
    inter-particle average): the steady profile is piecewise linear with
    the shear stress continuous, eta1 u_i/h = eta2 (U - u_i)/h, so
    u_i = U eta2/(eta1 + eta2) = U/11 at the interface. At t = 5 (the upper
    layer's viscous time h^2/nu2 = 2.5; converged: t = 10 gives the same)
    the profile and the interface velocity are within 3 times the measured
    error (TWO_LAYER_TOL). The arithmetic mean set explicitly as the 1-2
    value misses u_i by 15%, far outside: the test tells the rules apart.
    And the default mixing gives the same flow as 'pair_coeff 1 2' set to
    2 eta1 eta2/(eta1 + eta2), to round-off (1e-13, over 1000 steps)."""
    e1, e2, U = 1.0, 0.1, 1.0
    ui = U * e2 / (e1 + e2)

    def errors(y, u):
        ue = np.where(y < 0, ui * (y + 0.5) / 0.5, ui + (U - ui) * y / 0.5)
        return math.sqrt(np.sum((u - ue) ** 2) / np.sum(ue ** 2)), _interface_velocity(y, u) / ui - 1

    l2, ei = errors(*_two_layer_couette(e1, e2, tend=5.0))
    assert l2 <= TWO_LAYER_TOL["l2"], (l2, ei)
    assert abs(ei) <= TWO_LAYER_TOL["interface"], (l2, ei)
    l2a, eia = errors(*_two_layer_couette(e1, e2, explicit12=0.5 * (e1 + e2), tend=5.0))
    assert abs(eia) > 3 * TWO_LAYER_TOL["interface"], (l2a, eia)
    _, u1 = _two_layer_couette(e1, e2, tend=0.3)
    _, u2 = _two_layer_couette(e1, e2, explicit12=2 * e1 * e2 / (e1 + e2), tend=0.3)
    assert np.abs(u2 - u1).max() <= 1e-13 * U


# ---------------------------------------------------------------------------
# the Wendland kernels in a flow: start-up Poiseuille
# ---------------------------------------------------------------------------

def _startup_centreline(kernel, n=20, c=10.0, dt=2.5e-3, times=(0.125, 0.375, 0.75)):
    """Walls at y = +-1 (no slip), fb = 2 (U0 = 1), n particles across, r_c
    = 3 dx (h = 1.5 dx for Wendland, dx for the quintic), from rest: the
    mean vx of the two layers at |y| = dx/2 at the given times."""
    dx = 2.0 / n
    rc = 3 * dx
    lmp = _lammps()
    out = []
    try:
        lmp.commands_list([
            "units lj", "dimension 2", "atom_style sph", "boundary p f p", "comm_modify vel yes",
            f"lattice sq {1 / dx ** 2:.17g} origin 0.5 0.5 0.0",
            f"region box block 0 {10 * dx:.17g} {-1 - 3 * dx:.17g} {1 + 3 * dx:.17g} "
            f"{-dx / 2:.17g} {dx / 2:.17g} units box",
            "create_box 2 box", "create_atoms 1 box",
            "region w1 block INF INF INF -1 INF INF units box",
            "region w2 block INF INF 1 INF INF INF units box",
            "set region w1 type 2", "set region w2 type 2",
            "group fluid type 1", "region rl block INF INF INF 0 INF INF units box",
            "group wall type 2", "group wl region rl", "group lower intersect wall wl",
            "group upper subtract wall lower",
            f"region mid block INF INF {-dx:.17g} {dx:.17g} INF INF units box",
            "group mid region mid", "group mid intersect mid fluid",
            f"mass * {dx * dx:.17g}", "set group all sph/rho 1.0",
            f"pair_style sph/tvf {rc:.17g} c {c} kernel {kernel}", "pair_coeff * * 1.0",
            f"neighbor {0.3 * dx:.17g} bin", "neigh_modify every 1 delay 0 check yes",
            f"timestep {dt}", "fix tvf fluid sph/tvf bodyforce 2.0 0 0",
            "fix lower lower sph/slip plane 0 -1 0 0 1 0",
            "fix upper upper sph/slip plane 0 1 0 0 -1 0", "fix 2d all enforce2d",
            "compute umid mid reduce ave vx", "thermo_style custom step c_umid", "run 0",
        ])
        done = 0
        for t in times:
            k = round(t / dt)
            lmp.command(f"run {k - done}")
            done = k
            out.append(lmp.extract_compute("umid", 0, 0))
    finally:
        lmp.close()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exact = [float(analytic.startup_poiseuille(dx / 2, t, 1.0, 0.0, 2.0, 1.0)) for t in times]
    return np.array(out), np.array(exact)


# measured 17 Dec 2026 (n = 20, r_c = 3 dx, dt 2.5e-3), relative error of the
# centreline at t = 0.125 / 0.375 / 0.75: wendland/c2 +0.27% / +1.32% / +2.28%,
# wendland/c4 +0.34% / +1.48% / +2.52% (the quintic, h = dx, in the same scene:
# +0.12% / +0.25% / +0.32%); asserted 3 times the largest, rounded up
KERNEL_TOL = {"wendland/c2": 0.07, "wendland/c4": 0.076}


@pytest.mark.parametrize("kernel", ["wendland/c2", "wendland/c4"])
def test_wendland_kernel_startup_poiseuille(kernel):
    """The Wendland kernels (h = r_c/2 = 1.5 dx) in a LAMMPS flow run:
    start-up Poiseuille flow between no-slip walls, 20 particles across,
    against the eigenfunction series (its independent check is
    test_analytic_published.py): the centreline velocity at t = 0.125,
    0.375 and 0.75 (from u ~ fb t to 84% of steady) within KERNEL_TOL
    (3 times the measured error; the Wendland kernels at h = 1.5 dx run
    7-8 times less accurate than the quintic at h = dx here, the error
    growing towards the steady state)."""
    u, ue = _startup_centreline(kernel)
    err = np.abs(u / ue - 1)
    assert err.max() <= KERNEL_TOL[kernel], (kernel, u, ue, err)


# ---------------------------------------------------------------------------
# documented errors no other test triggers
# ---------------------------------------------------------------------------

from test_slip_errors import SETUP   # noqa: E402  (the bad-input scene)

ATOMIC = ["units lj", "dimension 2", "atom_style atomic", "boundary p p p",
          "region b block 0 1 0 1 -0.1 0.1 units box", "create_box 1 b"]

D3 = ["units lj", "dimension 3", "atom_style sph", "boundary p p p", "comm_modify vel yes",
      "lattice sc 1000", "region box block 0 0.3 0 0.3 0 0.3 units box", "create_box 2 box",
      "create_atoms 1 box", "mass * 0.001", "set group all sph/rho 1.0",
      "pair_style sph/tvf 0.3 c 10", "pair_coeff * * 1.0", "fix tvf all sph/tvf"]
TRICLINIC = ["units lj", "dimension 2", "atom_style sph", "boundary p p p",
             "region box prism 0 1 0 1 -0.05 0.05 0.1 0 0 units box", "create_box 1 box"]
# the body band of test_hardening: an ellipse 0.15 x 0.1 cut out of the fluid
BAND = ("region rb block 0.05 0.45 0.05 0.35 INF INF units box\ndelete_atoms region rb\n"
        "create_ellipse_band 2 0.15 0.1 0.25 0.2 0 0.025 0.075\ngroup t2 type 2\n"
        "group inreg region rb\ngroup band intersect t2 inreg\nset group band sph/rho 1.0\n")

POINT = ["units lj", "dimension 2", "boundary p p p", "comm_modify vel yes",
         "region b block 0 1 0 1 -0.1 0.1 units box", "create_box 1 b", "create_atoms 1 single 0.5 0.5 0"]

ERROR_CASES = [
    # pair sph/tvf: a wrong atom style; per-atom masses (atom_style hybrid sph
    # sphere; the pair's check comes before fix sph/tvf's own)
    (POINT[:2] + ["atom_style atomic"] + POINT[2:] + ["mass * 1"],
     "pair_style sph/tvf 0.3 c 10\npair_coeff * * 1\nrun 0", "Pair style sph/tvf requires atom_style sph"),
    (POINT[:2] + ["atom_style hybrid sph sphere"] + POINT[2:] + ["set group all sph/rho 1"],
     "pair_style sph/tvf 0.3 c 10\npair_coeff * * 1\nfix tvf all sph/tvf\nrun 0",
     "Pair style sph/tvf requires per-type masses"),
    # pair sph/tvf: a viscosity not set. The style's own "not set and cannot
    # be mixed" is not reachable: LAMMPS' Pair::init refuses an unset diagonal
    # first, and a pair I,J with both diagonals set is always mixed
    (SETUP, "pair_style zero 0.15\npair_style sph/tvf 0.15 c 10\npair_coeff 1 1 1.0\nrun 0",
     "All pair coeffs are not set"),
    # fix sph/tvf: a density <= 0 at setup
    (SETUP, "set group all sph/rho 0.0\nrun 0", "an atom has density <= 0 or NaN; set it with"),
    # fix sph/tvf without pair_style sph/tvf
    (SETUP, "pair_style zero 0.15\npair_coeff * *\nrun 0", "Fix sph/tvf requires pair_style sph/tvf"),
    # fix sph/slip: wrong atom style
    (ATOMIC, "fix w all sph/slip plane 0 0 0 0 1 0", "Fix sph/slip requires atom_style sph"),
    # fix sph/slip: velocity with surface
    (SETUP, "fix w wall sph/slip surface tvf velocity 1 0 0", "velocity is for plane walls"),
    # fix sph/slip: an empty group
    (SETUP, "group none empty\nfix w none sph/slip plane 0 -0.5 0 0 1 0\nrun 0", "Fix sph/slip w: group none is empty"),
    # fix sph/slip without pair_style sph/tvf (defined before fix sph/tvf, so
    # that its init runs first)
    (SETUP, "unfix tvf\npair_style zero 0.15\npair_coeff * *\nfix w wall sph/slip plane 0 -0.5 0 0 1 0\n"
     "fix tvf fluid sph/tvf\nrun 0", "Fix sph/slip requires pair_style sph/tvf"),
    # fix sph/slip cylinder, fix rigid/ellipse, create_ellipse_band in 3d; a triclinic box
    (D3, "fix w all sph/slip cylinder 0.15 0.15 0.1", "Fix sph/slip: cylinder is for 2d simulations"),
    (D3, "fix b all rigid/ellipse 0.1 0.1 0.15 0.15 0", "Fix rigid/ellipse requires a 2d simulation"),
    (D3, "create_ellipse_band 1 0.1 0.05 0.15 0.15 0 0.02 0.06", "create_ellipse_band requires a 2d simulation"),
    (TRICLINIC, "create_ellipse_band 1 0.2 0.1 0.5 0.5 0 0.05 0.15",
     "create_ellipse_band requires an orthogonal box"),
    # fix rigid/ellipse: a body overlapping another body
    (SETUP, BAND + "fix b band rigid/ellipse 0.15 0.1 0.25 0.2 0 umax 1\nfix s band sph/slip surface b\n"
     "fix b2 band rigid/ellipse 0.15 0.1 0.25 0.2 0 umax 1\nrun 0", "Fix rigid/ellipse b: group overlaps that of fix b2"),
    # fix rigid/ellipse: an empty group
    (SETUP, "group none empty\nfix b none rigid/ellipse 0.1 0.1 0.25 0 0\n"
     "fix s none sph/slip surface b\nrun 0", "Fix rigid/ellipse b: group none is empty"),
]


# fix rigid/ellipse without umax where no U_max can be derived (no body force)
_NOFB = ellipse_scene(fb=0.0, theta0=0.0)
assert _NOFB[-3].startswith("fix body ")
ERROR_CASES.append((_NOFB[:-3], "\n".join(_NOFB[-3:]) + "\nrun 0", "cannot derive U_max (no body force"))

# fix rigid/ellipse: an ellipse that reaches 0.03 into the lower wall at the
# start (its lattice band takes the wall sites inside it)
_OVER = ellipse_scene(Yc=-D_ + B_ - 0.03, theta0=0.0)
ERROR_CASES.append((_OVER, "run 0", "Fix rigid/ellipse body: the ellipse overlaps a wall (gap -0.03)"))


@pytest.mark.parametrize("setup,bad,expect", ERROR_CASES)
def test_documented_error(lammps_module, setup, bad, expect):
    expect_error(lammps_module, setup, bad, expect)
