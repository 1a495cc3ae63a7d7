"""The vectorised pair kernels of pair sph/tvf (pair_style ... simd, issue 14):
each variant this CPU runs (the others are skipped, with the reason)
reproduces the scalar kernel over 1000 steps on a slip channel, on the
flagship ellipse (b/dx 5, Re 10) and on periodic boxes in 2D and 3D (both
kernel families, density diffusion, newton off, boundary atoms; 2 ranks),
on LAMMPS' half list (simd/layout list) and on clusters (simd/layout
clusters, 2D and 3D: the same pairs in another order, so as lane sums);
momentum of a periodic box is conserved to round-off as with the scalar
kernel; a box whose atoms and ghosts fill LAMMPS' per-atom arrays exactly
(nall = nmax) too; bad values of the keywords and of SPH_SLIP_SIMD stop with
a message.

Per pair the variants do the scalar kernel's operations in the same order
(no FMA contraction; src/SPH_SLIP/sph_simd.h). With simd/sum ordered the
sums of atom i are added in the list order as well, and the output must be
identical; with simd/sum lanes (the default) each lane sums its share, and
the output must agree to 1e-9 relative (issue 14) over 1000 steps (500 on
one 3D box that amplifies round-off tenfold per 250 steps: see BOXES). The
differences measured are printed (pytest -s)."""
import os
import pathlib
import platform
import re

import numpy as np
import pytest

from conftest import EXAMPLES, expect_error, run_lmp
from sph_slip.machine import cpu_flags

DECKS = pathlib.Path(__file__).resolve().parent / "decks"
BOX = DECKS / "in.simd_box"
BOX2D = DECKS / "unit_box_2d.lmp"       # the periodic unit box of the small inline decks
CHANNEL_DECK = DECKS / "in.simd_channel"
CHANNEL = EXAMPLES / "common" / "channel.lmp"
FLAGSHIP = EXAMPLES / "ellipse" / "in.ellipse"
ELLIPSE_COMMON = EXAMPLES / "common" / "ellipse_channel.lmp"
RTOL = 1e-9


X86 = platform.machine() in ("x86_64", "AMD64")
FLAGS = cpu_flags()
NEEDS = {"avx2": ("avx2", "fma"), "avx512": ("avx512f", "avx512dq")}


def _portable_built():
    """The build has the portable kernel (GCC's generic vectors: every host
    the package builds on with GCC; not with clang or -DSPH_SLIP_NO_SIMD)."""
    from sph_slip import launch
    lmp = launch.instance()
    try:
        lmp.commands_list(["units lj", "dimension 2", "atom_style sph", "region b block 0 1 0 1 -0.1 0.1",
                           "create_box 1 b", "pair_style sph/tvf 0.1 c 10 simd portable"])
        return True
    except Exception:
        return False
    finally:
        lmp.close()


PORTABLE = _portable_built()


def runs_here(variant):
    if variant == "portable":
        return PORTABLE
    return X86 and all(f in FLAGS for f in NEEDS[variant])


def _why_not(variant):
    if variant == "portable":
        return "this build has no portable kernel (GCC only)"
    if not X86:
        return f"not an x86-64 host: no {variant} kernel in this build"
    missing = [f for f in NEEDS[variant] if f not in FLAGS]
    return f"this CPU lacks {', '.join(missing)}: the {variant} kernel cannot run here"


VARIANTS = [pytest.param(v, id=v, marks=pytest.mark.skipif(not runs_here(v), reason=_why_not(v)))
            for v in ("avx2", "avx512", "portable")]
# the sums of atom i per lane or in list order on the half list, or per lane
# on the cluster layout
SUMS = ["lanes", "ordered", "clusters"]
# doubles per vector, as the log names them
WIDTH = {"scalar": 1, "portable": 2, "avx2": 4, "avx512": 8}
# what simd auto takes: the widest variant the CPU runs
BEST = "avx512" if runs_here("avx512") else "avx2" if runs_here("avx2") else "scalar"


class _env:
    """Set environment variables for the runs inside a with block."""

    def __init__(self, **kv):
        self.kv = kv

    def __enter__(self):
        self.old = {k: os.environ.get(k) for k in self.kv}
        for k, v in self.kv.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v

    def __exit__(self, *exc):
        for k, v in self.old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def layout_env(sum):
    """The environment of a mode of SUMS: simd/sum and simd/layout."""
    return dict(SPH_SLIP_SIMD_SUM="lanes" if sum == "clusters" else sum,
                SPH_SLIP_SIMD_LAYOUT="clusters" if sum == "clusters" else "list")


