"""Issue 13 (hardening): input that was accepted silently although it is
nonsense now stops with an ERROR that names the style, the fix and the value;
a legitimate input that was refused (a body across a periodic boundary) runs.
Real LAMMPS through the Python module."""

import pathlib

import numpy as np
import pytest

from conftest import EXAMPLES, ROOT, expect_error, run_lmp
from sph_slip import launch, runner
from test_slip_errors import SETUP

DECKS = pathlib.Path(__file__).resolve().parent / "decks"

WALL = "fix w wall sph/slip plane 0 -0.5 0 0 1 0"
# a body band cut out of the fluid: an ellipse 0.15 x 0.1 at (0.25, 0.2),
# band 3 layers of dx = 0.025 (create_ellipse_band), fluid deleted around it
BODY = ["region rb block 0.05 0.45 0.05 0.35 INF INF units box", "delete_atoms region rb",
        "create_ellipse_band 2 0.15 0.1 0.25 0.2 0 0.025 0.075", "group t2 type 2",
        "group inreg region rb", "group band intersect t2 inreg", "set group band sph/rho 1.0"]
BODY_FIX = ["fix b band rigid/ellipse 0.15 0.1 0.25 0.2 0", "fix s band sph/slip surface b"]

CASES = [
    ("timestep -0.001\nrun 0", "Fix sph/tvf tvf: timestep -0.001 must be > 0"),
    ("run_style respa 2 2\nrun 0", "Fix sph/tvf tvf does not support run_style respa"),
    ("unfix tvf\ngroup none empty\nfix t2 none sph/tvf\nrun 0",
     "Fix sph/tvf t2: group none has no atoms"),
    ("pair_modify compute no\nrun 0", "Fix sph/tvf tvf: pair_modify compute no leaves it without forces"),
    (WALL + " velocity 1 0 1", "wall velocity z component 1 must be 0 in 2d"),
    # h = 0.05, support 0.15: d_E cannot be raised beyond the kernel's reach
    (WALL + " guard 10\nrun 0", "Fix sph/slip w: guard 10 must be <= 3: d_E = g h = 0.5 is beyond"),
    (WALL + "\nfix w2 wall sph/slip plane 0 -0.5 0 0 1 0\nrun 0",
     "Fix sph/slip w: atoms of group wall are also in fix sph/slip w2"),
    # velocity set is in lattice units (dx = 0.05): 0.1 -> 0.005
    ("velocity wall set 0.1 0 0\n" + WALL + "\nrun 0",
     "group wall atoms move 0.005 off the wall's velocity 0 0 0; set"),
    # the ellipse of a band laid into the fluid, the fluid not cut out
    ("\n".join(BODY[:1] + BODY[2:] + BODY_FIX) + "\nrun 0",
     "Fix rigid/ellipse b: 8 fluid atom(s) up to 0.0729 inside the ellipse a=0.15 b=0.1: delete"),
]


@pytest.mark.parametrize("bad,expect", CASES)
def test_error_message(lammps_module, bad, expect):
    expect_error(lammps_module, SETUP, bad, expect)


def test_body_atoms_deleted_between_runs(lammps_module):
    """The body's mass, inertia and frame belong to the atoms it was set up
    with: half of them deleted between runs stops the next run, naming both
    counts (taken from LAMMPS' group count)."""
    lmp = lammps_module
    lmp.commands_list(SETUP + BODY + BODY_FIX + [
        "run 0", "variable n equal count(band)", "print \"before $(v_n)\"",
        "region top block INF INF 0.2 INF INF INF units box", "group topb region top",
        "group gone intersect band topb"])
    before = lmp.extract_variable("n")
    lmp.command("delete_atoms group gone")
    after = lmp.extract_variable("n")
    assert 0 < after < before
    with pytest.raises(Exception) as err:
        lmp.command("run 0")
    assert f"Fix rigid/ellipse b: the body had {before:.0f} atoms and has {after:.0f} now" in str(err.value)


