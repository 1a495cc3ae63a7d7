"""The styles of SPH_SLIP: bad input gives a clear ERROR that names the style
and the argument (real LAMMPS through the Python module). CASES is the
package's bad-input table (81 cases; test_hardening.py has 9 more): each
asserts that the command fails with a LAMMPS error, the message, and no
crash (a crash would end the whole pytest process)."""
import pytest

from conftest import expect_error

SETUP = [
    "units lj", "dimension 2", "atom_style sph", "boundary p f p", "comm_modify vel yes",
    "lattice sq 400 origin 0.5 0.5 0.0",
    "region box block 0 0.5 -0.65 0.65 -0.025 0.025 units box", "create_box 2 box",
    "create_atoms 1 box", "region rw block INF INF INF -0.5 INF INF units box",
    "set region rw type 2", "group fluid type 1", "group wall type 2", "mass * 0.0025",
    "set group all sph/rho 1.0", "pair_style sph/tvf 0.15 c 10", "pair_coeff * * 1.0",
    "neighbor 0.015 bin", "fix tvf fluid sph/tvf",
]

CASES = [
    ("fix w wall sph/slip slip 0.1", "needs a plane, cylinder or surface keyword"),
    ("fix w wall sph/slip plane 0 -0.5 0 0 0 0", "plane normal must not be zero"),
    ("fix w wall sph/slip plane 0 -0.5 0 0 0 1", "normal must lie in the xy plane in 2d"),
    ("fix w wall sph/slip plane 0 -0.5 0 0 1 0 slip -1", "slip length -1 must be >= 0"),
    ("fix w wall sph/slip plane 0 -0.5 0 0 1 0 guard -0.5", "guard -0.5 must be >= 0"),
    ("fix w wall sph/slip plane 0 -0.5 0 0 1 0 velocity 0 1 0", "can only move along itself"),
    ("fix w wall sph/slip plane 0 -0.5 0 0 1 0 bogus 1", "unknown keyword bogus"),
    ("fix w wall sph/slip plane 0 -0.5 0 0 1 0 slip", "keyword slip needs 1 value"),
    # boundary particles on the fluid side of their plane (normal the wrong way)
    ("fix w wall sph/slip plane 0 -0.5 0 0 -1 0\nrun 0", "on the fluid side of its surface"),
    # the boundary group must not hold fluid atoms
    ("fix w all sph/slip plane 0 -0.5 0 0 1 0\nrun 0", "also has atoms of the fluid integrator"),
    ("fix w wall sph/slip surface nosuch\nrun 0", "surface fix nosuch does not exist"),
    ("fix b wall rigid/ellipse -0.5 0.25 0.25 -0.55 0", "semi-axes -0.5 0.25 must be > 0"),
    ("fix b wall rigid/ellipse 0.5 0.25 0.25 -0.55 0 rho_s 0", "rho_s 0 must be > 0"),
    ("fix b wall rigid/ellipse 0.05 0.05 0.25 -0.55 0\nfix s wall sph/slip surface b\nrun 0",
     "particles lie outside the declared ellipse"),
    ("fix b wall rigid/ellipse 1 1 0.25 -0.55 0\nrun 0", "needs a fix sph/slip on its group with 'surface b'"),
    # the Navier forms and the cylindrical container
    ("fix w wall sph/slip plane 0 -0.5 0 0 1 0 navier shear", "navier shear must be gradient or traction"),
    ("fix w wall sph/slip plane 0 -0.5 0 0 1 0 navier", "keyword navier needs 1 value"),
    ("fix w wall sph/slip cylinder 0 0 -1", "cylinder radius -1 must be > 0 and finite"),
    ("fix w wall sph/slip cylinder 0 0 1e400", "Fix sph/slip: 1e400 is not a finite number"),
    ("fix w wall sph/slip cylinder 0 0", "keyword cylinder needs 3 value"),
    ("fix w wall sph/slip cylinder 0 0 1 plane 0 -0.5 0 0 1 0", "plane, cylinder and surface exclude each other"),
    ("fix w wall sph/slip cylinder 0 0 1 velocity 1 0 0", "velocity is for plane walls, not a cylinder"),
    ("fix w wall sph/slip cylinder 1e400 0 0.1", "Fix sph/slip: 1e400 is not a finite number"),
    ("fix w wall sph/slip cylinder 0.45 0 0.1", "cylinder 0.45 0 0.1 must lie inside the box"),
    ("fix t2 fluid sph/tvf density bogus", "density bogus must be kicked or staged"),
    ("fix t2 fluid sph/tvf dt/acoustic 0", "dt/acoustic coefficient 0 must be finite and > 0"),
    ("fix t2 fluid sph/tvf dt/reference 0", "dt/reference 0 must be none or a coefficient > 0"),
    ("fix t2 fluid sph/tvf dt/reference/viscous -1", "dt/reference/viscous -1 must be none or a coefficient > 0"),
    ("fix t2 fluid sph/tvf dt/viscous -0.1", "dt/viscous coefficient -0.1 must be > 0"),
    ("fix t2 fluid sph/tvf dt/reference dt", "Expected floating point parameter instead of 'dt'"),
    ("fix t2 fluid sph/tvf dt/reference 1e400", "Fix sph/tvf: 1e400 is not a finite number"),
    # numbers that overflow to inf (strtod) pass a '> 0' check: refused at parse time
    ("fix t2 fluid sph/tvf dt/acoustic 1e400", "Fix sph/tvf: 1e400 is not a finite number"),
    ("fix t2 fluid sph/tvf dt/auto 1e400", "Fix sph/tvf: 1e400 is not a finite number"),
    ("fix t2 fluid sph/tvf bodyforce 1e400 0 0", "Fix sph/tvf: 1e400 is not a finite number"),
    ("pair_style sph/tvf 0.15 c 1e400", "Pair sph/tvf: 1e400 is not a finite number"),
    ("pair_style sph/tvf 0.15 c 10 pb -1e400", "Pair sph/tvf: -1e400 is not a finite number"),
    ("pair_coeff * * 1e400", "Pair sph/tvf: 1e400 is not a finite number"),
    ("fix w wall sph/slip plane 0 -0.5 0 0 1 0 slip 1e400", "Fix sph/slip: 1e400 is not a finite number"),
    ("fix b wall rigid/ellipse 1e400 0.25 0.25 -0.55 0", "Fix rigid/ellipse: 1e400 is not a finite number"),
    ("fix b wall rigid/ellipse 0.5 0.25 0.25 -0.55 0 rho_s 1e400", "Fix rigid/ellipse: 1e400 is not a finite number"),
    ("fix b wall rigid/ellipse 0.5 0.25 0.25 -0.55 0 force 1e308 1e400", "Fix rigid/ellipse: 1e400 is not a finite number"),
    ("create_ellipse_band 1 0.2 0.1 0.25 0 1e400 0.05 0.15", "create_ellipse_band: 1e400 is not a finite number"),
    # create_ellipse_band
    ("create_ellipse_band 3 0.2 0.1 0.25 0 0 0.05 0.15", "atom type 3 is not between 1 and 2"),
    ("create_ellipse_band 1 0.2 0 0.25 0 0 0.05 0.15", "b 0 must be > 0 and finite"),
    ("create_ellipse_band 1 0.2 0.1 0.25 0 0 0.06 0.15", "dx 0.06 is more than half the smaller semi-axis"),
    ("create_ellipse_band 1 0.2 0.1 0.25 0 0 0.05 -1", "depth -1 must be > 0 and finite"),
    ("create_ellipse_band 1 0.2 0.1 0.25 0 0 0.05 0.02", "depth 0.02 holds no layer"),
    ("create_ellipse_band 1 0.2 0.1 0.25 0 0 0.05", "expected type a b xc yc theta dx depth, got 7"),
    ("create_ellipse_band 1 0.2 0.1 0.25 0.6 0 0.02 0.06",
     "the ellipse leaves the box along a non-periodic direction"),
    # pair_style sph/tvf and pair_coeff
    ("pair_style sph/tvf", "expected a cutoff"),
    ("pair_style sph/tvf -0.15 c 10", "cutoff -0.15 must be > 0"),
    ("pair_style sph/tvf 0.15 c", "keyword c needs a value"),
    ("pair_style sph/tvf 0.15 c -1", "sound speed c -1 must be > 0"),
    ("pair_style sph/tvf 0.15 c 10 rho0 0", "rho0 0 must be > 0"),
    ("pair_style sph/tvf 0.15 c 10 pb -1", "background pressure pb -1 must be >= 0"),
    ("pair_style sph/tvf 0.15 c 10 delta -0.1", "density diffusion delta -0.1 must be >= 0"),
    ("pair_style sph/tvf 0.15 c 10 kernel gauss", "gauss"),
    ("pair_style sph/tvf 0.15 c 10 bogus 1", "unknown keyword bogus"),
    ("pair_style sph/tvf 0.15", "the sound speed keyword c is required"),
    ("pair_coeff * * 1.0 2.0", "expected I J eta"),
    ("pair_coeff * * 0", "viscosity eta 0 must be > 0"),
    ("fix t3 fluid sph/tvf\nrun 0", "allows only one fix sph/tvf"),
    ("comm_modify vel no\nrun 0", "requires ghost velocities: use comm_modify vel yes"),
    ("unfix tvf\n" + "fix w wall sph/slip plane 0 -0.5 0 0 1 0\nrun 0", "requires fix sph/tvf"),
    # fix sph/tvf keywords
    ("fix t2 fluid sph/tvf reset -1", "reset interval -1 must be >= 0"),
    ("fix t2 fluid sph/tvf transport maybe", "transport must be yes or no, not maybe"),
    ("fix t2 fluid sph/tvf dt/auto 0", "dt/auto fraction 0 must be > 0"),
    ("fix t2 fluid sph/tvf check 0 0.03 warn", "check interval 0 must be > 0"),
    ("fix t2 fluid sph/tvf check 10 0 warn", "check density limit 0 must be > 0"),
    ("fix t2 fluid sph/tvf check 10 0.03 shout", "check action must be warn or error, not shout"),
    ("fix t2 fluid sph/tvf bodyforce 1 0 1", "bodyforce z component must be 0 in 2d"),
    ("fix t2 fluid sph/tvf bogus", "unknown keyword bogus"),
    # fix rigid/ellipse keywords and fix sph/slip's surface
    ("fix b wall rigid/ellipse 0.5 0.25 0.25 -0.55 0 repulsion maybe", "repulsion must be yes or no, not maybe"),
    ("fix b wall rigid/ellipse 0.5 0.25 0.25 -0.55 0 eps 0", "eps 0 must be > 0"),
    ("fix b wall rigid/ellipse 0.5 0.25 0.25 -0.55 0 bogus 1", "unknown keyword bogus"),
    ("fix b wall rigid/ellipse 0.5 0.25 0.25 -0.55 0 force 1", "force needs fx fy"),
    ("fix b wall rigid/ellipse 0.5 0.25", "expected a b xc yc theta"),
    ("fix s wall sph/slip surface tvf\nrun 0", "does not describe a surface"),
    ("fix b wall rigid/ellipse 0.5 0.25 0.25 -0.55 0 torque/correct perhaps",
     "torque/correct must be yes or no, not perhaps"),
    ("fix b wall rigid/ellipse 0.5 0.25 0.25 -0.55 0 cm -1", "cm -1 must be > 0"),
    ("fix t2 fluid sph/tvf check", "keyword check needs 1 value"),
    ("fix t2 fluid sph/tvf check 10 0.03", "keyword check needs 3 value"),
]