def run_variant(variant, deck, cwd, variables, np=1, sum="lanes"):
    """Run a deck with the pair kernel forced through SPH_SLIP_SIMD,
    SPH_SLIP_SIMD_SUM and SPH_SLIP_SIMD_LAYOUT (for decks whose pair_style
    line has no simd keywords); checks the log names the variant and the
    layout."""
    cwd.mkdir(parents=True, exist_ok=True)
    with _env(SPH_SLIP_SIMD=variant, **layout_env(sum)):
        out = run_lmp(deck, cwd, variables, np=np)
    assert f"Pair sph/tvf: pair kernel {variant} ({WIDTH[variant]} double" in out, out[-2000:]
    assert ("(simd/layout clusters)" in out) == (sum == "clusters"), out[-2000:]
    return out


def assert_same(ref, got, cols, what, sum):
    """got agrees with ref to RTOL relative (per column, against the column's
    largest magnitude), and for simd/sum ordered bit for bit."""
    assert ref.shape == got.shape, (what, ref.shape, got.shape)
    worst = 0.0
    for c in cols:
        scale = max(np.abs(ref[:, c]).max(), 1e-300)
        rel = np.abs(ref[:, c] - got[:, c]).max() / scale
        worst = max(worst, rel)
        assert rel <= RTOL, f"{what}: column {c} differs by {rel:.3e} relative"
    print(f"\n{what} {'simd/layout' if sum == 'clusters' else 'simd/sum'} {sum}: "
          f"largest relative difference {worst:.2e}")
    # (off x86-64 the compiler may fuse the scalar loops' products into FMAs,
    # which the vector variants do not: sph_simd.h)
    if sum == "ordered" and X86:
        assert np.array_equal(ref, got), f"{what}: within {RTOL} but not identical with simd/sum ordered"


# ---------------------------------------------------------------- scenes

@pytest.fixture(scope="module")
def channel_ref(tmp_path_factory):
    """The scalar kernel on the slip channel (L = 0.2 d below, 0.5 d above),
    quintic and Wendland C2, 1000 steps."""
    refs = {}
    for kernel, rcfac in (("quintic", 3.0), ("wendland/c2", 2.0)):
        wd = tmp_path_factory.mktemp("channel_scalar")
        run_variant("scalar", CHANNEL_DECK, wd, {"common": CHANNEL, "kernel": kernel, "rcfac": rcfac})
        refs[kernel] = np.loadtxt(wd / "state.dump", skiprows=9)
    return refs


@pytest.mark.parametrize("kernel,rcfac", [("quintic", 3.0), ("wendland/c2", 2.0)])
@pytest.mark.parametrize("sum", SUMS)
@pytest.mark.parametrize("variant", VARIANTS)
def test_slip_channel_reproduces_scalar(tmp_path, channel_ref, variant, sum, kernel, rcfac):
    run_variant(variant, CHANNEL_DECK, tmp_path, {"common": CHANNEL, "kernel": kernel, "rcfac": rcfac},
                sum=sum)
    got = np.loadtxt(tmp_path / "state.dump", skiprows=9)
    ref = channel_ref[kernel]
    assert np.abs(ref[:, 4]).max() > 0.01    # the flow has started
    assert_same(ref, got, range(2, 6), f"channel {kernel} {variant}", sum)


# the flagship deck at b/dx 5, Re 10 (dt = 2.5e-4 from dt/auto): 1000 steps,
# the body's state every 100
FLAGSHIP_VARS = {"common": ELLIPSE_COMMON, "res": 5, "Re": 10, "beta": 1.4, "tend": 0.25,
                 "traj": "traj.dat"}


@pytest.fixture(scope="module")
def flagship_ref(tmp_path_factory):
    wd = tmp_path_factory.mktemp("flagship_scalar")
    out = run_variant("scalar", FLAGSHIP, wd, FLAGSHIP_VARS)
    assert "for 1000 steps" in out, "the flagship case is meant to run 1000 steps"
    return np.loadtxt(wd / "traj.dat", comments="#")


@pytest.mark.parametrize("sum", SUMS)
@pytest.mark.parametrize("variant", VARIANTS)
def test_flagship_ellipse_reproduces_scalar(tmp_path, flagship_ref, variant, sum):
    run_variant(variant, FLAGSHIP, tmp_path, FLAGSHIP_VARS, sum=sum)
    got = np.loadtxt(tmp_path / "traj.dat", comments="#")
    assert flagship_ref.shape[0] >= 10
    assert_same(flagship_ref, got, range(1, 7), f"flagship {variant}", sum)