def test_a_wall_moving_with_keyword_velocity_is_accepted(lammps_module):
    """The check of wall velocities leaves a wall that moves by its keyword
    alone: fix sph/slip gives its atoms the wall's velocity."""
    lmp = lammps_module
    lmp.commands_list(SETUP + [WALL + " velocity 0.3 0 0", "run 0"])
    v = np.array(lmp.gather_atoms("v", 1, 3)[:]).reshape(-1, 3)
    t = np.array(lmp.gather_atoms("type", 0, 1)[:])
    assert np.all(v[t == 2] == [0.3, 0.0, 0.0])


# a ring of lattice particles (dx = 0.025) cut from the fluid around (xc, 0.2),
# radius 0.1, core 0.025 deleted; the circle is given twice, at x = xc and xc + 0.5
# (the box is 0.5 wide and periodic in x), so a ring at xc = 0 lies across the boundary
def _ring_deck(xc):
    cyl = lambda name, x, r, side="": f"region {name} cylinder z {x} 0.2 {r} INF INF {side}units box"
    return [
        "units lj", "dimension 2", "atom_style sph", "boundary p f p", "comm_modify vel yes",
        "lattice sq 1600 origin 0.5 0.5 0.0",
        "region box block 0 0.5 -0.65 0.65 -0.0125 0.0125 units box", "create_box 2 box",
        "create_atoms 1 box",
        cyl("co1", xc, 0.1), cyl("co2", xc + 0.5, 0.1),
        cyl("ci1", xc, 0.025, "side out "), cyl("ci2", xc + 0.5, 0.025, "side out "),
        cyl("cc1", xc, 0.025), cyl("cc2", xc + 0.5, 0.025),
        "region b1 intersect 2 co1 ci1", "region b2 intersect 2 co2 ci2",
        "region band union 2 b1 b2", "region core union 2 cc1 cc2",
        "region rw block INF INF INF -0.5 INF INF units box",
        "delete_atoms region core", "set region band type 2", "set region rw type 2",
        "group body region band", "group wall region rw", "group fluid subtract all body wall",
        "mass * 0.000625", "set group all sph/rho 1.0",
        "pair_style sph/tvf 0.075 c 10", "pair_coeff * * 1.0", "neighbor 0.0075 bin",
        "fix tvf fluid sph/tvf dt/auto 1.0",
        f"fix b body rigid/ellipse 0.1 0.1 {xc} 0.2 0 vx 0.5 umax 1",
        "fix s body sph/slip surface b", "fix w wall sph/slip plane 0 -0.5 0 0 1 0",
        "fix 2d all enforce2d",
    ]


def _ring_state(lmp, xc):
    n = lmp.get_natoms()
    x = np.array(lmp.gather_atoms("x", 1, 3)[:]).reshape(n, 3)
    img = np.array(lmp.gather_atoms("image", 0, 1)[:])
    t = np.array(lmp.gather_atoms("type", 0, 1)[:])
    ids = np.array(lmp.gather_atoms("id", 0, 1)[:])
    body = (t == 2) & (x[:, 1] > -0.4)
    xu = x[body, 0] + 0.5 * ((img[body] & 1023) - 512)
    order = np.argsort(ids[body])
    return np.c_[xu, x[body, 1]][order], lmp.extract_fix("b", 0, 1, 0)


def test_body_across_the_periodic_boundary(lammps_module):
    """A body cut from the lattice across the periodic boundary (before: "particles
    lie outside the declared ellipse") is taken with each atom's nearest image;
    over 100 steps it moves as one rigid body (every atom's distance to the
    centre kept to 1e-12) and exactly as the same body away from the boundary
    (centre displacement equal to 1e-12: the scene is periodic in x)."""
    lmp = lammps_module
    lmp.commands_list(_ring_deck(0.0) + ["run 0"])
    p0, X0 = _ring_state(lmp, 0.0)
    r0 = np.hypot(p0[:, 0] - X0, p0[:, 1] - 0.2)
    assert np.all(r0 < 0.1) and p0[:, 0].min() < 0.0 < p0[:, 0].max()   # whole, across x = 0
    lmp.command("run 100")
    p1, X1 = _ring_state(lmp, 0.0)
    Y1 = lmp.extract_fix("b", 0, 1, 1)
    assert np.abs(np.hypot(p1[:, 0] - X1, p1[:, 1] - Y1) - r0).max() < 1e-12

    ref = launch.instance()
    try:
        ref.commands_list(_ring_deck(0.25) + ["run 0", "run 100"])   # the same two setups
        Xr, Yr = ref.extract_fix("b", 0, 1, 0), ref.extract_fix("b", 0, 1, 1)
    finally:
        ref.close()
    assert X1 - 0.0 > 1e-4                         # it moved (vx 0.5)
    assert abs((X1 - 0.0) - (Xr - 0.25)) < 1e-12 and abs(Y1 - Yr) < 1e-12