@pytest.mark.parametrize("bad,expect", CASES)
def test_error_message(lammps_module, bad, expect):
    expect_error(lammps_module, SETUP, bad, expect)


def test_create_ellipse_band_geometry(lammps_module):
    """create_ellipse_band 0.5 x 0.25, dx 0.025, depth 3 dx, across the
    periodic boundary x = +-1: every particle lies inside the ellipse at
    (k + 1/2) dx below the surface for k = 0, 1, 2 (to the sampling error of
    the check); neighbours along a layer are dx apart within 15%, no two
    particles are closer than 0.8 dx; unwrapped by the image flags, the band
    is whole around the centre; z = 0."""
    import numpy as np
    lmp = lammps_module
    dx = 0.025
    lmp.commands_list(["units lj", "dimension 2", "atom_style sph", "boundary p p p",
                       "region box block -1 1 -1 1 -0.0125 0.0125 units box", "create_box 1 box",
                       f"create_ellipse_band 1 0.5 0.25 0.95 0.3 30 {dx} {3 * dx}", "mass * 1"])
    n = lmp.get_natoms()
    x = np.array(lmp.gather_atoms("x", 1, 3)[:]).reshape(n, 3)
    img = np.array(lmp.gather_atoms("image", 0, 1)[:])
    ix = (img & 1023) - 512
    xu = x[:, 0] + 2.0 * ix
    assert (x[:, 0] < -0.5).any() and np.all(xu > 0.4)  # wrapped across x = 1, whole unwrapped
    th = np.radians(30)
    px = (xu - 0.95) * np.cos(th) + (x[:, 1] - 0.3) * np.sin(th)
    py = -(xu - 0.95) * np.sin(th) + (x[:, 1] - 0.3) * np.cos(th)
    # distance to the ellipse by dense sampling of its boundary
    t = np.linspace(0, 2 * np.pi, 20001)
    ex, ey = 0.5 * np.cos(t), 0.25 * np.sin(t)
    dist = np.sqrt((px[:, None] - ex[None, :]) ** 2 + (py[:, None] - ey[None, :]) ** 2).min(axis=1)
    assert np.all((px / 0.5) ** 2 + (py / 0.25) ** 2 < 1)
    layer = np.rint(dist / dx - 0.5)
    assert set(layer.astype(int)) == {0, 1, 2}
    assert np.abs(dist - (layer + 0.5) * dx).max() < 2e-4 * dx  # sampling error of the check
    d = np.sqrt(((np.c_[px, py][:, None, :] - np.c_[px, py][None, :, :]) ** 2).sum(-1))
    np.fill_diagonal(d, np.inf)
    assert d.min() > 0.8 * dx
    for k in (0, 1, 2):  # closed layers: nearest neighbour in the layer about dx
        m = layer == k
        nn = d[np.ix_(m, m)].min(axis=1)
        assert np.abs(nn / dx - 1).max() < 0.15, (k, nn.min() / dx, nn.max() / dx)
    assert np.all(x[:, 2] == 0.0)