BOXES = {
    "2d-quintic": {"dim": 2},
    "3d-quintic-boundary": {"dim": 3, "n": 10, "slab": 1},
    "2d-wendland-c2-delta-boundary": {"dim": 2, "kernel": "wendland/c2", "rcfac": 2.0, "delta": 0.1,
                                      "slab": 1},
    # this scene amplifies round-off: 3.5 times from step 250 to 500, then
    # about 10 times per 250 steps: any other order of the same sums differs from the scalar kernel's
    # (list lanes / clusters, avx2, 24 Dec 2026) by 1.8e-12 / 4.5e-12 at step
    # 250, 6.3e-12 / 1.4e-11 at 500, 7.9e-11 / 1.5e-10 at 750 and 5.8e-10 /
    # 1.2e-9 at 1000, so at 1000 steps the 1e-9 bound would measure the
    # order of the sums, not the kernel: 500 steps here
    "3d-wendland-c4-newton-off-boundary": {"dim": 3, "n": 10, "kernel": "wendland/c4", "rcfac": 2.0,
                                           "newton": "off", "slab": 1, "nsteps": 500},
    # a second viscosity for the fluid-boundary pairs: the vector force loop
    # looks eta up per lane (with one viscosity it takes a constant)
    "2d-quintic-two-viscosities-boundary": {"dim": 2, "slab": 1, "eta2": 0.05},
    "2d-quintic-newton-off-boundary": {"dim": 2, "newton": "off", "slab": 1},
}
# for 2 ranks only: split along z (the cluster columns' z bands meet the
# rank boundary), newton on, density diffusion, Wendland C2
Z_SPLIT = ("3d-wendland-c2-delta-boundary-z-split",
           {"dim": 3, "n": 10, "kernel": "wendland/c2", "rcfac": 2.0, "delta": 0.1, "slab": 1,
            "px": 1, "py": 1, "pz": 2})


def cluster_skip(sum, params):
    """The cluster layout runs scenes with one viscosity."""
    if sum == "clusters" and params.get("eta2"):
        pytest.skip("the cluster layout takes one viscosity (else an error: test_cluster_layout_errors)")


def run_box(tmp_path, variant, scene, np=1, sum="lanes", **extra):
    """scene: a name in BOXES, or (name, variables)."""
    name, params = (scene, BOXES[scene]) if isinstance(scene, str) else scene
    wd = tmp_path / f"{variant}-{sum}-{name}-np{np}"
    wd.mkdir(parents=True, exist_ok=True)
    env = layout_env(sum)
    with _env(SPH_SLIP_SIMD_LAYOUT=env["SPH_SLIP_SIMD_LAYOUT"]):
        out = run_lmp(BOX, wd, dict(params, simd=variant, sum=env["SPH_SLIP_SIMD_SUM"], **extra), np=np)
    assert f"Pair sph/tvf: pair kernel {variant} ({WIDTH[variant]} double" in out
    assert ("(simd/layout clusters)" in out) == (sum == "clusters")
    return out, np_load(wd / "state.dump")


def np_load(path):
    return np.loadtxt(path, skiprows=9)


@pytest.mark.parametrize("scene", list(BOXES))
@pytest.mark.parametrize("sum", SUMS)
@pytest.mark.parametrize("variant", VARIANTS)
def test_periodic_box_reproduces_scalar(tmp_path, variant, sum, scene):
    cluster_skip(sum, BOXES[scene])
    _, ref = run_box(tmp_path, "scalar", scene)
    _, got = run_box(tmp_path, variant, scene, sum=sum)
    assert_same(ref, got, range(2, 8), f"box {scene} {variant}", sum)


# The 2D box at n = 122: 14884 atoms and 1500 ghosts (3 layers of a cutoff of
# 3.3 dx with the skin), nall = 16384 = LAMMPS' first per-atom allocation
# (nmax), so the vectorised kernels' padding record at index nall is the
# first one past every per-atom array of LAMMPS (the bug found on 17 Dec 2026
# read atom->type there).
NMAX_BOX = {"dim": 2, "n": 122}


@pytest.mark.parametrize("sum", SUMS)
@pytest.mark.parametrize("variant", VARIANTS)
def test_nall_equal_to_nmax_reproduces_scalar(tmp_path, lammps_module, variant, sum):
    lmp = lammps_module
    lmp.commands_list([f"variable {k} index {v}" for k, v in dict(NMAX_BOX, nsteps=0, simd=variant,
                                                                  out=str(tmp_path / "s0.dump")).items()])
    lmp.file(str(BOX))
    nall = lmp.extract_global("nlocal") + lmp.extract_global("nghost")
    assert nall == lmp.extract_global("nmax") == 16384, (nall, lmp.extract_global("nmax"))
    _, ref = run_box(tmp_path, "scalar", ("nmax", NMAX_BOX), nsteps=50)
    _, got = run_box(tmp_path, variant, ("nmax", NMAX_BOX), nsteps=50, sum=sum)
    assert_same(ref, got, range(2, 8), f"box nall = nmax {variant}", sum)