def test_restart_with_other_axes_refused_other_centre_named(tmp_path):
    """read_restart, then fix rigid/ellipse with other semi-axes: refused (the
    atoms were placed for the restart's); with another centre and angle: the
    restart's body continues and the log says the command's are not used (a
    line, not a WARNING: every restarted body has moved from its start)."""
    rst = tmp_path / "body.rst"
    deck = _ring_deck(0.25)
    lmp = launch.instance()
    lmp.commands_list(deck + ["run 20", f"write_restart {rst}"])
    X = lmp.extract_fix("b", 0, 1, 0)
    lmp.close()
    after = [c for c in deck[deck.index("pair_coeff * * 1.0"):]]

    def reread(body_line, log):
        l = launch.instance(log=log)
        cmds = [f"read_restart {rst}"] + [body_line if c.startswith("fix b ") else c for c in after]
        return l, cmds

    l, cmds = reread("fix b body rigid/ellipse 0.12 0.1 0.25 0.2 0 vx 0.5 umax 1", tmp_path / "a.log")
    try:
        with pytest.raises(Exception) as err:
            l.commands_list(cmds)
        assert "the restart's body has semi-axes 0.1 0.1, the command 0.12 0.1" in str(err.value)
    finally:
        l.close()
    l, cmds = reread("fix b body rigid/ellipse 0.1 0.1 0.3 0.1 45 vx 0.5 umax 1", tmp_path / "b.log")
    try:
        l.commands_list(cmds + ["run 0"])
        assert abs(l.extract_fix("b", 0, 1, 0) - X) < 1e-14
        assert abs(l.extract_fix("b", 0, 1, 1) - 0.2) < 1e-4
    finally:
        l.close()
    text = (tmp_path / "b.log").read_text()
    assert "continuing the restart's body at" in text and "(0.3, 0.1, 45) are not used" in text
    assert "WARNING: Fix rigid/ellipse" not in text


def test_boundary_density_is_bounded_and_reported(tmp_path):
    """A body force of 2000 away from the lower wall (c = 10, h = 0.05): the
    extrapolation p_i = [sum p_f W + g . sum rho_f (x_i - x_f) W] / sum W
    gives densities of -0.03 rho0 and -1.0 rho0 in the first two layers
    (measured with the bound switched off; before 17 Dec 2026 such an atom's
    volume changed sign and it counted as fluid). Now every boundary density is >= 0.5 rho0, the
    bounded ones are reported by the health check, and no wall atom's role
    changes: the wall atoms still get no continuity rate (drho = 0)."""
    log = tmp_path / "log.lammps"
    lmp = launch.instance(log=log)
    try:
        setup = [c if not c.startswith("fix tvf") else
                 "fix tvf fluid sph/tvf bodyforce 0 2000 0 check 1 0.03 warn density kicked"
                 for c in SETUP]
        lmp.commands_list(setup + [WALL, "run 1"])
        rho = np.array(lmp.gather_atoms("rho", 1, 1)[:])
        drho = np.array(lmp.gather_atoms("drho", 1, 1)[:])
        t = np.array(lmp.gather_atoms("type", 0, 1)[:])
    finally:
        lmp.close()
    wall = t == 2
    assert rho[wall].min() == pytest.approx(0.5, rel=1e-15)
    assert np.all(drho[wall] == 0.0)
    text = log.read_text()
    assert "boundary density value(s) of fix sph/slip w raised to 0.5 rho0" in text
    # the health check of a run's log, as the runner reads it into result.json
    assert [f["kind"] for f in runner.health_findings(log)].count("boundary density") == 1