def test_create_ellipse_band_folds_at_slender_tips(lammps_module):
    """A slender ellipse 0.5 x 0.1 (radius of curvature b^2/a = 0.02 at the
    tips), dx 0.02, depth 5 dx: the deep layers fold back at the tips; the
    folded parts are left out and no two particles come closer than 0.7 dx;
    every particle lies inside; the band holds as many particles as its
    area over dx^2 within 10%."""
    import numpy as np
    lmp = lammps_module
    dx, a, b = 0.02, 0.5, 0.1
    lmp.commands_list(["units lj", "dimension 2", "atom_style sph", "boundary p p p",
                       "region box block -1 1 -1 1 -0.01 0.01 units box", "create_box 1 box",
                       f"create_ellipse_band 1 {a} {b} 0 0 0 {dx} {5 * dx}", "mass * 1"])
    n = lmp.get_natoms()
    x = np.array(lmp.gather_atoms("x", 1, 3)[:]).reshape(n, 3)
    d = np.sqrt(((x[:, None, :2] - x[None, :, :2]) ** 2).sum(-1))
    np.fill_diagonal(d, np.inf)
    assert d.min() > 0.7 * dx, d.min() / dx
    assert np.all((x[:, 0] / a) ** 2 + (x[:, 1] / b) ** 2 < 1)
    # the band: the points of the ellipse within 5 dx of its surface, its
    # area counted on a fine grid
    t = np.linspace(0, 2 * np.pi, 4001)
    ex, ey = a * np.cos(t), b * np.sin(t)
    g = np.mgrid[-a:a:400j, -b:b:100j].reshape(2, -1).T
    g = g[(g[:, 0] / a) ** 2 + (g[:, 1] / b) ** 2 < 1]
    dist = np.sqrt((g[:, 0:1] - ex) ** 2 + (g[:, 1:2] - ey) ** 2).min(axis=1)
    cell = (2 * a / 399) * (2 * b / 99)
    band_area = (dist < 5 * dx).sum() * cell
    assert abs(n * dx * dx / band_area - 1) < 0.10, (n, band_area / dx ** 2)


