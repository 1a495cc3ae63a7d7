"""Issue 16, "Broken or silent": the wall-time limit of a case (run
--wall-limit, sweep --wall-limit / [sweep] wall_limit: a clean stop recorded
as time_limit_wall), a sweep that goes on past a broken case, the kernel, h
and chi of a run recorded in scene.json and used by sph_slip.analysis (which
refuses what it cannot handle), variables the deck computes named as such,
and level resolution that a second call cannot break."""
import json
import math
import warnings

import numpy as np
import pytest

from sph_slip import analysis, cli, levels, runner, sweep


from conftest import one_line_error, run_cli  # noqa: E402
from sph_slip.classify import ALL_TYPES


# -- level resolution: a second call is harmless ----------------------------

def test_resolve_twice_is_resolve_once():
    """What resolve() returns resolves to itself (the runner may see
    params the CLI or the sweep resolved already); a level with a res of
    its own choosing is still refused."""
    for p in ({"level": "coarse", "tend": 1.0}, {"accuracy": levels.worst_error("coarse")},
              {"level": "standard", "beta": 2.0}):
        once = levels.resolve(p)
        assert levels.resolve(once) == once
        assert once["res"] == levels.LEVELS[once["level"]]["res"]
    with pytest.raises(ValueError, match=r"\['dtfrac', 'res'\] given together with level"):
        levels.resolve({"level": "coarse", "res": 6, "dtfrac": 1.0})
    with pytest.raises(ValueError, match="dtfrac"):
        levels.resolve({"level": "coarse", "res": 5, "dtfrac": 0.5})


# -- names the deck computes --------------------------------------------------

def test_a_computed_variable_is_named_as_such(tmp_path):
    """`a` (variable a equal 0.5 in the included file) cannot be set with
    -var: the error says the deck computes it, and still lists the names
    that can be set."""
    r = run_cli("run", "-p", "a=0.4", "-p", "tend=0.1", "-o", tmp_path / "c")
    msg = one_line_error(r, "'a' (computed by the deck: variable a equal)", "beta", "Lfac")
    assert not (tmp_path / "c").exists(), msg


# -- the kernel, h and chi ----------------------------------------------------

LOG = """pair_style      sph/tvf ${rc} c ${c} rho0 1.0 chi $(v_chifac*v_c^2) kernel ${kernel}
pair_style      sph/tvf 0.15 c 16.9 rho0 1.0 chi $(v_chifac*v_c^2) kernel ${kernel}
pair_style      sph/tvf 0.15 c 16.9 rho0 1.0 chi 2.5 kernel wendland/c4
"""


def test_pair_settings_from_the_log():
    """The last pair_style sph/tvf line without a $ is what LAMMPS ran; a
    bare line gets the pair style's defaults (quintic, chi 0)."""
    ps = runner.pair_settings(LOG)
    assert ps == dict(rc=0.15, c=16.9, rho0=1.0, chi=2.5, kernel="wendland/c4", h=0.075)
    bare = runner.pair_settings("pair_style sph/tvf 0.3 c 10\n")
    assert bare["kernel"] == "quintic" and bare["chi"] == 0.0 and bare["h"] == pytest.approx(0.1)
    assert runner.pair_settings("pair_style lj/cut 2.5\n") is None
    # word values stay words, numbers of the same keyword are numbers
    words = runner.pair_settings("pair_style sph/tvf 0.3 c 10 simd avx2 simd/sum ordered prune auto\n")
    assert (words["simd"], words["simd/sum"], words["prune"]) == ("avx2", "ordered", "auto")
    assert runner.pair_settings("pair_style sph/tvf 0.3 c 10 prune 0.02\n")["prune"] == 0.02