def test_fluid_and_body_momentum_balance_the_outside_forces(tmp_path):
    """bench/in.soak_flagship for 2000 steps from rest (the flagship deck's
    defaults, b/dx 5): the change of the fluid's and the body's x momentum
    equals the impulse of the outside forces, the body force on fluid and
    body (M f_b) minus the force on the two walls' atoms, in x and y (in y
    the walls' large normal forces nearly cancel). Every pair force
    is antisymmetric and the kick takes the mean force of a step, so they
    agree to round-off (measured 4.7e-14 of the body force's impulse over
    4000 steps); bound 1e-10. Atom count constant, no WARNING, no repulsion
    (it would be an outside force the balance leaves out)."""
    from sph_slip import soak
    run_lmp(ROOT / "bench" / "in.soak_flagship", tmp_path,
            {"nsoak": 2000, "nblock": 100, "flagship": EXAMPLES / "ellipse" / "in.ellipse",
             "common": EXAMPLES / "common" / "ellipse_channel.lmp"})
    b = soak.balance(tmp_path)
    assert b["samples"] == 21 and len(b["atoms"]) == 1
    assert abs(b["dP"]) > 0.01 * b["scale"]          # the flow did start: something to balance
    assert b["relative"] < 1e-10 and b["relative_y"] < 1e-10, b
    assert b["warnings"] == 0 and b["repulsion"] == 0


HIDDEN_PEAK_DECK = """\
# start-up Poiseuille (channel.lmp): the density deviation grows slowly
# from the start; the check every 10 steps at a limit it passes late
variable        d equal 1.0
variable        dx equal 0.05
variable        Lx equal 0.5
variable        c equal 10.0
variable        nu equal 1.0
variable        fb equal 2.0
variable        Llo equal 0.0
variable        Lup equal 0.0
variable        vup equal 0.0
variable        reset equal 10
variable        dtfrac equal 1.0
variable        check string "10 ${limit} warn"
include         ${common}
thermo_style    custom step f_tvf[2]
thermo_modify   format float %.10g
thermo          10
run             1500
"""


@pytest.mark.parametrize("limit", [1.0e-4, 1.2e-4, 2.0e-4])
def test_the_log_shows_the_largest_density_deviation_of_the_checks(tmp_path, limit):
    """A density warning repeats only when its value has doubled, so a peak
    between one and two times the last warning went unreported (the
    flagship example's wall passage: 3.04% then 6.07% unseen). At the end of
    a run fix sph/tvf now warns with the largest deviation its checks saw
    when no warning showed it. Asserted: the largest value the warnings and
    the tooling's health summary report equals the largest deviation the
    checks saw (f_tvf[2] at every check step, to the 4 significant digits
    printed). Limits 1e-4 and 1.2e-4: the first warning at 0.0101% and
    0.0122%, the largest, 0.0135% at step 1360, below twice either (measured
    18 Dec 2026): one line at the end says so. 2e-4, above every value: no
    warning at all."""
    deck = tmp_path / "in.peak"
    deck.write_text(HIDDEN_PEAK_DECK)
    out = run_lmp(deck, tmp_path, {"common": EXAMPLES / "common" / "channel.lmp", "limit": limit})
    rows = []
    log = (tmp_path / "log.lammps").read_text()
    for block in log.split("Step ")[1:]:
        for line in block.split("Loop time")[0].splitlines()[1:]:
            v = line.split()      # warnings come between the thermo lines
            if len(v) == 2 and v[0].isdigit():
                rows.append((int(v[0]), float(v[1])))
    seen = max(dev for step, dev in rows if step % 10 == 0)
    found = [f for f in runner.parse_health(out) if f["kind"] == "density"]
    if seen <= limit:
        assert not found, found
        return
    reported = max(f["value"] for f in found)
    assert abs(reported - 100.0 * seen) <= 5e-4 * 100.0 * seen, (reported, 100.0 * seen)
    first = found[0]["value"]
    extra = [f for f in found if "not reported before" in f["line"]]
    assert len(extra) == (1 if 100.0 * seen <= 2.0 * first else 0), found


