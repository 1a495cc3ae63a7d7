"""sph_slip sweeps: config expansion, and a tiny real sweep of two coarse
cases of the flagship deck through the LAMMPS Python module, with resume."""
import csv
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import EXAMPLES
from sph_slip import runner, sweep
from sph_slip.classify import ALL_TYPES

CONFIG = """
[sweep]
outdir = "runs"
jobs = 2

[defaults]
res = 3
tend = 0.2

[[grid]]
Lup = [0.0, 0.5]
"""


def test_expand_grid_zip_and_blocks():
    """Lists are crossed, zip tables vary together, blocks are united and
    duplicates dropped; the paper's L_up = L_lo family is expressible."""
    cfg = {"defaults": {"res": 5, "Re": [1, 10]},
           "grid": [{"beta": [1.1, 1.4], "Lup": [0.1, 2.0], "Llo": 0.0},
                    {"beta": 1.4, "zip": {"Lup": [0.0, 0.4], "Llo": [0.0, 0.4]},
                     "Re": 1},
                    {"beta": 1.4, "zip": [{"X0": [2, 2], "Y0": [0.2, -0.3], "theta0": [0, 45]}],
                     "Re": 1, "Lup": 0.0, "Llo": 0.0}]}
    cases = sweep.expand(cfg)
    assert len([c for c in cases if "Llo" in c and c["Llo"] == 0.0 and c.get("Lup") in (0.1, 2.0)]) == 8
    tied = [c for c in cases if c.get("Llo") == 0.4]
    assert tied == [{"res": 5, "Re": 1, "beta": 1.4, "Lup": 0.4, "Llo": 0.4}]
    starts = [(c["Y0"], c["theta0"]) for c in cases if "Y0" in c]
    assert starts == [(0.2, 0), (-0.3, 45)]
    # block 2's (Lup 0, Llo 0) differs from block 3's (which adds X0, Y0, theta0)
    assert len(cases) == 8 + 2 + 2
    assert len({runner.case_id(c) for c in cases}) == len(cases)
    with pytest.raises(ValueError):
        sweep.expand({"grid": [{"zip": {"Lup": [0, 1], "Llo": [0]}}]})


def test_chunks_partition_the_cases():
    cases = [{"i": i} for i in range(7)]
    parts = [sweep.select_chunk(cases, f"{i}/3") for i in range(3)]
    assert sorted(c["i"] for p in parts for c in p) == list(range(7))
    with pytest.raises(ValueError):
        sweep.select_chunk(cases, "3/3")


def test_case_id_stable_and_distinct():
    a = runner.case_id({"beta": 1.4, "Lup": 0.5})
    assert a == runner.case_id({"Lup": 0.5, "beta": 1.4})
    assert a != runner.case_id({"beta": 1.4, "Lup": 0.50001})
    assert "/" not in runner.case_id({"x": "a/b"})


def _mtimes(out):
    return {p.parent.name: p.stat().st_mtime_ns for p in out.glob("*/result.json")}


def test_tiny_sweep_end_to_end_and_resume(tmp_path):
    """Two coarse cases (b/dx 3, tend 0.2) through the LAMMPS Python module in
    two processes; each result.json records parameters, versions, time-limit
    stop and a classification. Re-running skips both (result.json untouched);
    after deleting one result only that case runs again."""
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(CONFIG)
    rep = sweep.run_sweep(cfg, progress=False)
    assert rep["failed"] == [] and len(rep["done"]) == 2 and rep["skipped"] == []
    out = tmp_path / "runs"
    results = sweep.collect(out)
    assert sorted(r["params"]["Lup"] for r in results) == [0.0, 0.5]
    for r in results:
        assert r["status"] == "done" and r["stop"] == "time_limit"
        assert r["params"]["res"] == 3 and r["params"]["tend"] == 0.2
        assert isinstance(r["lammps_version"], int) and r["lammps_version"] > 20000000
        assert r["code_version"] and r["code_version"] != "unknown"
        assert r["time"] == pytest.approx(0.2, abs=0.01)
        assert r["classification"]["motion"] in ALL_TYPES
        d = out / r["case"]
        assert (d / "log.lammps").is_file() and (d / "traj.dat").is_file()
        assert not list(d.glob(".*tmp*"))           # no temporary file left behind
    # the two cases differ (slip on the upper wall changes the flow)
    u = {r["params"]["Lup"]: json.dumps(r["classification"]) for r in results}
    assert u[0.0] != u[0.5]

    before = _mtimes(out)
    rep2 = sweep.run_sweep(cfg, progress=False)
    assert rep2["done"] == [] and len(rep2["skipped"]) == 2
    assert _mtimes(out) == before

    victim = sorted(before)[0]
    (out / victim / "result.json").unlink()
    rep3 = sweep.run_sweep(cfg, progress=False)
    assert [os.path.basename(d) for d in rep3["done"]] == [victim]
    after = _mtimes(out)
    assert set(after) == set(before)
    for name in before:
        assert (after[name] == before[name]) == (name != victim)


