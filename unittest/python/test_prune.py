"""The pruned pair list of pair sph/tvf (keyword prune, issue 14; doc/speed.rst,
"The pruned list").

With a neighbor skin of a spacing the pair style visits LAMMPS' list pruned
to cutoff + 0.3 dx, without boundary-boundary pairs, and prunes again after
each LAMMPS build and whenever an atom has moved more than half the prune
skin. The pairs it drops are beyond the cutoff at every step until the next
pruning (the Verlet argument on the prune skin), or pairs no pass reads, so
they add exact zeros: with simd/sum ordered (sums in list order) the output
must be identical, bit for bit, to the same run on LAMMPS' list as built
(prune no, the same neighbor skin, so the same LAMMPS builds and atom
order). The runs must prune more often than LAMMPS builds, or the
displacement trigger is not tested. Every kernel variant the CPU runs, newton
on and off, density staged and kicked, body-wall contact, 1 and 2 ranks.
These runs take LAMMPS' half list (simd/layout list: ordered sums, or the
environment below); the cluster layout of the vector passes does not
read the pruned list, and its prune auto prunes nothing (the last tests).
"""
import re

import numpy as np
import pytest

from conftest import EXAMPLES, expect_error, run_lmp
from test_simd import BEST, CHANNEL, CHANNEL_DECK, ELLIPSE_COMMON, FLAGSHIP, SETUP, _env, runs_here

PRUNINGS = re.compile(r"Pair sph/tvf: (\d+) prunings of the neighbour list in this run")
BUILDS = re.compile(r"Neighbor list builds = (\d+)")

# the slip channel of test_simd (1000 steps from rest under the body force),
# and beta 1.1 pressed onto the lower wall (force 40, wall interaction on:
# body-wall contact pairs are boundary-boundary pairs that must stay)
SCENES = {
    "channel": (CHANNEL_DECK, {"common": CHANNEL}, "state.dump"),
    # newton off: the boundary sums take only the pairs with an owned
    # boundary atom; density kicked: the scalar force loop with continuity
    "channel-newton-off": (CHANNEL_DECK, {"common": CHANNEL, "newton": "off"}, "state.dump"),
    "channel-kicked": (CHANNEL_DECK, {"common": CHANNEL, "fluid_opts": "density kicked"}, "state.dump"),
    "pressed-ellipse": (FLAGSHIP, {"common": ELLIPSE_COMMON, "res": 3, "Re": 1, "beta": 1.1, "Lup": 100,
                                   "Y0": 0.0, "theta0": 30, "body_opts": "force 0 -40", "csound": 10,
                                   "tend": 0.6, "traj": "traj.dat"}, "traj.dat"),
}
VARIANTS = ["scalar"] + [v for v in ("avx2", "avx512") if runs_here(v)]
# the flagship at b/dx 5, Re 10 (2 ranks)
FLAGSHIP_SCENE = (FLAGSHIP, {"common": ELLIPSE_COMMON, "res": 5, "Re": 10, "beta": 1.4, "tend": 0.3,
                             "traj": "traj.dat"}, "traj.dat")


def _run(tmp_path, scene, variant, prune, np=1, **extra):
    deck, variables, out_file = SCENES[scene] if scene in SCENES else FLAGSHIP_SCENE
    wd = tmp_path / f"{scene}-{variant}-{prune}-np{np}"
    wd.mkdir(parents=True)
    with _env(SPH_SLIP_SIMD=variant, SPH_SLIP_SIMD_SUM="ordered"):
        out = run_lmp(deck, wd, dict(variables, skinfac=1.0, prune=prune, **extra), np=np)
    return out, (wd / out_file).read_bytes()


@pytest.mark.parametrize("scene", list(SCENES))
@pytest.mark.parametrize("variant", VARIANTS)
def test_pruned_list_gives_the_same_run_bit_for_bit(tmp_path, scene, variant):
    out_no, ref = _run(tmp_path, scene, variant, "no")
    out, got = _run(tmp_path, scene, variant, "auto")
    assert "visit LAMMPS' list as built (prune no)" in out_no
    assert "pruned to cutoff + " in out and "without the boundary-boundary pairs no pass reads" in out
    prunings = int(PRUNINGS.findall(out)[-1])
    builds = int(BUILDS.findall(out)[-1])
    assert builds == int(BUILDS.findall(out_no)[-1])       # the same LAMMPS builds
    print(f"\n{scene} {variant}: {prunings} prunings, {builds} LAMMPS builds")
    assert prunings > 2 * builds, (prunings, builds)      # the displacement trigger fired
    if scene == "pressed-ellipse":                        # the contact pass ran
        traj = np.loadtxt(tmp_path / f"{scene}-{variant}-auto-np1" / "traj.dat")
        assert (traj[:, 10] > 0).any()
    assert got == ref, f"{scene} {variant}: the pruned list changed the output"


@pytest.mark.parametrize("variant", sorted({"scalar", BEST}))
def test_pruned_list_on_two_ranks(tmp_path, variant):
    """Each rank prunes its own list on its own schedule: the flagship at
    b/dx 5, Re 10 on 2 ranks (the body and its band cross the ranks'
    boundary) as on LAMMPS' list."""
    _, ref = _run(tmp_path, "flagship", variant, "no", np=2)
    out, got = _run(tmp_path, "flagship", variant, "auto", np=2)
    assert int(PRUNINGS.findall(out)[-1]) > 2 * int(BUILDS.findall(out)[-1])
    assert got == ref