@pytest.mark.parametrize("sum", SUMS)
@pytest.mark.parametrize("variant", VARIANTS)
def test_two_ranks_reproduce_scalar_on_two_ranks(tmp_path, variant, sum):
    """Ghost atoms of a neighbouring rank (newton on and off; a 3D box split
    along z): 200 steps."""
    scenes = ("2d-wendland-c2-delta-boundary", "3d-wendland-c4-newton-off-boundary", Z_SPLIT)
    if sum == "clusters":
        scenes += ("2d-quintic-newton-off-boundary",)
    for scene in scenes:
        name = scene if isinstance(scene, str) else scene[0]
        _, ref = run_box(tmp_path, "scalar", scene, np=2, nsteps=200)
        _, got = run_box(tmp_path, variant, scene, np=2, nsteps=200, sum=sum)
        assert_same(ref, got, range(2, 8), f"box {name} {variant}, 2 ranks", sum)


def _momentum(out, label):
    for line in out.splitlines():
        if line.startswith(label + " "):
            v = line.split()
            return np.array([float(x) for x in v[1:4]]), float(v[5])
    raise AssertionError(f"{label} not printed")


# drift of the total momentum over 1000 steps, relative to sum |m v|: the
# scalar kernel gives 1e-16 to 1e-15 (measured 17 Dec 2026); the bound is
# round-off of 1000 steps, far below any physical change (the net momentum
# itself is 0.1 of the scale)
MOMENTUM_TOL = 1e-12


@pytest.mark.parametrize("layout", ["list", "clusters"])
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("variant", [pytest.param("scalar", id="scalar")] + VARIANTS)
def test_periodic_box_conserves_momentum(tmp_path, variant, dim, layout):
    """On clusters the force on i and on j of a pair are summed in other
    orders, so each pair conserves momentum to round-off only, not to the
    bit: the same bound holds."""
    if layout == "clusters" and variant == "scalar":
        pytest.skip("the cluster layout needs a vector kernel")
    scene = "2d-quintic" if dim == 2 else "3d-quintic-boundary"
    out, _ = run_box(tmp_path, variant, scene, slab=0, sum="clusters" if layout == "clusters" else "lanes")
    p0, scale = _momentum(out, "momentum0")
    p1, _ = _momentum(out, "momentum1")
    assert abs(p0[0]) > 0.05 * scale    # a net momentum to keep
    drift = np.abs(p1 - p0).max() / scale
    print(f"\nmomentum {dim}D {variant} {layout}: drift {drift:.2e} of sum |m v| over 1000 steps")
    assert drift <= MOMENTUM_TOL, f"momentum drift {drift:.3e} of sum |m v|"


# ---------------------------------------------------------------- keyword

SETUP = ["units lj", "dimension 2", "atom_style sph", "region box block 0 1 0 1 -0.1 0.1",
         "create_box 1 box"]


@pytest.mark.parametrize("variant", [v for v in ("avx2", "avx512") if not runs_here(v)] or
                         [pytest.param("avx512", marks=pytest.mark.skip(reason="this CPU runs every variant"))])
def test_forcing_a_variant_the_cpu_lacks_stops(lammps_module, variant):
    expect = (f"Pair sph/tvf: simd {variant} (width {4 if variant == 'avx2' else 8}): "
              "this CPU does not support it") if X86 else f"this build has no {variant} kernel"
    expect_error(lammps_module, SETUP, f"pair_style sph/tvf 0.1 c 10 simd {variant}", expect)


@pytest.mark.parametrize("bad,expect", [
    ("pair_style sph/tvf 0.1 c 10 simd sse9", "unknown simd variant sse9 (auto, scalar, portable, avx2, avx512)"),
    ("pair_style sph/tvf 0.1 c 10 simd", "keyword simd needs a value"),
    ("pair_style sph/tvf 0.1 c 10 simd AVX2", "unknown simd variant AVX2"),
    ("pair_style sph/tvf 0.1 c 10 simd/sum exact", "simd/sum exact must be lanes or ordered"),
])
def test_bad_simd_keyword_stops(lammps_module, bad, expect):
    expect_error(lammps_module, SETUP, bad, expect)