def test_cli_run_and_list(tmp_path):
    """`python3 -m sph_slip run` writes result.json for one case in-process;
    `list` reports the config's cases as todo."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(runner._MPI_ENV_PREFIXES)}
    r = subprocess.run([sys.executable, "-m", "sph_slip", "run", "-p", "res=3", "-p", "tend=0.1",
                        "-p", "Lup=0.2", "-o", str(tmp_path / "one")],
                       capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads((tmp_path / "one" / "result.json").read_text())
    assert res["params"] == {"res": 3, "tend": 0.1, "Lup": 0.2}
    cfg = tmp_path / "s.toml"
    cfg.write_text(CONFIG)
    r = subprocess.run([sys.executable, "-m", "sph_slip", "list", str(cfg)],
                       capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 2 and all(line.startswith("todo ") for line in lines)
    # a reader that stops early (list | head -1) gets its line and no traceback
    big = tmp_path / "big.toml"
    big.write_text('[sweep]\noutdir = "r"\n[defaults]\nres = 3\n[[grid]]\nLup = [%s]\n'
                   % ", ".join(f"{0.01 * k:.2f}" for k in range(2000)))
    r = subprocess.run(f"{sys.executable} -m sph_slip list {big} | head -1", shell=True,
                       capture_output=True, text=True, env=env, timeout=120)
    assert r.stdout.startswith("todo ") and len(r.stdout.splitlines()) == 1
    assert "Traceback" not in r.stderr, r.stderr[-1000:]


def test_health_findings_reach_result_and_table(tmp_path):
    """The package's health-check warnings end up in result.json and in the
    `table` command. beta 1.1 at Re 1 (b/dx 3, t = 1) has the known density
    excess of doc/stability.rst (3.3% at the scene's c = 19, density staged,
    measured from the dumps; 6.7% at c = 10 with the kicked density); beta 1.4 at Re 1 stays below 3% (test_stability's range
    test) and reports nothing."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(runner._MPI_ENV_PREFIXES)}
    runs = tmp_path / "runs"
    for name, beta in (("tight", 1.1), ("wide", 1.4)):
        r = subprocess.run([sys.executable, "-m", "sph_slip", "run", "-p", "res=3", "-p", "tend=1.0",
                            "-p", f"beta={beta}", "-o", str(runs / name)],
                           capture_output=True, text=True, env=env, timeout=600)
        assert r.returncode == 0, r.stderr[-2000:]
    tight = json.loads((runs / "tight" / "result.json").read_text())
    wide = json.loads((runs / "wide" / "result.json").read_text())
    assert wide["health"] == []
    dens = [f for f in tight["health"] if f["kind"] == "density"]
    assert dens and all(f["value"] > 3.0 for f in dens)
    assert all(f["line"] in (runs / "tight" / "log.lammps").read_text() for f in tight["health"])
    # steps ascend and each repeated finding at least doubles (the fix's rule)
    assert [f["step"] for f in dens] == sorted(f["step"] for f in dens)
    assert all(b["value"] > 2 * a["value"] for a, b in zip(dens, dens[1:]))
    r = subprocess.run([sys.executable, "-m", "sph_slip", "table", str(runs)],
                       capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0, r.stderr
    rows = {line.split()[0]: line for line in r.stdout.splitlines()[1:]}
    assert rows["1.1"].split()[-2:] == ["density", f"{max(f['value'] for f in dens):.3g}%"]
    assert rows["1.4"].split()[-1] == "ok"
    # table --csv: one row per case with the level, the classification of
    # result.json (angles in degrees), the health summary and the CPU hours
    def table_csv(name, *flags):
        """table --csv of the runs: {beta: row}"""
        path = tmp_path / name
        r = subprocess.run([sys.executable, "-m", "sph_slip", "table", str(runs), "--csv", str(path), *flags],
                           capture_output=True, text=True, env=env, timeout=60)
        assert r.returncode == 0, r.stderr
        with open(path, newline="") as f:
            return {row["beta"]: row for row in csv.DictReader(f)}
    got = table_csv("cases.csv")
    assert set(got) == {"1.1", "1.4"}
    for beta, res in (("1.1", tight), ("1.4", wide)):
        row, c = got[beta], res["classification"]
        assert row["res"] == "3" and row["stop"] == res["stop"]
        assert float(row["t_end"]) == pytest.approx(res["time"], rel=1e-5)
        assert row["motion"] == c["motion"]
        assert float(row["y_eq"]) == pytest.approx(c["y_eq"], rel=1e-5, abs=1e-12)
        assert float(row["theta_mean_deg"]) == pytest.approx(math.degrees(c["theta_mean"]), rel=1e-5)
        assert float(row["min_gap"]) == pytest.approx(c["min_gap"], rel=1e-5)
        assert float(row["cpu_hours"]) == pytest.approx(res["wall_time"] * res["nprocs"] / 3600, abs=1e-4)
    assert got["1.1"]["health"] == f"density {max(f['value'] for f in dens):.3g}%"
    assert got["1.4"]["health"] == "ok"
    # the field behind the largest density finding: its rms (below the
    # largest atom's deviation, as an rms must be) in the CSV; none for 1.4
    worst = max(dens, key=lambda f: f["value"])
    assert 0.0 < worst["rms"] < worst["value"] and 0 < worst["above"] < worst["nfluid"]
    assert float(got["1.1"]["density_rms_pct"]) == worst["rms"]
    assert got["1.4"]["density_rms_pct"] == ""
    # where each density finding's atom lies (sph_slip.locate): the position
    # of the warning, a fluid atom (outside the body by more than the half
    # spacing of fix sph/tvf's 'inside' check would flag, inside the walls),
    # its body distance as a dense sampling of the boundary at the body's
    # state of traj.dat gives it (to the 4 digits the warning prints)
    scene = json.loads((runs / "tight" / "scene.json").read_text())
    traj = np.loadtxt(runs / "tight" / "traj.dat", ndmin=2)
    dt = tight["time"] / tight["steps"]
    phi = np.linspace(0.0, 2 * np.pi, 20000, endpoint=False)
    for f in dens:
        assert f"at ({f['at'][0]:.4g}, {f['at'][1]:.4g}, 0)" in f["line"]
        assert f["body_dx"] > -0.5 and f["wall_dx"] > 0.0, f
        t = f["step"] * dt
        X, Y, th = (np.interp(t, traj[:, 0], traj[:, k]) for k in (1, 2, 3))
        rx = (f["at"][0] - X * scene["d"] + scene["Lx"] / 2) % scene["Lx"] - scene["Lx"] / 2
        ry = f["at"][1] - Y * scene["d"]
        px = scene["a"] * np.cos(phi) * np.cos(th) - scene["b"] * np.sin(phi) * np.sin(th)
        py = scene["a"] * np.cos(phi) * np.sin(th) + scene["b"] * np.sin(phi) * np.cos(th)
        assert abs(f["body_dx"]) == pytest.approx(np.min(np.hypot(rx - px, ry - py)) / scene["dx"], abs=1e-3)
        assert f["wall_dx"] == pytest.approx((scene["d"] - abs(f["at"][1])) / scene["dx"], abs=1e-9)
    assert got["1.1"]["density_where"] == worst["where"]
    assert float(got["1.1"]["density_body_dx"]) == pytest.approx(worst["body_dx"], rel=1e-2)
    assert got["1.4"]["density_where"] == ""
    # table --reclassify: the call from traj.dat with the current classifier,
    # not the stored one (here made stale on purpose); the same thresholds
    # give back the runner's classification exactly
    assert tight["classification"]["motion"] != "rolling"      # else the check below tells nothing
    stale = dict(tight, classification=dict(tight["classification"], motion="rolling"))
    (runs / "tight" / "result.json").write_text(json.dumps(stale))
    for flag, want in (([], "rolling"), (["--reclassify"], tight["classification"]["motion"])):
        row = table_csv(f"re{len(flag)}.csv", *flag)["1.1"]
        assert row["motion"] == want, (flag, row["motion"])
        if flag:
            assert float(row["y_eq"]) == pytest.approx(tight["classification"]["y_eq"], rel=1e-5, abs=1e-12)
            assert row["min_gap"] == got["1.1"]["min_gap"] and row["turns"] == got["1.1"]["turns"]
    # plot phase / equilibrium --reclassify: the same call (the marker of
    # the stale case moves from rolling to the classifier's motion)
    from sph_slip import cli, plots
    from sph_slip.sweep import collect
    assert "rolling" in plots.phase_points(runs, "beta", "Re")
    fresh = plots.phase_points(runs, "beta", "Re", results=[cli._reclassified(r) for r in collect(runs)])
    assert "rolling" not in fresh and tight["classification"]["motion"] in fresh
    for kind in ("phase", "equilibrium"):
        png = tmp_path / f"{kind}_reclassified.png"
        assert cli.main(["plot", kind, str(runs), "--x", "beta", "--reclassify", "-o", str(png)]) in (0, None)
        assert png.stat().st_size > 0
    (runs / "tight" / "result.json").write_text(json.dumps(tight))
    word = "in the" if worst["where"] in ("gap", "bulk") else "at the"
    assert runner.health_summary(tight["health"], rms=True) == \
        f"density {worst['value']:.3g}% (rms {worst['rms']:.3g}%, {word} {worst['where']})"
    # a result.json written before the runner located its findings: table
    # locates them from the case directory, with the same outcome
    old = dict(tight, health=[{k: v for k, v in f.items()
                               if k not in ("at", "body_dx", "wall_dx", "where")} for f in tight["health"]])
    (runs / "tight" / "result.json").write_text(json.dumps(old))
    again = table_csv("cases_old.csv")
    assert [again["1.1"][k] for k in ("density_where", "density_body_dx", "density_wall_dx")] == \
        [got["1.1"][k] for k in ("density_where", "density_body_dx", "density_wall_dx")]


def test_failed_case_recorded_and_retried(tmp_path):
    """A case LAMMPS rejects (beta not a number) is reported failed with a
    failed.json and no result.json, does not stop the good case, and is
    retried (not skipped) by the next sweep."""
    cfg = tmp_path / "bad.toml"
    cfg.write_text('[defaults]\nres = 3\ntend = 0.1\n[[grid]]\nbeta = [1.4, "abc"]\n')
    rep = sweep.run_sweep(cfg, jobs=1, progress=False)
    assert len(rep["done"]) == 1 and len(rep["failed"]) == 1
    bad = tmp_path / "runs" / os.path.basename(rep["failed"][0][0])
    assert (bad / "failed.json").is_file() and not (bad / "result.json").exists()
    assert "ERROR" in json.loads((bad / "failed.json").read_text())["error"]
    rep2 = sweep.run_sweep(cfg, jobs=1, progress=False)
    assert len(rep2["skipped"]) == 1 and len(rep2["failed"]) == 1 and rep2["done"] == []


def test_steady_state_criterion_on_synthetic_series(tmp_path):
    """runner.steady_state: a periodic series (whole periods in each window)
    is steady, the same series with a drift of Y/d of 0.05 per window is
    not, and less than two windows of data is never steady."""
    t = np.linspace(0, 40, 4001)
    P = 2.0                                   # period: 5 periods per window of 10
    theta = -2 * np.pi * t / P                # tumbling
    Y = 0.3 + 0.02 * np.sin(2 * np.pi * t / P)
    W = np.gradient(theta, t)
    def write(name, y):
        d = np.column_stack([t, t, y, theta, 0 * t, 0 * t, W, 0.1 + 0 * t, 0.1 + 0 * t, 0 * t])
        np.savetxt(tmp_path / name, d, header="time X/d Y/d theta U V Omega gl gu rep")
        return tmp_path / name
    ok, diff = runner.steady_state(write("a.dat", Y), window=10.0, tol=0.01, omega_scale=1.0)
    assert ok and max(v for k, v in diff.items() if k != "windows") < 1e-3, diff
    ok, diff = runner.steady_state(write("b.dat", Y + 0.005 * t), window=10.0, tol=0.01)
    assert not ok and abs(diff["Y_mean"] - 0.05) < 1e-3, diff
    ok, _ = runner.steady_state(write("c.dat", Y), window=25.0, tol=0.01)
    assert not ok


def test_steady_state_of_a_tumbling_body_uses_whole_turns(tmp_path):
    """A tumbling series whose period does not divide the window (P = 2.3,
    window 4: 1.74 periods): over plain time windows the means of cos 2theta
    differ with the phase alone (by more than 0.05 here), so a steady tumble
    would never be seen; the criterion compares two windows of the same
    whole number of half turns (ending at the last crossing) and finds it
    steady to within the window bounds' resolution (one sample, 0.01, in a
    window of 4.6: 2 x 0.01/4.6 = 4.3e-3 of a unit amplitude), and still sees
    a drift of Y/d of 0.02 per window."""
    t = np.linspace(0, 30, 3001)
    P = 2.3
    theta = -np.pi * t / P - 0.3 * np.sin(2 * np.pi * t / P)   # uneven rotation
    W = np.gradient(theta, t)
    def write(name, y):
        d = np.column_stack([t, t, y, theta, 0 * t, 0 * t, W, 0.1 + 0 * t, 0.1 + 0 * t, 0 * t])
        np.savetxt(tmp_path / name, d, header="time X/d Y/d theta U V Omega gl gu rep")
        return tmp_path / name
    Y = 0.3 + 0.02 * np.sin(2 * np.pi * t / P)
    # the plain time windows, for the record: phase alone makes them differ
    late = t >= 22
    w1, w2 = late & (t < 26), t >= 26
    c = np.cos(2 * theta)
    assert abs(c[w1].mean() - c[w2].mean()) > 0.05
    ok, diff = runner.steady_state(write("a.dat", Y), window=4.0, tol=0.005)
    assert ok and "windows" in diff and max(v for k, v in diff.items() if k != "windows") < 4.3e-3, diff
    t0, t1, t2 = diff["windows"]
    assert abs((t1 - t0) - (t2 - t1)) < 0.05 and abs((t2 - t1) / P - round((t2 - t1) / P)) < 0.05
    ok, diff = runner.steady_state(write("b.dat", Y + 0.02 * t / 4.6), window=4.0, tol=0.005)
    assert not ok and diff["Y_mean"] > 0.01, diff
    # counter-clockwise: the same windows
    theta_ccw = -theta
    d = np.column_stack([t, t, Y, theta_ccw, 0 * t, 0 * t, -W, 0.1 + 0 * t, 0.1 + 0 * t, 0 * t])
    np.savetxt(tmp_path / "ccw.dat", d, header="time X/d Y/d theta U V Omega gl gu rep")
    ok, diff = runner.steady_state(tmp_path / "ccw.dat", window=4.0, tol=0.005)
    assert ok and "windows" in diff, diff
    # an oscillation across a multiple of pi and a body that stopped turning
    # at t = 15: no whole half turns; Y still swings with period P, so the
    # windows are whole periods of Y (_whole_period_windows), and with Y flat
    # they are plain time windows (no 'windows' key)
    for name, th in (("osc.dat", np.pi + 0.5 * np.sin(2 * np.pi * t / P)),
                     ("stop.dat", np.where(t < 15, theta, np.interp(15, t, theta)))):
        for yname, y, periodic in (("swing", Y, True), ("flat", 0.3 + 0 * t, False)):
            d = np.column_stack([t, t, y, th, 0 * t, 0 * t, np.gradient(th, t), 0.1 + 0 * t,
                                 0.1 + 0 * t, 0 * t])
            np.savetxt(tmp_path / name, d, header="time X/d Y/d theta U V Omega gl gu rep")
            ok, diff = runner.steady_state(tmp_path / name, window=4.0, tol=0.005)
            assert ("windows" in diff) == periodic, (name, yname, diff)
            if periodic:
                t0, t1, t2 = diff["windows"]
                assert abs((t2 - t1) / P - round((t2 - t1) / P)) < 0.05, (name, diff)


def test_steady_state_of_a_swinging_body_uses_whole_periods(tmp_path):
    """A body that swings about the vertical across the centreline (the
    L_e = 0.1 a flagship at b/dx 5, t > 100: Y/d +-0.12, theta between -17
    and -163 deg, period 10-11): with window 8 (0.74 periods) plain time
    windows differ with the phase alone (cos 2theta means by more than 0.1
    here); two windows of one whole period each find it steady to the
    sampling of the window bounds (each bound within one sample, 0.01, of a
    crossing, in a window of 10.8; a statistic spanning 2, as cos 2theta
    does, moves its mean by at most 2 x 2 x 0.01/10.8 = 3.7e-3);
    a swing whose amplitude grows by 10% per period is not steady; Y with a
    swing below 0.01 d is compared over time windows."""
    t = np.linspace(0, 80, 8001)
    P = 10.8
    ph = 2 * np.pi * t / P
    theta = -np.pi / 2 + 1.27 * np.sin(ph)
    W = np.gradient(theta, t)

    def write(name, y, th=theta):
        d = np.column_stack([t, t, y, th, 0 * t, 0 * t, np.gradient(th, t), 0.1 + 0 * t,
                             0.1 + 0 * t, 0 * t])
        np.savetxt(tmp_path / name, d, header="time X/d Y/d theta U V Omega gl gu rep")
        return tmp_path / name
    Y = 0.12 * np.sin(ph + 0.4)
    c = np.cos(2 * theta)
    w1, w2 = (t >= 64) & (t < 72), t >= 72
    assert abs(c[w1].mean() - c[w2].mean()) > 0.1
    ok, diff = runner.steady_state(write("swing.dat", Y), window=8.0, tol=0.005)
    assert ok and "windows" in diff, diff
    assert max(v for k, v in diff.items() if k != "windows") < 3.7e-3, diff
    t0, t1, t2 = diff["windows"]
    assert abs((t1 - t0) / P - 1) < 0.01 and abs((t2 - t1) / P - 1) < 0.01
    grow = np.exp(np.log(1.1) * t / P)
    ok, diff = runner.steady_state(write("grow.dat", Y * grow, -np.pi / 2 + 0.1 * grow * np.sin(ph)),
                                   window=8.0, tol=0.005)
    assert not ok, diff
    ok, diff = runner.steady_state(write("still.dat", 0.004 * np.sin(ph)), window=8.0, tol=0.005)
    assert "windows" not in diff, diff


def test_run_stops_at_steady_state_and_segments_equal_one_run(tmp_path):
    """Through the LAMMPS module: (1) with a tolerance any series meets, the
    run stops as steady at the first check after two windows (the criterion
    itself is tested on synthetic series above); (2) with an unreachable
    tolerance it runs in segments to the time limit, and its trajectory
    equals that of one plain run to 1e-12."""
    common = dict(res=5, X0=2.0, Y0=0.2, theta0=20.0)
    rest = runner.run_case(dict(common, tend=2.0), tmp_path / "rest",
                           steady=dict(window=0.4, tol=1e3, check=0.2))
    assert rest["stop"] == "steady"   # traj.dat every 100 steps = 0.0625: 6 samples a window
    assert 0.8 - 1e-9 <= rest["time"] <= 1.0 + 1e-3, rest["time"]
    flow = runner.run_case(dict(common, tend=0.6), tmp_path / "flow",
                           steady=dict(window=0.2, tol=1e-12, check=0.1))
    assert flow["stop"] == "time_limit" and abs(flow["time"] - 0.6) < 1e-3
    plain = runner.run_case(dict(common, tend=0.6), tmp_path / "plain")
    a = np.loadtxt(tmp_path / "flow" / "traj.dat", comments="#")
    b = np.loadtxt(tmp_path / "plain" / "traj.dat", comments="#")
    # the segmented run prints the setup row once more per run command: compare by time
    _, ia = np.unique(a[:, 0], return_index=True)
    _, ib = np.unique(b[:, 0], return_index=True)
    a, b = a[ia], b[ib]
    assert a.shape == b.shape and a.shape[0] > 5
    assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(b).max())