def test_prunings_are_counted_per_run_also_without_setup(tmp_path):
    """The end-of-run count of prunings is of that run: a run continued by
    two 'run 150 pre no post no' segments (the tooling's steady runs), which
    have no setup, prunes as often in all as one run of the same steps (the
    same trajectory), so the three counts add up to the single run's. Before
    24 Dec 2026 each segment counted the earlier prunings again."""
    seg = tmp_path / "in.segments"
    seg.write_text(CHANNEL_DECK.read_text() + "run             150 pre no post no\n" * 2)
    base = {"common": CHANNEL, "skinfac": 1.0}
    with _env(SPH_SLIP_SIMD_LAYOUT="list"):
        one = [int(n) for n in PRUNINGS.findall(run_lmp(CHANNEL_DECK, tmp_path / "one", dict(base, nsteps=600)))]
        three = [int(n) for n in PRUNINGS.findall(run_lmp(seg, tmp_path / "three", dict(base, nsteps=300)))]
    assert len(one) == 1 and len(three) == 3 and min(three) > 0, (one, three)
    assert sum(three) == one[0], (one, three)


def test_prune_auto_only_with_a_skin_that_pays(tmp_path):
    """auto prunes to 0.1 cutoff only when the neighbor skin is at least
    0.2 cutoff (on LAMMPS' half list); an explicit prune skin is taken as
    given."""
    base = {"common": CHANNEL, "nsteps": 20}
    with _env(SPH_SLIP_SIMD_LAYOUT="list"):
        _prune_auto_runs(tmp_path, base)


def _prune_auto_runs(tmp_path, base):
    out = run_lmp(CHANNEL_DECK, tmp_path / "small", dict(base, skinfac=0.3))
    assert "as built (prune auto: the neighbor skin is below 0.2 cutoff)" in out
    out = run_lmp(CHANNEL_DECK, tmp_path / "large", dict(base, skinfac=1.0))
    m = re.search(r"pruned to cutoff \+ (\S+) \(neighbor skin (\S+)\)", out)
    dx = 2.0 / 20      # in.simd_channel: N = 20 across 2 d, d = 1
    assert m and float(m.group(1)) == pytest.approx(0.3 * dx) and float(m.group(2)) == pytest.approx(dx)
    out = run_lmp(CHANNEL_DECK, tmp_path / "given", dict(base, skinfac=0.3, prune=0.02))
    assert "pruned to cutoff + 0.02 (neighbor skin 0.03)" in out


@pytest.mark.parametrize("bad,expect", [
    ("pair_style sph/tvf 0.1 c 10 prune -0.01", "prune skin -0.01 must be > 0 (or auto, no)"),
    ("pair_style sph/tvf 0.1 c 10 prune 0", "prune skin 0 must be > 0 (or auto, no)"),
    ("pair_style sph/tvf 0.1 c 10 prune yes", "prune yes must be auto, no or a distance > 0"),
    ("pair_style sph/tvf 0.1 c 10 prune", "keyword prune needs a value"),
])
def test_bad_prune_keyword_stops(lammps_module, bad, expect):
    expect_error(lammps_module, SETUP, bad, expect)


@pytest.mark.skipif(not runs_here("avx2"), reason="the cluster layout needs a vector kernel")
def test_cluster_layout_prunes_nothing_by_default_and_a_given_prune_changes_nothing(tmp_path):
    """simd/layout clusters: the pair passes loop over clusters, so prune
    auto prunes nothing (logged). A given prune skin still prunes the list
    that the boundary sums and the contact pass visit; they add the same
    terms in the same order, and the cluster passes do not depend on it, so
    the run is the same bit for bit (lane sums: both runs take the same
    order). The pressed ellipse has boundary sums and body-wall contact."""
    deck, variables, out_file = SCENES["pressed-ellipse"]
    runs = {}
    for prune in ("auto", "0.03"):
        wd = tmp_path / f"clusters-{prune}"
        with _env(SPH_SLIP_SIMD=BEST, SPH_SLIP_SIMD_SUM="lanes", SPH_SLIP_SIMD_LAYOUT="clusters"):
            out = run_lmp(deck, wd, dict(variables, skinfac=1.0, prune=prune))
        assert "(simd/layout clusters)" in out
        runs[prune] = (out, (wd / out_file).read_bytes())
    assert "as built (prune auto: the cluster layout does not read a pruned list)" in runs["auto"][0]
    assert "pruned to cutoff + 0.03" in runs["0.03"][0]
    assert int(PRUNINGS.findall(runs["0.03"][0])[-1]) > 0
    assert runs["auto"][1] == runs["0.03"][1]


def test_prune_skin_beyond_the_neighbor_skin_stops(tmp_path):
    with pytest.raises(RuntimeError) as err:
        run_lmp(CHANNEL_DECK, tmp_path, {"common": CHANNEL, "nsteps": 10, "skinfac": 0.3, "prune": 0.05})
    assert "Pair style sph/tvf: prune skin 0.05 exceeds the neighbor skin 0.03" in str(err.value)