@pytest.mark.parametrize("params,setting,expect", [
    ({"dim": 2, "simd": "scalar"}, {"SPH_SLIP_SIMD_LAYOUT": "clusters"},
     "Pair sph/tvf: SPH_SLIP_SIMD_LAYOUT clusters needs a vector kernel (simd portable, avx2 or avx512), not scalar"),
    ({"dim": 2, "sum": "ordered"}, {"SPH_SLIP_SIMD_LAYOUT": "clusters"},
     "Pair sph/tvf: SPH_SLIP_SIMD_LAYOUT clusters sums per lane: not with simd/sum ordered"),
    ({"dim": 2, "slab": 1, "eta2": 0.05}, {"SPH_SLIP_SIMD_LAYOUT": "clusters"},
     "Pair sph/tvf: SPH_SLIP_SIMD_LAYOUT clusters needs one viscosity for every type pair; use list"),
    ({"dim": 2}, {"SPH_SLIP_SIMD_LAYOUT": "tiles"},
     "Pair sph/tvf: SPH_SLIP_SIMD_LAYOUT=tiles must be auto, list or clusters"),
])
def test_cluster_layout_errors(tmp_path, params, setting, expect):
    """What the cluster layout cannot run stops with a message that names
    the setting, before the first step."""
    if not runs_here("avx2") and params.get("simd") != "scalar":
        pytest.skip("no vector kernel on this CPU")
    with _env(**setting):
        with pytest.raises(RuntimeError) as err:
            run_lmp(BOX, tmp_path, dict({"simd": BEST, "nsteps": 10}, **params))
    assert expect in str(err.value)


SPARSE_DECK = """\
# a 2D box shrink-wrapped in y, 20 x 20 fluid atoms and one more far above
# them: the cluster grid would span ${far} / (2 dx) rows for 401 atoms
variable        dx equal 1.0/20
units           lj
dimension       2
atom_style      sph
boundary        p s p
comm_modify     vel yes
lattice         sq $(1.0/v_dx^2) origin 0.5 0.5 0.0
region          box block 0 1 0 $(v_far+1) $(-0.5*v_dx) $(0.5*v_dx) units box
create_box      1 box
region          fl block 0 1 0 1 INF INF units box
create_atoms    1 region fl
create_atoms    1 single 0.5 ${far} 0.0 units box
mass            * $(v_dx^2)
variable        ux atom 0.1*sin(2*PI*y)*(y<1)
velocity        all set v_ux 0.0 0.0 units box
displace_atoms  all random 0.1 0.1 0.0 48281 units lattice
set             group all sph/rho 1.0
pair_style      sph/tvf $(3*v_dx) c 10 rho0 1.0
pair_coeff      * * 0.02
neighbor        $(0.3*v_dx) bin
neigh_modify    every 1 delay 0 check yes
fix             tvf all sph/tvf reset 10
fix             2d all enforce2d
run             200
write_dump      all custom state.dump id type x y vx vy modify sort id format float %.17g
"""


@pytest.mark.skipif(not runs_here("avx2"), reason="no vector kernel on this CPU")
def test_clusters_take_the_list_when_the_atoms_are_spread_far(tmp_path):
    """The clusters' sorting grid grows with the box of the atoms, not with
    their number: with one atom 5000 length units (1e5 spacings) above the
    others (50 000 rows of 41 bins, 2e6 cells for 401 atoms; the limit is
    16 cells an atom plus 2^20) the style warns and runs the half list, on
    the same trajectory as simd/layout list; 10 length units (4e3 cells)
    keeps the clusters."""
    deck = tmp_path / "in.sparse"
    deck.write_text(SPARSE_DECK)
    dumps = {}
    for layout, far in (("clusters", 5000.0), ("list", 5000.0), ("clusters", 10.0)):
        wd = tmp_path / f"{layout}-{far}"
        with _env(SPH_SLIP_SIMD=BEST, SPH_SLIP_SIMD_SUM="lanes", SPH_SLIP_SIMD_LAYOUT=layout):
            out = run_lmp(deck, wd, {"far": far})
        warned = "cells of the cluster grid for" in out
        assert warned == (layout == "clusters" and far > 100), out[-3000:]
        assert ("(simd/layout clusters)" in out) == (layout == "clusters")
        dumps[layout, far] = np.loadtxt(wd / "state.dump", skiprows=9)
    assert np.array_equal(dumps["clusters", 5000.0], dumps["list", 5000.0])
    assert np.isfinite(dumps["clusters", 10.0]).all()