def test_slurm_array_script_deals_every_case_to_one_task():
    """examples/sweep/slurm_array.sh as Slurm would start it (DRY_RUN=1: the
    task lists its cases instead of running them): over the 4 tasks of an
    array every case of the scenario 1 slice is dealt to exactly one task,
    and a task outside an array stops with a message."""
    script = EXAMPLES / "sweep" / "slurm_array.sh"
    config = EXAMPLES / "sweep" / "scenario1_coarse.toml"
    root = EXAMPLES.parent
    dealt = []
    for task in range(4):
        env = dict(os.environ, SLURM_ARRAY_TASK_ID=str(task), SLURM_ARRAY_TASK_COUNT="4", DRY_RUN="1")
        r = subprocess.run(["bash", str(script), str(config)], cwd=root, env=env,
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        dealt += [ln.split(None, 1)[1] for ln in r.stdout.splitlines() if ln.strip()]
    assert len(dealt) == 9 and len(set(dealt)) == 9, dealt      # 3 beta x 3 slip lengths
    env = {k: v for k, v in os.environ.items() if not k.startswith("SLURM_")}
    r = subprocess.run(["bash", str(script), str(config)], cwd=root, env=dict(env, DRY_RUN="1"),
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "not a Slurm array task" in r.stderr


# The reference study's parameter sets (METHOD.md section 1 and issue 15)
STUDY_BETA = {1.1, 1.2, 1.4, 1.6, 1.8, 2.0}
STUDY_RE = {1.0, 10.0}
STUDY_SLIP = {
    1: ("Lup", {0.0, 0.1, 0.2, 0.3, 0.4}),        # L_up = L_lo
    2: ("Lup", {0.1, 0.2, 0.3, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0}),   # L_lo = 0
    3: ("Le", {0.01, 0.05, 0.1, 0.5, 1.0}),      # no-slip walls
}


@pytest.mark.parametrize("scenario", [1, 2, 3])
def test_study_configs_cover_the_reference_study(scenario):
    """examples/sweep/study_scenario{1,2,3}.toml (Re 10) and their _re1.toml
    (Re 1) hold every parameter set of the study's scenario once per start
    (several starts, METHOD.md: 'each parameter set is started from several
    initial (X0, Y0, theta0)'), with the walls of that scenario; Re 1 runs
    ten times as long with a ten times longer steady window (U0 = Re: the
    body moves ten times slower)."""
    cfgs = [sweep.load_config(EXAMPLES / "sweep" / f"study_scenario{scenario}{sfx}.toml")
            for sfx in ("", "_re1")]
    cases = [c for cfg in cfgs for c in sweep.expand(cfg)]
    by_re = {c["Re"]: c["tend"] for c in cases}
    assert by_re == {10.0: 40.0, 1.0: 400.0}, by_re
    assert [cfg["sweep"]["steady"]["window"] for cfg in cfgs] == [4.0, 40.0]
    key, values = STUDY_SLIP[scenario]
    starts = {(c["X0"], c["Y0"], c["theta0"]) for c in cases}
    assert len(starts) >= 3
    sets = [(c["Re"], c["beta"], c[key]) for c in cases]
    expected = {(re_, b, v) for re_ in STUDY_RE for b in STUDY_BETA for v in values}
    assert set(sets) == expected
    assert len(cases) == len(expected) * len(starts)       # every set from every start, once
    for c in cases:
        if scenario == 1:
            assert c["Llo"] == c["Lup"]
        elif scenario == 2:
            assert c["Llo"] == 0.0
        else:
            assert c["Lup"] == 0.0 and c["Llo"] == 0.0


@pytest.mark.parametrize("cfg", sorted(p.name for p in (EXAMPLES / "sweep").glob("*.toml")))
def test_every_example_sweep_config_is_valid(cfg):
    """Each config of examples/sweep passes the sweep's own checks (TOML,
    [sweep] settings, every case's parameters known to the deck) and
    names at least one case, none twice: a typo in a config shipped
    with the package is found here, not when a cluster job starts."""
    p = sweep.plan(EXAMPLES / "sweep" / cfg)
    keys = [tuple(sorted(c.items())) for c in p["cases"]]
    assert keys and len(set(keys)) == len(keys), cfg


def test_table_shows_every_parameter_a_case_sets(tmp_path):
    """`table` and `table --csv` add the parameters beyond the usual ones
    (here slip_opts, a deck string with a space) as columns, so that cases
    differing only in them are told apart; the text table keeps one word per
    value."""
    root = tmp_path / "runs"
    for i, form in enumerate(("navier gradient", "navier traction")):
        d = root / f"case{i}"
        d.mkdir(parents=True)
        d.joinpath("result.json").write_text(json.dumps(
            {"params": {"beta": 1.4, "Le": 0.1, "slip_opts": form}, "status": "done", "stop": "time_limit",
             "time": 40.0, "wall_time": 10.0, "nprocs": 1, "health": [],
             "classification": {"motion": "standing", "period": None, "y_eq": 0.01}}))
    env = {k: v for k, v in os.environ.items() if not k.startswith(runner._MPI_ENV_PREFIXES)}
    csv_path = tmp_path / "t.csv"
    r = subprocess.run([sys.executable, "-m", "sph_slip", "table", str(root), "--csv", str(csv_path)],
                       capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0, r.stderr
    head, *rows = r.stdout.splitlines()
    assert head.split()[1:12] == ["beta", "Re", "Lup", "Llo", "Le", "X0", "Y0", "theta0", "res", "tend",
                                  "slip_opts"]
    assert [row.split()[10] for row in rows] == ["navier_gradient", "navier_traction"]
    assert len({len(row.split()) for row in rows}) == 1
    with open(csv_path, newline="") as f:
        got = [row["slip_opts"] for row in csv.DictReader(f)]
    assert got == ["navier gradient", "navier traction"]


def test_code_version_of_a_git_archive(tmp_path):
    """A tree exported with git archive (no .git) still records the commit
    it came from: export-subst fills python/sph_slip/COMMIT, which
    code_version reads when git cannot answer; a tree without either says
    unknown."""
    root = runner.ROOT
    r = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip("not a git checkout")
    head = r.stdout.strip()
    tar = subprocess.run(["git", "-C", str(root), "archive", "HEAD", "python"],
                         capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(tmp_path)], input=tar, check=True)
    probe = ("import sys; sys.path.insert(0, sys.argv[1]); from sph_slip import runner; "
             "print(runner.code_version(runner.pathlib.Path(sys.argv[2])))")
    env = dict(os.environ, GIT_CEILING_DIRECTORIES=str(tmp_path.parent))
    out = subprocess.run([sys.executable, "-c", probe, str(tmp_path / "python"), str(tmp_path)],
                         capture_output=True, text=True, check=True, cwd=tmp_path, env=env)
    assert out.stdout.strip() == head[:12] + "-archive"
    (tmp_path / "python" / "sph_slip" / "COMMIT").write_text("$Format:%H$\n")
    out = subprocess.run([sys.executable, "-c", probe, str(tmp_path / "python"), str(tmp_path)],
                         capture_output=True, text=True, check=True, cwd=tmp_path, env=env)
    assert out.stdout.strip() == "unknown"
