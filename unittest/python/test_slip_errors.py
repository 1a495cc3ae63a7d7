"""fix sph/slip and fix rigid/ellipse: bad input gives a clear ERROR that
names the style and the argument (real LAMMPS through the Python module)."""
import pytest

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
    ("fix w wall sph/slip slip 0.1", "needs a plane or a surface keyword"),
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
]


@pytest.mark.parametrize("bad,expect", CASES)
def test_error_message(lammps_module, bad, expect):
    lmp = lammps_module
    lmp.commands_list(SETUP)
    lines = bad.split("\n")
    lmp.commands_list(lines[:-1])
    with pytest.raises(Exception) as err:
        lmp.command(lines[-1])
    assert expect in str(err.value), str(err.value)


def test_thin_band_warns(tmp_path):
    """A wall band thinner than the kernel reaches gives a warning (and runs)."""
    from lammps import lammps
    log = tmp_path / "log.lammps"
    lmp = lammps(cmdargs=["-log", str(log), "-screen", "none", "-nocite"])
    setup = [c.replace("-0.65 0.65", "-0.55 0.65") for c in SETUP]  # 2 wall layers
    lmp.commands_list(setup + ["fix w wall sph/slip plane 0 -0.5 0 0 1 0", "run 0"])
    lmp.close()
    text = log.read_text()
    assert "boundary band is" in text and "add boundary layers" in text