@pytest.mark.parametrize("name", ["quintic", "wendland/c2", "wendland/c4"])
def test_kernels_are_normalised(name):
    """Each kernel of the analysis integrates to 1 over the plane (the
    normalisations of src/SPH_SLIP/sph_kernel.h) and vanishes at its support."""
    W, support = analysis.KERNELS[name]
    h = 0.37
    r = np.linspace(0.0, support * h, 200001)
    integral = np.trapz(2 * math.pi * r * W(r, h), r)
    assert integral == pytest.approx(1.0, abs=1e-8)
    assert W(np.array([support * h * (1 + 1e-9), support * h * 1.5]), h).max() == 0.0
    assert W(np.array([support * h * 0.9]), h)[0] > 0.0


SCENE = dict(a=0.5, b=0.25, d=0.7, dx=0.05, Lx=1.0, rc=0.15, c=10.0, rho0=1.0, nu=1.0, fb=4.0,
             U0=0.98, Lup=0.0, Llo=0.0, Le=0.0, fluid_type=1, body_type=4)


def test_kernel_settings_read_assumed_or_refused():
    # recorded: used as recorded (h from rc when h is absent)
    ks = analysis.kernel_settings(dict(SCENE, kernel="wendland/c2", chi=3.0))
    assert (ks.name, ks.h, ks.chi, ks.assumed) == ("wendland/c2", 0.075, 3.0, ())
    ks = analysis.kernel_settings(dict(SCENE, kernel="quintic", h=0.05, chi=0.0))
    assert ks.radius == pytest.approx(0.15) and ks.assumed == ()
    # absent: the deck's default, said in a warning
    with pytest.warns(UserWarning, match=r"no kernel and no chi.*quintic, h = dx.*chi \(0\)"):
        ks = analysis.kernel_settings(SCENE)
    assert (ks.name, ks.h, ks.chi) == ("quintic", 0.05, 0.0) and len(ks.assumed) == 2
    # refused: a kernel it does not implement, an rc the assumption contradicts,
    # an h that contradicts rc
    with pytest.raises(ValueError, match=r"kernel 'cubic' is not one.*quintic, wendland/c2"):
        analysis.kernel_settings(dict(SCENE, kernel="cubic"))
    with pytest.raises(ValueError, match="records no kernel.*rc = 0.2 is not 3 dx"):
        analysis.kernel_settings(dict(SCENE, rc=0.2))
    with pytest.raises(ValueError, match="rc = 0.15 is not 2 h"):
        analysis.kernel_settings(dict(SCENE, kernel="wendland/c2", h=0.05))


def _lattice_frame(scene, G=0.01):
    """Fluid on the lattice of the channel (cell centres), rho = rho0 + G y."""
    dx, d, lx = scene["dx"], scene["d"], scene["Lx"]
    xs = (np.arange(round(lx / dx)) + 0.5) * dx
    ys = -d - 3 * dx + (np.arange(round(2 * (d + 3 * dx) / dx)) + 0.5) * dx
    X, Y = np.meshgrid(xs, ys)
    x, y = X.ravel(), Y.ravel()
    t = np.where(y < -d, 2, np.where(y > d, 3, 1))
    n = len(x)
    return analysis.Frame(index=0, step=0, lo=np.array([0.0, -d - 3 * dx, -dx / 2]),
                          hi=np.array([lx, d + 3 * dx, dx / 2]), ids=np.arange(1, n + 1),
                          types=t, positions=np.column_stack([x, y]), velocities=None,
                          density=scene["rho0"] + G * y, scene=scene)


