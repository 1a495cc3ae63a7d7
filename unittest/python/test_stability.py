"""Stability of the default method and the reporting of its known failures
(doc/stability.rst; the full map is bench/stability_map.py).

1. The flagship deck (examples/ellipse/in.ellipse) with the default method
   (transport velocity, density reset every 10 steps, chi_eos = 0, d_E guard,
   wall interaction, automatic time step) at coarse resolution (b/dx = 3),
   short runs, across the paper's range: beta 1.1, 1.4, 2.0 at Re 1 and 10,
   and a case with a large slip length on the upper wall.  No error, finite
   output, the fluid between the walls, the ellipse off both walls, and the
   fluid density within 3% of rho0 (except beta 1.1 at Re 1, where the
   measured excess is asserted instead; see DENSITY_EXCEEDED), and the rms
   of the fluid's density deviation below 1% in every case.
2. Known failures stop with a message or show in the output, and the judge
   of the stability map (sph_slip.stability, drawn by bench/stability_map.py)
   names them.
"""
import re

import numpy as np
import pytest

from conftest import EXAMPLES, run_lmp
from sph_slip import stability
from sph_slip.runner import parse_health

FLAGSHIP = EXAMPLES / "ellipse" / "in.ellipse"
ELLIPSE_COMMON = EXAMPLES / "common" / "ellipse_channel.lmp"
A = 0.5            # semi-major axis of the flagship scene (2a = 1)
DRHO_MAX = 0.03    # the weakly compressible limit of the study (Mach 0.1 gives ~1%)


def _dump_frames(path):
    """(step, array[id type x y vx vy rho]) of every frame of flow.dump
    (columns taken by name from its ITEM: ATOMS line)."""
    lines = path.read_text().splitlines()
    frames, i = [], 0
    while i < len(lines):
        assert lines[i].startswith("ITEM: TIMESTEP")
        step = int(lines[i + 1])
        n = int(lines[i + 3])
        cols = lines[i + 8].split()[2:]
        data = np.array([[float(x) for x in l.split()] for l in lines[i + 9:i + 9 + n]])
        data = data[:, [cols.index(c) for c in ("id", "type", "x", "y", "vx", "vy", "c_rhoatom")]]
        frames.append((step, data))
        i += 9 + n
    return frames


# ---------------------------------------------------------------------------
# 1. the default method across the paper's range, coarse and short
# ---------------------------------------------------------------------------

# (beta, Re, Lup/d, Llo/d, tend).  tend: at Re 1, t = 1 is 1 to 3.3 viscous
# times d^2/nu (d = beta a); at Re 10 the acoustic limit of dt is 10 times
# smaller (c = 10 U0) and t = 0.2 takes about as many steps (~1000).  The
# scene picks the sound speed from the flow it will have (Morris, Fox and
# Zhu 1997; examples/common/ellipse_channel.lmp): at Re 1 the body-force
# criterion binds (c = 14-19 U0), with slip the peak of the slip profile
# (free slip on the upper wall: 4 U0, c = 40; 2 d: 2.25 U0; 0.4 d on both
# walls: 1.8 U0), at Re 10 Mach 0.1.  The slip cases span the reference
# study's range (slip up to 2 d on one wall, 0.4 d on both).
RANGE = [
    (1.1, 1, 0.0, 0.0, 1.0), (1.4, 1, 0.0, 0.0, 1.0), (2.0, 1, 0.0, 0.0, 1.0),
    (1.1, 10, 0.0, 0.0, 0.2), (1.4, 10, 0.0, 0.0, 0.2), (2.0, 10, 0.0, 0.0, 0.2),
    (1.4, 1, 1e6, 0.0, 1.0), (1.4, 1, 2.0, 0.0, 1.0), (1.4, 10, 2.0, 0.0, 0.2),
    (1.4, 10, 0.4, 0.4, 0.2),
]
# Density deviation of the fluid, measured (res 3, density staged, the
# scene's sound speed): beta >= 1.4 at most 0.84% (Re 1; slip cases
# 0.04-0.67%): the target of a weakly compressible scene, 1%.  beta 1.1
# (the ellipse 2.3 dx from the upper wall): 3.3% (Re 1; the known excess,
# 10% above the 3% limit), 2.1% (Re 10), and 1.6% with Lup 2 d at Re 1 (not
# in the range); at res 5 1.9%, 1.3%, 1.8%, in the gap at the ellipse's
# surface.  There the deviation falls as 1/c, not 1/c^2 (res 5, Re 1: 1.9%,
# 0.84%, 0.43% at c = 19, 38, 76): the Morris criteria do not cover the gap,
# so beta 1.1 keeps the health check's 3% and (1.1, 1) its known excess
# (what it is and is not: doc/integration.rst, "The beta 1.1 gap density").
DRHO_TARGET = 0.01
DRHO_GAP = {1.1: DRHO_MAX}
DENSITY_EXCEEDED = {(1.1, 1)}


