"""The LAMMPS Python module loads this build's liblammps, with SPH_SLIP."""
import os


def test_module_is_this_build(lammps_module):
    lmp = lammps_module
    assert "SPH_SLIP" in lmp.installed_packages
    assert "SPH" in lmp.installed_packages
    assert lmp.has_style("pair", "sph/tvf")
    assert lmp.has_style("fix", "sph/tvf")
    assert lmp.has_mpi_support
    assert lmp.has_exceptions
    # the library file is the one next to this build's lmp, not Debian's
    libfile = os.path.realpath(lmp.lib._name)
    builddir = os.path.realpath(os.path.dirname(os.environ["SPH_SLIP_LMP"]))
    assert libfile.startswith(builddir), libfile


def test_error_is_a_python_exception(lammps_module):
    lmp = lammps_module
    lmp.commands_list(["units lj", "dimension 2", "atom_style sph",
                       "region b block 0 1 0 1 -0.1 0.1", "create_box 1 b"])
    try:
        lmp.command("pair_style sph/tvf 0.1 c -3")
    except Exception as e:  # LAMMPS exceptions reach Python with the message
        assert "sound speed c -3 must be > 0" in str(e)
    else:
        raise AssertionError("no error for c = -3")