def test_thin_band_warns(tmp_path):
    """A wall band thinner than the kernel reaches gives a warning (and runs)."""
    from sph_slip import launch
    log = tmp_path / "log.lammps"
    lmp = launch.instance(log)
    setup = [c.replace("-0.65 0.65", "-0.55 0.65") for c in SETUP]  # 2 wall layers
    lmp.commands_list(setup + ["fix w wall sph/slip plane 0 -0.5 0 0 1 0", "run 0"])
    lmp.close()
    text = log.read_text()
    assert "boundary band is" in text and "add boundary layers" in text


def test_moot_viscous_reference_warns(tmp_path):
    """dt/reference none switches the whole reference step off, so a
    dt/reference/viscous given with it has no effect: a WARNING says so
    (and the run goes on); either keyword alone gives none."""
    from sph_slip import launch
    texts = {}
    for name, opts in (("both", "dt/reference none dt/reference/viscous 0.1"),
                       ("none", "dt/reference none"), ("visc", "dt/reference/viscous 0.1")):
        log = tmp_path / f"log.{name}"
        lmp = launch.instance(log)
        setup = [c.replace("fix tvf fluid sph/tvf", f"fix tvf fluid sph/tvf {opts}") for c in SETUP]
        lmp.commands_list(setup + ["fix w wall sph/slip plane 0 -0.5 0 0 1 0", "run 0"])
        lmp.close()
        texts[name] = log.read_text()
    msg = "dt/reference none switches the reference step off; dt/reference/viscous is ignored"
    assert msg in texts["both"]
    assert msg not in texts["none"] and msg not in texts["visc"]