def _flagship(tmp_path, beta, Re, Lup, Llo, tend):
    out = run_lmp(FLAGSHIP, tmp_path, {"common": ELLIPSE_COMMON, "res": 3, "beta": beta, "Re": Re,
                                        "Lup": Lup, "Llo": Llo, "tend": tend, "dump": 100})
    frames = _dump_frames(tmp_path / "flow.dump")
    return out, np.loadtxt(tmp_path / "traj.dat"), frames


@pytest.mark.parametrize("beta,Re,Lup,Llo,tend", RANGE)
def test_default_method_is_stable_across_the_range(tmp_path, beta, Re, Lup, Llo, tend):
    out, traj, frames = _flagship(tmp_path, beta, Re, Lup, Llo, tend)
    assert "ERROR" not in out
    assert "binding criterion" in out     # the scene says which sound speed criterion binds
    m = re.search(r"at t=([0-9.]+) Y/d=(\S+) theta=(\S+) rad, Omega=(\S+)", out)
    assert m and abs(float(m.group(1)) - tend) < 0.01, out[-500:]
    assert all(np.isfinite(float(m.group(k))) for k in (2, 3, 4))
    assert np.all(np.isfinite(traj))
    assert traj[:, 7].min() > 0 and traj[:, 8].min() > 0, (traj[:, 7].min(), traj[:, 8].min())
    d = beta * A
    drho, rms = [], []
    for step, f in frames:
        fluid = f[f[:, 1] == 1]
        assert np.all(np.isfinite(fluid))
        assert fluid[:, 3].min() > -d and fluid[:, 3].max() < d, step   # no wall crossing
        drho.append(np.abs(fluid[:, 6] - 1).max())
        rms.append(np.sqrt(np.mean((fluid[:, 6] - 1) ** 2)))
    # the field as a whole is weakly compressible everywhere in the range,
    # beta 1.1 included (its excess is a few atoms): rms below Mach^2 = 1%
    assert max(rms) < DRHO_TARGET, max(rms)
    # fix sph/tvf's warning gives the field of its step as the dump has it
    # (the check and the dump are both every 100 steps): the atoms above
    # the check's 3% and the rms (3 significant digits printed)
    by_step = dict(frames)
    for f in parse_health(out):
        if f["kind"] != "density":
            continue
        fluid = by_step[f["step"]][by_step[f["step"]][:, 1] == 1]
        dev = np.abs(fluid[:, 6] - 1)
        assert (f["above"], f["nfluid"]) == ((dev > DRHO_MAX).sum(), len(dev)), f
        assert f["rms"] == pytest.approx(100 * np.sqrt(np.mean(dev ** 2)), rel=5e-3), f
    if (beta, Re) in DENSITY_EXCEEDED:
        assert max(drho) > DRHO_MAX, "the known density excess is gone: update doc/stability.rst"
    else:
        assert max(drho) < DRHO_GAP.get(beta, DRHO_TARGET), max(drho)
    # the package's own health check agrees: no overlap, no fluid in the
    # ellipse or beyond a wall, and a density warning only for the known excess
    assert "WARNING: Fix rigid/ellipse" not in out
    assert "beyond the plane of wall" not in out
    assert ("WARNING: Fix sph/tvf" in out) == ((beta, Re) in DENSITY_EXCEEDED)


def test_fluid_pressed_into_the_ellipse_is_reported(tmp_path):
    """The pressed ellipse (beta 1.1, force 40, wall interaction on), to
    t = 0.4: fluid trapped in the gap is pushed more than half a spacing into
    the ellipse (0.55 h at step 700, 0.85 h at step 1000, measured), and fix
    rigid/ellipse says so; the unpressed slip case at cfac 40 (stable in the
    map) gets no such warning."""
    BENCH.run_case(_scene("ell_b11_pressed", tend=0.4), "base", tmp_path)
    out = (tmp_path / "ell_b11_pressed" / "base" / "stdout.txt").read_text()
    m = re.findall(r"^WARNING: Fix rigid/ellipse body: step \d+: (\d+) fluid atom\(s\) more than half a "
                   r"spacing inside the ellipse, the deepest \S+ \(([0-9.]+) h\)", out, re.M)
    assert m, "no fluid-inside warning"
    assert all(float(depth) > 0.5 for _, depth in m)     # h = dx here: deeper than half a spacing
    ok = BENCH.run_case(_scene("ell_b11_slip_c40", tend=1.0), "base", tmp_path)
    assert ok["status"] == "stable"
    assert "WARNING: Fix rigid/ellipse" not in (tmp_path / "ell_b11_slip_c40" / "base" / "stdout.txt").read_text()