def test_pressure_uses_the_recorded_kernel_and_chi():
    """rho = rho0 + G y on the lattice: at interior lattice rows the
    interpolated p - (c^2 G y + chi) is -c^2 G^2 M2 / rho(y), M2 the second
    moment of the kernel actually used (test_tooling_analysis derives it).
    With kernel wendland/c2 and chi = 7 recorded, the grid follows the
    Wendland moment (not the quintic's, 1.28 times smaller here) and is
    offset by chi exactly."""
    G, chi = 0.01, 7.0
    scene = dict(SCENE, kernel="wendland/c2", chi=chi)
    f = _lattice_frame(scene, G)
    g = analysis.pressure_grid(f, nx=20, ny=28)              # grid on the lattice points
    scale = 0.5 * scene["rho0"] * scene["U0"] ** 2
    interior = np.abs(g.y) <= scene["d"] - scene["rc"] + 1e-12
    err = g.p[interior] * scale - (scene["c"] ** 2 * G * g.y[interior] + chi)[:, None]
    k = np.arange(-3, 4) * scene["dx"]
    sx, sy = np.meshgrid(k, k)
    m2 = {}
    for name in ("wendland/c2", "quintic"):
        h = analysis.kernel_settings(dict(scene, kernel=name)).h
        w = analysis.KERNELS[name][0](np.hypot(sx, sy), h)
        m2[name] = (w * sy ** 2).sum() / w.sum()
    assert m2["wendland/c2"] > 1.2 * m2["quintic"]      # rtol 0.01 below tells them apart
    rho = scene["rho0"] + G * g.y[interior]
    expect = -scene["c"] ** 2 * G ** 2 * m2["wendland/c2"] / rho
    assert np.allclose(err, expect[:, None], rtol=0.01, atol=0)
    # the same frame read as the quintic with chi 0: a different answer
    f.scene = dict(SCENE, kernel="quintic", chi=0.0)
    q = analysis.pressure_grid(f, nx=20, ny=28)
    assert np.abs(g.p - q.p)[interior] * scale == pytest.approx(chi, rel=1e-3)


def test_analyze_refuses_a_kernel_it_cannot_handle(tmp_path):
    """`analyze` on a dump whose scene.json names an unknown kernel: one
    line, exit 2, no traceback."""
    f = _lattice_frame(SCENE)
    n = len(f.ids)
    with open(tmp_path / "flow.dump", "w") as out:
        out.write(f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS pp ff pp\n"
                  f"0 1.0\n{f.lo[1]!r} {f.hi[1]!r}\n-0.025 0.025\nITEM: ATOMS id type x y z vx vy "
                  "vz c_rhoatom\n")
        for i in range(n):
            out.write(f"{i + 1} {f.types[i]} {f.positions[i, 0]!r} {f.positions[i, 1]!r} 0 0 0 0 "
                      f"{f.density[i]!r}\n")
    (tmp_path / "scene.json").write_text(json.dumps(dict(SCENE, kernel="gaussian")))
    one_line_error(run_cli("analyze", tmp_path / "flow.dump"), "analyze", "'gaussian'")
    (tmp_path / "scene.json").write_text(json.dumps(dict(SCENE, kernel="quintic", chi=0.0)))
    r = run_cli("analyze", tmp_path / "flow.dump")
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout)
    assert (out["kernel"], out["chi"], out["assumed"]) == ("quintic", 0.0, [])
    assert out["h"] == pytest.approx(0.05, rel=1e-12)         # rc / 3