@pytest.mark.parametrize("edit,expect", [
    (("sph/tvf reset 10", "sph/tvf reset 10 density kicked"),
     "Pair sph/tvf: SPH_SLIP_SIMD_LAYOUT clusters: fix sph/tvf density kicked loops over the list; use list"),
    (("neigh_modify    every 1", "neigh_modify    exclude type 1 2 every 1"),
     "Pair sph/tvf: SPH_SLIP_SIMD_LAYOUT clusters does not apply neigh_modify exclude or include; use list"),
    # a sub-style of hybrid: LAMMPS sums the virial of all sub-styles from the
    # forces (fdotr), which the cluster layout cannot give
    (("pair_style      sph/tvf $(v_rcfac*v_dx)", "pair_style      hybrid/overlay zero 0.1 sph/tvf $(v_rcfac*v_dx)"),
     "Pair sph/tvf: SPH_SLIP_SIMD_LAYOUT clusters is not for a sub-style of pair_style hybrid"),
])
@pytest.mark.skipif(not runs_here("avx2"), reason="no vector kernel on this CPU")
def test_cluster_layout_errors_of_the_fix_and_the_list(tmp_path, edit, expect):
    """The kicked density (its force loop is the scalar one), neighbour
    exclusions (the cluster list has none) and pair_style hybrid stop with
    clusters asked for; with auto they take the list, which the log says."""
    deck = tmp_path / "in.box"
    text = BOX.read_text()
    assert edit[0] in text
    text = text.replace(edit[0], edit[1])
    if "hybrid" in edit[1]:
        text = text.replace("pair_coeff      * * 0.02", "pair_coeff      * * zero\npair_coeff      * * sph/tvf 0.02")
    deck.write_text(text)
    with _env(SPH_SLIP_SIMD_LAYOUT="clusters"):
        with pytest.raises(RuntimeError) as err:
            run_lmp(deck, tmp_path / "clusters", {"simd": BEST, "nsteps": 10, "slab": 1})
    assert expect in str(err.value)
    with _env(SPH_SLIP_SIMD_LAYOUT=None):
        out = run_lmp(deck, tmp_path / "auto", {"simd": BEST, "nsteps": 10, "slab": 1})
    assert f"Pair sph/tvf: pair kernel {BEST} (" in out and "(simd/layout clusters)" not in out


def test_bad_simd_layout_keyword_stops(lammps_module):
    expect_error(lammps_module, SETUP, "pair_style sph/tvf 0.1 c 10 simd/layout tiles",
                 "Pair style sph/tvf: simd/layout tiles must be auto, list or clusters")


def test_simd_auto_takes_the_best_variant_and_logs_it(tmp_path):
    with _env(SPH_SLIP_SIMD=None, SPH_SLIP_SIMD_SUM=None):
        out = run_lmp(BOX, tmp_path, {"simd": "auto", "nsteps": 10})
    assert f"Pair sph/tvf: pair kernel {BEST} (" in out and "chosen by the CPU (simd auto)" in out, \
        [l for l in out.splitlines() if "pair kernel" in l]


@pytest.mark.parametrize("name,value,expect", [
    ("SPH_SLIP_SIMD", "fastest", "Pair sph/tvf: SPH_SLIP_SIMD=fastest: unknown simd variant"),
    ("SPH_SLIP_SIMD_SUM", "exact", "Pair sph/tvf: SPH_SLIP_SIMD_SUM=exact must be lanes or ordered"),
])
def test_bad_environment_variable_stops(tmp_path, name, value, expect):
    with _env(**{name: value}):
        with pytest.raises(RuntimeError) as err:    # a deck without the simd keywords
            run_lmp(CHANNEL_DECK, tmp_path, {"common": CHANNEL, "nsteps": 10})
    assert expect in str(err.value)


def test_keyword_takes_precedence_over_the_environment(tmp_path):
    with _env(SPH_SLIP_SIMD=BEST):
        out = run_lmp(BOX, tmp_path, {"simd": "scalar", "nsteps": 10})
    assert "Pair sph/tvf: pair kernel scalar (1 double per vector, chosen by the simd keyword)" in out


@pytest.mark.parametrize("variant", VARIANTS)
def test_output_does_not_change_a_lane_sum_run(tmp_path, variant):
    """The flagship deck with lane sums, with and without a dump every 50
    steps: the same trajectory, bit for bit. LAMMPS requests an energy tally
    on every thermo and dump step; the force loop used to fall back to the
    scalar kernel on such steps, whose sums differ from the lanes' in the
    last bits, so the output settings changed the run (measured before the
    fix: traj.dat differed from the first thermo step on). A per-pair virial
    still takes the scalar loop (not the case here: newton on, fdotr)."""
    runs = {}
    for dump in (0, 50):
        wd = tmp_path / f"dump{dump}"
        run_variant(variant, FLAGSHIP, wd, dict(FLAGSHIP_VARS, dump=dump))
        runs[dump] = (wd / "traj.dat").read_bytes()
    assert (tmp_path / "dump50" / "flow.dump").stat().st_size > 0
    assert runs[0] == runs[50]