# ---------------------------------------------------------------------------
# 2. known failures are reported, not silent
# ---------------------------------------------------------------------------

BENCH = stability


def _scene(name, **changes):
    """A scene of the stability map, with some variables changed (shorter runs)."""
    sc = next(s for s in BENCH.scenes() if s.name == name)
    sc.vars.update(changes)
    return sc


def _names(res):
    return [f[0] for f in res["failures"]]


def test_time_step_six_times_the_acoustic_limit_is_reported(tmp_path):
    """Taylor-Green, Re 1000, 40 x 40, dtfrac 6 (c dt / h = 1.5): the kinetic
    energy explodes within a few steps while every value is still finite.
    fix sph/tvf stops the run at the first particle that would drift beyond
    the kernel support in one step, with its message (before that check the
    particles were thrown out of the box: LAMMPS' 'Lost atoms', or a crash
    in its binning). The judge reports the drift. (With the staged density
    dtfrac 4, the map's scene, runs to its end with the density at 12%
    instead: doc/integration.rst has the limits, 0.8 to 1.0 h/c.) With METHOD.md's
    step-tied shift and reset (dt/reference none): with the default reference
    the shift is that of 0.25 h/c and this run does not explode by t = 0.1."""
    res = BENCH.run_case(_scene("tg_re1000_dt4", tend=0.1, sample=1, dtfrac=6.0,
                                fluid_opts="dt/reference none"), "base", tmp_path)
    out = (tmp_path / "tg_re1000_dt4" / "base" / "stdout.txt").read_text()
    assert res["rc"] != 0 and "kernel supports in one step" in out and "the run is unstable" in out
    assert "Lost atoms" not in out
    assert res["status"] == "unstable" and res["severity"] == "hard"
    assert res["primary"][0] == "drift"
    assert res["t_last"] < 0.075                 # within 20 steps of dt = 3.75e-3


def test_guard_off_on_a_crowded_wall_is_finite_and_judged_unstable(tmp_path):
    """The crowded wall (g = 25 toward the lower wall) with guard 0: d_E is
    kept at 1e-6 h (before 17 Dec 2026 it reached 0 and the run ended in NaN),
    so the run reaches its end time finitely; the judge still reports it
    unstable, by the density (hydrostatic compression 0.25 at c = 10), not NaN."""
    res = BENCH.run_case(_scene("chan_crowd"), "guard0", tmp_path)
    out = (tmp_path / "chan_crowd" / "guard0" / "stdout.txt").read_text()
    assert "non-finite velocity or density" not in out and "stability: reached t = 1" in out
    assert res["status"] == "unstable" and res["primary"][0] != "NaN"
    assert "density" in {f[0] for f in res["failures"]}


def _warning_steps(out, what):
    """Steps of the health-check lines (WARNING or ERROR) about what
    ('density' or 'wall'), read with the tooling's parser."""
    return [f["step"] for f in parse_health(out) if f["kind"] == what]


def test_silent_failure_of_the_high_re_channel_is_caught(tmp_path):
    """Channel at Re = U0 d / nu = 1000 started on the laminar profile.  With
    the density kicked (the staging before 17 Dec 2026) LAMMPS runs on
    without any error, but by t = 4 the density deviation exceeds 3% and
    fluid particles are inside the walls (measured: 46% and a wall crossing
    at t = 3.6 of 10); with the default density staged the same run stays
    within every limit (measured max |rho/rho0 - 1| 1.2e-4): the explicit
    Euler acoustic coupling was the failure (doc/integration.rst).

    The package says so itself: fix sph/tvf's health check (every 100 steps,
    limit 3%, the deck's default) prints a WARNING for each. It reports what
    is there at its own steps. The judge samples every 50 steps, so at
    each check step it sees the same state: the first warning is at the
    first check step where the judge's sample shows the failure, and never
    before the judge's first failing sample. (The first failing sample can be
    earlier than that check step: a particle that crosses a wall and comes
    back between two checks, as happens on some round-off paths of this
    exploding run, is seen by the judge only.)"""
    sc = _scene("chan_re1000", tend=4.0)
    base = BENCH.run_case(sc, "kicked", tmp_path)
    assert base["rc"] == 0 and base["reached"]
    assert {"density", "wall crossing"} <= set(_names(base))
    out = (tmp_path / "chan_re1000" / "kicked" / "stdout.txt").read_text()
    first = {f[0]: f[1] for f in reversed(base["failures"])}
    series = BENCH.load_series(tmp_path / "chan_re1000" / "kicked" / "series.dat")
    sample_step = np.rint(series[:, 0] / base["dt"]).astype(int)
    present = {"density": series[:, 2] > sc.drho_max,
               "wall": (series[:, 4] < -sc.d) | (series[:, 5] > sc.d)}
    for what, name in (("density", "density"), ("wall", "wall crossing")):
        steps = _warning_steps(out, what)
        assert steps, f"no health-check warning about {what}"
        judged = round(first[name] / base["dt"])
        assert steps[0] >= judged, (what, steps[0], judged)
        at_checks = {int(s): bool(p) for s, p in zip(sample_step, present[what]) if s % 100 == 0}
        assert at_checks.get(steps[0]), (what, steps[0], "no failure in the judge's sample there")
        missed = [s for s, p in at_checks.items() if p and s < steps[0]]
        assert not missed, (what, steps[0], missed)
    staged = BENCH.run_case(_scene("chan_re1000", tend=4.0), "base", tmp_path)
    assert staged["status"] == "stable", staged["failures"]
    assert "WARNING: Fix sph/tvf" not in (tmp_path / "chan_re1000" / "base" / "stdout.txt").read_text()