def test_run_records_kernel_h_chi_in_scene(tmp_path):
    """The CLI end to end on the coarse level with the Wendland C2 kernel
    and chifac 0.01: scene.json holds the kernel, h = rc/2 and chi =
    chifac c^2 that the pair style ran with (read back from log.lammps),
    and the analysis takes them without assuming anything."""
    r = run_cli("run", "--level", "coarse", "-p", "kernel=wendland/c2", "-p", "chifac=0.01",
                "-p", "tend=0.1", "-o", tmp_path / "c")
    assert r.returncode == 0, r.stderr[-2000:]
    scene = json.loads((tmp_path / "c" / "scene.json").read_text())
    # the flagship deck writes kernel, h and chi itself; the runner checks
    # them against the pair_style line of log.lammps and adds only pb
    assert scene["kernel"] == "wendland/c2"
    assert scene["dx"] == pytest.approx(scene["b"] / levels.LEVELS["coarse"]["res"])
    assert scene["h"] == pytest.approx(scene["rc"] / 2, rel=1e-12)
    assert scene["chi"] == pytest.approx(0.01 * scene["c"] ** 2, rel=1e-9)
    res = json.loads((tmp_path / "c" / "result.json").read_text())
    assert res["params"]["level"] == "coarse" and "kernel" not in res["scene_added"]
    ps = runner.pair_settings((tmp_path / "c" / "log.lammps").read_text())
    assert ps["kernel"] == scene["kernel"] and ps["h"] == pytest.approx(scene["h"], rel=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ks = analysis.kernel_settings(scene)
    assert ks.name == "wendland/c2" and ks.chi > 0 and ks.assumed == ()


# -- the wall-time limit ------------------------------------------------------

@pytest.mark.parametrize("args, words", [
    (["run", "--wall-limit", "0", "-p", "tend=0.1"], ["--wall-limit", "positive"]),
    (["run", "--wall-limit", "nan", "-p", "tend=0.1"], ["--wall-limit"]),
])
def test_bad_wall_limit_run(tmp_path, args, words):
    one_line_error(run_cli(*args, "-o", tmp_path / "c"), *words)
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("head, opts, words", [
    ("[sweep]\nwall_limit = -1\n", [], ["[sweep] wall_limit", "positive"]),
    ("[sweep]\nwall_limit = 'soon'\n", [], ["[sweep] wall_limit"]),
    ("", ["--wall-limit", "-3"], ["--wall-limit"]),
    ("[sweep]\ntimeout = 10\nwall_limit = 10\n", [], ["timeout", "wall-time limit"]),
    ("[sweep]\nwall_limit = 20\n", ["--timeout", "15"], ["timeout (15 s", "(20 s"]),
])
def test_bad_wall_limit_sweep(tmp_path, head, opts, words):
    cfg = tmp_path / "w.toml"
    cfg.write_text(head + "[defaults]\nres = 3\ntend = 0.1\n")
    one_line_error(run_cli("sweep", cfg, *opts, "--no-progress"), *words)
    assert not (tmp_path / "runs").exists()


def test_run_wall_limit_ends_cleanly(tmp_path):
    """`run --wall-limit 3` on a case of minutes (b/dx 3 to t = 100): LAMMPS'
    timer ends the run after 3 s, the deck finishes, result.json is written
    with stop time_limit_wall, the time reached and a classification."""
    r = run_cli("run", "--wall-limit", "3", "-p", "res=3", "-p", "tend=100", "-o", tmp_path / "c")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Traceback" not in r.stderr
    res = json.loads((tmp_path / "c" / "result.json").read_text())
    assert res["status"] == "done" and res["stop"] == runner.WALL_STOP
    assert res["wall_limit"] == 3 and 3.0 <= res["wall_time"] < 30.0
    assert 0.0 < res["time"] < 100.0
    assert res["classification"]["motion"] in ALL_TYPES
    assert "Wall time limit reached" in (tmp_path / "c" / "log.lammps").read_text()
    assert json.loads(r.stdout.splitlines()[0])["stop"] == runner.WALL_STOP
    assert not (tmp_path / "c" / "failed.json").exists()


def test_wall_limit_in_steady_segments(tmp_path):
    """With --steady segments (a tolerance never met) the wall limit stops
    the segment loop too, instead of running 10-step segments to tend."""
    res = runner.run_case(dict(res=3, tend=100.0), tmp_path / "s", wall_limit=2,
                          steady=dict(window=0.2, tol=1e-12, check=0.1))
    assert res["stop"] == runner.WALL_STOP and res["time"] < 100.0
    assert 2.0 <= res["wall_time"] < 30.0


def test_sweep_wall_limit_and_a_broken_case(tmp_path):
    """[sweep] wall_limit = 3 over three cases: one of minutes (stopped by
    the limit, recorded done with stop time_limit_wall), one short (runs to
    its tend), one LAMMPS rejects (beta "abc": recorded failed). The sweep
    completes the other two, reports each, and a second sweep runs only the
    failed one again."""
    cfg = tmp_path / "w.toml"
    cfg.write_text("[sweep]\nwall_limit = 3\n[defaults]\nres = 3\n"
                   "[[grid]]\ntend = [100.0, 0.1]\n"
                   '[[grid]]\ntend = 0.1\nbeta = "abc"\n')
    r = run_cli("sweep", cfg, "-j", "1", "--no-progress")
    assert r.returncode == 1, r.stdout + r.stderr[-2000:]
    assert ("3 cases, 2 run, 0 already done, 1 failed; 1 of those run stopped at the "
            "wall-time limit") in r.stdout
    runs = tmp_path / "runs"
    slow = next(runs.glob("*tend100.0*"))
    fast = next(d for d in runs.glob("*tend0.1*") if "abc" not in d.name)
    bad = next(runs.glob("*abc*"))
    s = json.loads((slow / "result.json").read_text())
    assert s["stop"] == runner.WALL_STOP and s["wall_limit"] == 3 and s["time"] < 100.0
    f = json.loads((fast / "result.json").read_text())
    assert f["stop"] == "time_limit" and f["time"] == pytest.approx(0.1, abs=0.01)
    assert not (bad / "result.json").exists()
    assert "ERROR" in json.loads((bad / "failed.json").read_text())["error"]
    failed = [ln for ln in r.stderr.splitlines() if ln.startswith("FAILED")]
    assert len(failed) == 1 and bad.name in failed[0]
    # table shows the stopped case; resuming retries only the failed case
    t = run_cli("table", runs)
    assert t.returncode == 0 and len(t.stdout.splitlines()) == 3, t.stdout + t.stderr
    rep = sweep.run_sweep(cfg, progress=False)
    assert len(rep["skipped"]) == 2 and len(rep["failed"]) == 1 and rep["done"] == []


def test_table_with_an_unclassified_wall_stop(tmp_path, capsys):
    """A case stopped by the wall limit before it could be classified
    (classification None) is listed by `table` by its stop."""
    d = tmp_path / "runs" / "x"
    d.mkdir(parents=True)
    runner.write_json_atomic(d / runner.RESULT, dict(
        params={"beta": 1.4}, stop=runner.WALL_STOP, classification=None,
        classification_error="ValueError('too few samples')", wall_time=3.0, health=[]))
    assert cli.main(["table", str(tmp_path / "runs")]) == 0
    row = capsys.readouterr().out.splitlines()[1].split()
    assert row[0] == "1.4" and runner.WALL_STOP in row and row[-1] == "ok"


def test_run_too_short_to_classify_is_recorded_not_a_traceback(tmp_path):
    """tend 0.02 at b/dx 3 gives fewer than 3 samples of traj.dat (one per
    100 steps): the run is recorded (result.json, classification None and
    the reason) and the CLI exits 0 with a line saying so, no traceback."""
    r = run_cli("run", "-p", "res=3", "-p", "tend=0.02", "-o", tmp_path / "c")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr[-2000:]
    assert "too short to classify" in r.stdout and "3 samples" in r.stdout
    res = json.loads((tmp_path / "c" / "result.json").read_text())
    assert res["status"] == "done" and res["stop"] == "time_limit"
    assert res["classification"] is None and "3 samples" in res["classification_error"]


def test_scene_settings_that_contradict_the_log_are_refused(tmp_path):
    """A scene.json whose kernel or h differs from the pair_style line LAMMPS
    ran (log.lammps) is refused with both values named; one that agrees gets
    only the missing keys."""
    log = tmp_path / "log.lammps"
    log.write_text("pair_style      sph/tvf 0.15 c 100 rho0 1.0 chi 0 kernel wendland/c2\n")
    ps = runner.pair_settings(log.read_text())
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps({"rc": 0.15, "kernel": "quintic", "h": 0.05}))
    with pytest.raises(ValueError, match="kernel = 'quintic', but the pair style ran with 'wendland/c2'"):
        runner.record_scene_settings(tmp_path)
    scene.write_text(json.dumps({"rc": 0.15, "kernel": "wendland/c2", "h": ps["h"] * (1 + 1e-6)}))
    with pytest.raises(ValueError, match="h = "):
        runner.record_scene_settings(tmp_path)
    scene.write_text(json.dumps({"rc": 0.15, "kernel": "wendland/c2", "h": ps["h"]}))
    assert sorted(runner.record_scene_settings(tmp_path)) == ["chi"]