VIRIAL_DECK = """\
# a 2D periodic box, 24 x 24, with a shear wave and random displacements:
# the pair virial through compute pressure (newton on: LAMMPS' fdotr sum of
# the forces) and, with peratom yes, through compute stress/atom
variable        dx equal 1.0/24
include         ${box}
variable        ux atom 0.1*sin(2*PI*y)
velocity        all set v_ux 0.0 0.0 units box
set             group all sph/rho 1.0
displace_atoms  all random 0.2 0.2 0.0 4711 units lattice
pair_style      sph/tvf $(3*v_dx) c 10.0 rho0 1.0
pair_coeff      * * 0.05
neighbor        $(0.3*v_dx) bin
# LAMMPS 2021's default delay 10 lets atoms move past the skin here
# (dangerous builds): each layout then misses other pairs
neigh_modify    delay 0 every 1 check yes
fix             tvf all sph/tvf reset 10
fix             2d all enforce2d
compute         p all pressure NULL virial
if "${peratom} == yes" then &
  "compute s all stress/atom NULL virial" &
  "compute ssum all reduce sum c_s[1] c_s[2] c_s[4]" &
  "thermo_style custom step c_p[1] c_p[2] c_p[4] c_ssum[1] c_ssum[2] c_ssum[3]" &
else "thermo_style custom step c_p[1] c_p[2] c_p[4]"
thermo_modify   format float %.17g norm no
thermo          25
run             200
"""


def _thermo_rows(log_text):
    rows = []
    for block in log_text.split("Step ")[1:]:
        for line in block.split("Loop time")[0].splitlines()[1:]:
            v = line.split()
            if v and v[0].isdigit():
                rows.append([float(x) for x in v])
    return np.array(rows)


@pytest.mark.parametrize("variant", VARIANTS)
def test_pair_virial_on_the_vector_path(tmp_path, variant):
    """The pressure's virial on thermo steps, which the vector force loop
    computes since it no longer hands energy requests to the scalar loop
    (newton on: LAMMPS' fdotr sum of the forces; with newton off LAMMPS
    asks for the pair's per-pair tally, and the scalar loop still runs on
    such steps), equals the scalar kernel's: bit for bit with simd/sum
    ordered (the forces are), to 1e-9 with lane sums and on clusters (whose
    force loop sums the virial of its pairs: fdotr would count an owned atom
    and a periodic image's owner, not the image; this gave 3.2 times the
    scalar xx virial before), with newton on and off, clusters also on 2
    ranks; and a per-atom virial (compute stress/atom, the scalar loop's
    per-pair tally) sums to the same global virial, -sum(s)/area = P, to
    1e-10 relative of its size."""
    deck = tmp_path / "in.virial"
    deck.write_text(VIRIAL_DECK)
    for newton in ("on", "off"):
        _virial_runs(tmp_path / newton, deck, variant, newton)
    wd = tmp_path / "peratom"
    run_variant(variant, deck, wd, {"peratom": "yes", "newton": "on", "box": BOX2D})
    rows = _thermo_rows((wd / "log.lammps").read_text())
    area = 1.0                       # the unit box (2D: LAMMPS' volume is the area)
    p, s = rows[:, 1:4], -rows[:, 4:7] / area
    assert np.abs(p - s).max() <= 1e-10 * np.abs(p).max(), (p, s)


def _virial_runs(root, deck, variant, newton):
    ref = None
    runs = [("scalar", "lanes", 1), (variant, "ordered", 1), (variant, "lanes", 1)]
    if variant != "scalar":
        runs += [(variant, "clusters", 1), (variant, "clusters", 2)]
    for kernel, sum_, np_ in runs:
        wd = root / f"{kernel}-{sum_}-np{np_}"
        run_variant(kernel, deck, wd, {"peratom": "no", "newton": newton, "box": BOX2D}, np=np_, sum=sum_)
        rows = _thermo_rows((wd / "log.lammps").read_text())
        assert rows.shape == (9, 4) and np.abs(rows[1:, 1:]).min() > 0    # a virial to compare
        if ref is None:
            ref = rows
        elif sum_ == "ordered" and X86:    # (see assert_same)
            assert np.array_equal(rows, ref)
        else:    # relative to the largest virial component (not the step column)
            assert np.abs(rows[:, 1:] - ref[:, 1:]).max() <= RTOL * np.abs(ref[:, 1:]).max()