def test_the_end_of_run_warning_is_of_that_run(tmp_path):
    """The end-of-run density warning (above) names the largest deviation of
    the checks of the run it ends, if no warning of that run showed it. A
    'run N pre no' continues the run before it without a setup (the
    tooling's steady runs are such segments): it reports only a peak above
    every one reported since the last setup, as one long run would. Before
    24 Dec 2026 each such segment repeated the last run's peak (a scenario 1
    case had its 6.06% seven times). Runs of 1500, 300 (pre no) and 300
    steps at limit 7e-5: run 1 ends with its hidden peak (0.0135%), run 2's
    own peak (0.0083%, measured) is above the limit but below that and is
    not reported, run 3 (a setup: a new run) ends with its own peak. No
    finding is repeated; each end-of-run warning lies in its run and equals
    the largest deviation of that run's checks."""
    limit = 7.0e-5
    deck = tmp_path / "in.peak3"
    deck.write_text(HIDDEN_PEAK_DECK + "run             300 pre no post no\nrun             300\n")
    out = run_lmp(deck, tmp_path, {"common": EXAMPLES / "common" / "channel.lmp", "limit": limit})
    log = (tmp_path / "log.lammps").read_text()
    runs = []                     # per run: the check rows and the end-of-run findings
    for block in log.split("Step ")[1:]:
        body = block.partition("Loop time")[0]
        rows = [(int(v[0]), float(v[1])) for v in (l.split() for l in body.splitlines()[1:])
                if len(v) == 2 and v[0].isdigit()]
        ends = [f for f in runner.parse_health(body) if "not reported before" in f["line"]]
        runs.append((rows, ends))
    assert len(runs) == 3
    found = [f for f in runner.parse_health(out) if f["kind"] == "density"]
    assert len({(f["step"], f["value"]) for f in found}) == len(found), found
    peaks = []
    for rows, ends in runs:
        first, last = rows[0][0], rows[-1][0]
        peaks.append(max(dev for step, dev in rows if step % 10 == 0 and step > first))
        for f in ends:
            assert first < f["step"] <= last, (f, first, last)
            assert f["value"] == pytest.approx(100.0 * peaks[-1], rel=5e-4), (f, peaks[-1])
    assert len(runs[0][1]) == 1 and len(runs[2][1]) == 1, runs
    assert limit < peaks[1] < peaks[0] and not runs[1][1], (peaks, runs[1][1])


FIELD_DECK = """\
# a Taylor-Green vortex in the periodic unit box (30 x 30, c = 10) with its
# pressure field in the initial density (|rho/rho0 - 1| up to 0.5%), the
# health check every 10 steps at a limit inside that range
variable        dx equal 1.0/30
include         ${box}
variable        ux atom -cos(2*PI*x)*sin(2*PI*y)
variable        uy atom  sin(2*PI*x)*cos(2*PI*y)
variable        rho_init atom 1.0-0.25*(cos(4*PI*x)+cos(4*PI*y))/100.0
velocity        all set v_ux v_uy 0.0 units box
set             group all sph/rho v_rho_init
displace_atoms  all random 0.1 0.1 0.0 48281 units lattice
pair_style      sph/tvf $(3*v_dx) c 10.0 rho0 1.0
pair_coeff      * * 0.01
neighbor        $(0.3*v_dx) bin
fix             tvf all sph/tvf reset 10 check 10 ${limit} warn
fix             2d all enforce2d
compute         rhoatom all sph/rho/atom
thermo_style    custom step f_tvf[2] f_tvf[7] f_tvf[9] f_tvf[10]
thermo_modify   format float %.15g
thermo          10
dump            d all custom 10 rho.dump id type x y c_rhoatom
dump_modify     d format float %.17g sort id
run             200
"""