def test_health_check_error_stops_the_high_re_channel_at_the_first_excess(tmp_path):
    """The same run (density kicked) with 'check 100 0.03 error' stops with an
    ERROR at the step of the first density warning of the warn run (serial runs are
    deterministic), instead of running on to the end."""
    warn = BENCH.run_case(_scene("chan_re1000", tend=4.0), "kicked", tmp_path / "warn")
    first = _warning_steps((tmp_path / "warn" / "chan_re1000" / "kicked" / "stdout.txt").read_text(),
                           "density")[0]
    err = BENCH.run_case(_scene("chan_re1000", tend=4.0, check="100 0.03 error"), "kicked",
                         tmp_path / "err")
    out = (tmp_path / "err" / "chan_re1000" / "kicked" / "stdout.txt").read_text()
    assert err["rc"] != 0 and not err["reached"]
    assert re.search(r"^ERROR: Fix sph/tvf tvf: step \d+: the fluid density deviates .* no longer "
                     r"weakly compressible", out, re.M)
    assert _warning_steps(out, "density") == [first]
    assert "WARNING: Fix sph/tvf" not in out


def test_ellipse_overlap_without_wall_interaction_shows_in_the_gap(tmp_path):
    """beta 1.1, free slip above, the ellipse pressed onto the lower wall by a
    force of 40 (the scene of doc/validation_ellipse.rst, b/dx = 5), wall
    interaction off: the gap output of fix rigid/ellipse goes negative at
    t = 1.0 (before LAMMPS loses an atom at t = 1.18); the judge reports the
    overlap with its time."""
    res = BENCH.run_case(_scene("ell_b11_pressed", tend=1.1), "wall_off", tmp_path)
    assert "overlap" in _names(res), res["failures"]
    assert res["gap_min"] < 0
    t_overlap = next(t for n, t, _ in res["failures"] if n == "overlap")
    assert 0.9 < t_overlap < 1.1, t_overlap
    # fix rigid/ellipse's health check says it too: its first overlap warning
    # comes no earlier than the sampled gap turns negative (the gap is
    # sampled every 20 steps) and at most one check interval (100 steps) after
    out = (tmp_path / "ell_b11_pressed" / "wall_off" / "stdout.txt").read_text()
    m = re.search(r"^WARNING: Fix rigid/ellipse body: step (\d+): the ellipse overlaps a wall by", out, re.M)
    assert m, "no overlap warning"
    judged = round(t_overlap / res["dt"])
    assert judged - 20 <= int(m.group(1)) <= judged + 100, (int(m.group(1)), judged)


def test_tensile_instability_without_transport_velocity_shows_as_disorder(tmp_path):
    """Taylor-Green at Re 1000 (40 x 40) with the example deck's pb = 4 rho0 c^2
    and density diffusion 0.1 (examples/taylor_green): without the transport
    velocity two fluid particles come closer than 0.5 dx by t = 0.1; with it
    no pair does over t <= 0.5.  (With METHOD.md's pb = rho0 c^2 and no
    diffusion, the map's scene, a pair comes that close at t = 0.16 even with
    the transport velocity: doc/stability.rst.)"""
    kw = dict(tend=0.5, pbfac=4.0, delta=0.1)
    off = BENCH.run_case(_scene("tg_re1000", **kw), "transport_no", tmp_path)
    assert "disorder" in _names(off) and off["crowd_max"] >= 1
    on = BENCH.run_case(_scene("tg_re1000", **kw), "base", tmp_path)
    assert "disorder" not in _names(on) and on["crowd_max"] == 0