VIRIAL_DECK_3D = """\
# a 3D periodic box, 10 x 10 x 10, with shear in x and z and random
# displacements: the six components of the pair virial (compute pressure)
variable        dx equal 1.0/10
units           lj
dimension       3
atom_style      sph
boundary        p p p
newton          ${newton}
comm_modify     vel yes
lattice         sc $(1.0/v_dx^3) origin 0.5 0.5 0.5
region          box block 0 1 0 1 0 1 units box
create_box      1 box
create_atoms    1 box
mass            * $(v_dx^3)
variable        ux atom 0.1*sin(2*PI*y)
variable        uz atom 0.05*sin(2*PI*x+1)
velocity        all set v_ux 0.0 v_uz units box
set             group all sph/rho 1.0
displace_atoms  all random 0.2 0.2 0.2 4711 units lattice
pair_style      sph/tvf $(3*v_dx) c 10.0 rho0 1.0
pair_coeff      * * 0.05
neighbor        $(0.3*v_dx) bin
neigh_modify    delay 0 every 1 check yes
fix             tvf all sph/tvf reset 10
compute         p all pressure NULL virial
thermo_style    custom step c_p[1] c_p[2] c_p[3] c_p[4] c_p[5] c_p[6]
thermo_modify   format float %.17g norm no
thermo          25
run             200
"""


@pytest.mark.parametrize("variant", VARIANTS)
def test_cluster_virial_in_3d(tmp_path, variant):
    """The six virial components of a 3D box on clusters (the force loop's
    own sum over its pairs, as in 2D) equal the scalar kernel's to 1e-9
    relative of the largest, on 1 and 2 ranks, with newton on. With newton
    off LAMMPS asks for the per-pair tally on the thermo steps, which the
    scalar loop gives: there the test checks the clusters' trajectory in
    between."""
    deck = tmp_path / "in.virial3d"
    deck.write_text(VIRIAL_DECK_3D)
    for newton in ("on", "off"):
        ref = None
        for kernel, sum_, np_ in (("scalar", "lanes", 1), (variant, "clusters", 1), (variant, "clusters", 2)):
            wd = tmp_path / f"{newton}-{kernel}-{sum_}-np{np_}"
            run_variant(kernel, deck, wd, {"newton": newton}, np=np_, sum=sum_)
            rows = _thermo_rows((wd / "log.lammps").read_text())
            assert rows.shape == (9, 7)
            if ref is None:
                ref = rows
                # every component is there to compare (off-diagonal ones too)
                assert (np.abs(ref[1:, 1:]).max(axis=0) > 1e-3 * np.abs(ref[1:, 1:]).max()).all(), ref
                continue
            rel = np.abs(rows[:, 1:] - ref[:, 1:]).max() / np.abs(ref[:, 1:]).max()
            print(f"\nvirial 3D newton {newton} {variant} clusters {np_} rank(s): {rel:.2e} relative")
            assert rel <= RTOL, rel


@pytest.mark.parametrize("variant", VARIANTS)
def test_cluster_virial_with_the_contact_pass(tmp_path, variant):
    """With a body pressed onto a wall the contact pass runs after the
    cluster force loop and adds the virial of its pairs itself (fdotr is not
    summed on clusters): the pressure's virial of the flagship deck (beta
    1.1 pressed onto the lower wall, as test_prune's pressed-ellipse) equals
    the scalar kernel's to 1e-9 relative of its largest component."""
    text = FLAGSHIP.read_text()
    assert "thermo_style    custom step time" in text and "\nthermo          2000" in text
    text = re.sub(r"thermo_style    custom step time.*", "compute pv all pressure NULL virial\n"
                  "thermo_style    custom step c_pv[1] c_pv[2] c_pv[4]\n"
                  "thermo_modify   format float %.17g norm no", text)
    deck = tmp_path / "in.pressed"
    deck.write_text(text.replace("\nthermo          2000", "\nthermo          20"))
    variables = {"common": ELLIPSE_COMMON, "res": 3, "Re": 1, "beta": 1.1, "Lup": 100, "Y0": 0.0,
                 "theta0": 30, "body_opts": "force 0 -40", "csound": 10, "tend": 0.6, "traj": "traj.dat"}
    ref = None
    for kernel, sum_ in (("scalar", "lanes"), (variant, "clusters")):
        wd = tmp_path / f"{kernel}-{sum_}"
        run_variant(kernel, deck, wd, variables, sum=sum_)
        rows = _thermo_rows((wd / "log.lammps").read_text())
        traj = np.loadtxt(wd / "traj.dat")
        assert (traj[:, 10] > 0).any()                     # the contact pass ran
        if ref is None:
            ref = rows
            continue
        assert rows.shape == ref.shape and rows.shape[0] > 10
        rel = np.abs(rows[:, 1:] - ref[:, 1:]).max() / np.abs(ref[:, 1:]).max()
        print(f"\npressed ellipse {variant} clusters: virial differs by {rel:.2e} relative")
        assert rel <= RTOL, rel