@pytest.mark.parametrize("np_", [1, 2])
def test_the_density_check_reports_the_fields_rms_and_count(tmp_path, np_):
    """fix sph/tvf's vector elements 9 and 10 are the rms of |rho/rho0 - 1|
    over the fluid and the number of fluid atoms above the check limit, and
    each density warning names both, so that a single atom's outlier can be
    told from a compressed field. Asserted against the atoms' densities of a
    dump at the last step (max, rms to 1e-12 relative, the count exactly),
    serially and on 2 ranks (the MPI sums), and every warning's numbers
    against the thermo row of its step (the 3 significant digits printed)
    and its position against the atom of the largest deviation in the dump
    of that step."""
    limit = 2.0e-3
    deck = tmp_path / "in.field"
    deck.write_text(FIELD_DECK)
    out = run_lmp(deck, tmp_path, {"limit": limit, "box": DECKS / "unit_box_2d.lmp"}, np=np_)
    rows = {}
    log = (tmp_path / "log.lammps").read_text()
    for block in log.split("Step ")[1:]:
        for line in block.split("Loop time")[0].splitlines()[1:]:
            v = line.split()
            if len(v) == 5 and v[0].isdigit():
                rows[int(v[0])] = [float(x) for x in v[1:]]
    lines = (tmp_path / "rho.dump").read_text().splitlines()
    n = int(lines[3])
    frames = {int(lines[k + 1]): np.array([[float(x) for x in l.split()] for l in lines[k + 9:k + 9 + n]])
              for k in range(0, len(lines), 9 + n)}
    assert sorted(frames) == list(range(0, 201, 10))
    data = frames[200]
    dev = np.abs(data[:, 4] - 1.0)    # every atom is fluid, rho0 = 1
    dmax, nfluid, rms, above = rows[200]
    assert nfluid == len(dev)
    assert dmax == pytest.approx(dev.max(), rel=1e-12)
    assert rms == pytest.approx(np.sqrt(np.mean(dev ** 2)), rel=1e-12)
    assert above == (dev > limit).sum() and 0 < above < nfluid    # the check has something to count
    found = [f for f in runner.parse_health(out) if f["kind"] == "density"]
    assert found and all("rms" in f for f in found)
    worst = max(found, key=lambda f: f["value"])
    assert runner.health_summary(found, rms=True) == f"density {worst['value']:.3g}% (rms {worst['rms']:.3g}%)"
    assert runner.health_summary(found) == f"density {worst['value']:.3g}%"
    for f in found:
        dmax, nfluid, rms, above = rows[f["step"]]
        assert (f["above"], f["nfluid"]) == (above, nfluid), f
        assert f["rms"] == pytest.approx(100.0 * rms, rel=5e-3), f
        # the position it names is the atom's with the largest deviation
        # (what sph_slip.locate places relative to the body and the walls)
        # (an atom of equal deviation, up to round-off, may be the one named)
        atoms = frames[f["step"]]
        dev_s = np.abs(atoms[:, 4] - 1.0)
        tops = atoms[dev_s >= dev_s.max() * (1.0 - 1e-12)]
        assert any(f"at ({t[2]:.4g}, {t[3]:.4g}, 0)" in f["line"] for t in tops), (f["line"], tops)


@pytest.mark.parametrize("neigh, warns", [("", True), ("neigh_modify every 1 delay 10 check yes", True),
                                          ("neigh_modify every 2 delay 0 check yes", True),
                                          ("neigh_modify every 1 delay 0 check yes once yes", True),
                                          ("neigh_modify every 1 delay 0 check no", False),
                                          ("neigh_modify every 1 delay 0 check yes", False)])
def test_neighbor_settings_that_can_miss_pairs_are_named(tmp_path, neigh, warns):
    """Every pass takes its pairs from lists built with the skin as margin,
    which holds only when LAMMPS may rebuild at every step. LAMMPS 2021's
    default (delay 10) does not, nor every 2 or once yes: pair sph/tvf names
    the setting at init (one warning per run) and says what to use; every 1
    delay 0 with check yes (or check no: a build at every step) gives none."""
    deck = tmp_path / "in.neigh"
    deck.write_text("\n".join(SETUP + [WALL, neigh, "run 0"]) + "\n")
    out = run_lmp(deck, tmp_path, {})
    n = out.count("WARNING: Pair sph/tvf: neigh_modify every")
    assert n == (1 if warns else 0), out[-3000:]
    if warns:
        assert "use neigh_modify every 1 delay 0 check yes" in out
