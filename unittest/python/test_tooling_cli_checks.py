"""The tooling's command line on the flagship deck, through real LAMMPS runs:
accuracy levels are resolved exactly once (CLI and sweep), parameter names
the deck does not define are refused, and a bad sweep config, --chunk or
[sweep] key gives a one-line error with exit code 2."""
import json
import os
import pathlib
import subprocess
import sys

import pytest

from sph_slip import levels, runner


from conftest import cli_env as _env  # noqa: E402
from conftest import one_line_error  # noqa: E402
from conftest import run_cli as cli  # noqa: E402


# -- 1. level / accuracy resolved once ------------------------------------

COARSE = levels.LEVELS["coarse"]


def _resolution(casedir):
    scene = json.loads((casedir / "scene.json").read_text())
    return scene["b"] / scene["dx"]


@pytest.mark.parametrize("opt", [["--level", "coarse"],
                                 ["--accuracy", levels.worst_error("coarse")]])
def test_cli_run_with_level_or_accuracy(tmp_path, opt):
    """`run --level coarse` and `run --accuracy E` (E the coarse level's
    error) run the coarse level; result.json records level, res, dtfrac."""
    r = cli("run", *opt, "-p", "tend=0.1", "-o", tmp_path / "c")
    assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads((tmp_path / "c" / "result.json").read_text())
    assert res["params"] == {"tend": 0.1, "level": "coarse", **COARSE}
    assert _resolution(tmp_path / "c") == pytest.approx(COARSE["res"], rel=1e-12)


def test_cli_run_level_next_to_res_is_refused(tmp_path):
    r = cli("run", "--level", "coarse", "-p", "res=3", "-o", tmp_path / "c")
    one_line_error(r, "res", "level")
    assert not (tmp_path / "c").exists()


def test_sweep_cases_with_level_and_accuracy(tmp_path):
    """A sweep with a `level` block and an `accuracy` block runs both cases
    at the coarse resolution (each was resolved once, when expanded)."""
    cfg = tmp_path / "lv.toml"
    cfg.write_text('[defaults]\ntend = 0.1\n'
                   '[[grid]]\nlevel = "coarse"\nLup = 0.0\n'
                   f'[[grid]]\naccuracy = {levels.worst_error("coarse")}\nLup = 0.5\n')
    r = cli("sweep", cfg, "-j", "1", "--no-progress")
    assert r.returncode == 0, r.stdout + r.stderr[-2000:]
    assert "2 cases, 2 run, 0 already done, 0 failed" in r.stdout
    dirs = sorted(p.parent for p in (tmp_path / "runs").glob("*/result.json"))
    assert len(dirs) == 2
    for d in dirs:
        p = json.loads((d / "result.json").read_text())["params"]
        assert p["level"] == "coarse" and p["res"] == COARSE["res"] and "accuracy" not in p
        assert _resolution(d) == pytest.approx(COARSE["res"], rel=1e-12)


# -- 2. names the deck does not define --------------------------------------

def test_deck_variables_follow_includes(tmp_path):
    names, complete = runner.deck_variables()
    assert complete
    # the deck's own, one set inside an if string, and the included file's
    assert {"beta", "Lup", "tend", "level", "res", "dtfrac", "Lfac", "cfac", "body_opts"} <= names
    assert "bta" not in names and "a" not in names      # `a` is an equal-style variable
    deck = tmp_path / "in.x"
    deck.write_text("variable p index 1  # variable q index 2\ninclude ${nowhere}\n")
    names, complete = runner.deck_variables(deck)
    assert names == {"p"} and not complete
    runner.check_params({"q": 1}, deck=deck)           # cannot know: not refused
    deck.write_text("variable p index 1\n")
    with pytest.raises(ValueError, match=r"unknown deck variable.*'q'.*define p"):
        runner.check_params({"q": 1}, deck=deck)


def test_cli_run_refuses_a_misspelt_parameter(tmp_path):
    r = cli("run", "-p", "bta=1.2", "-p", "res=3", "-p", "tend=0.1", "-o", tmp_path / "c")
    msg = one_line_error(r, "'bta'", "beta", "Lup", "res", "did you mean")
    assert "traj" not in msg.split(" define ", 1)[1]     # set by the tooling, not offered
    assert not (tmp_path / "c").exists()


def test_cli_run_accepts_a_variable_of_the_included_file(tmp_path):
    """Lfac is defined in examples/common/ellipse_channel.lmp, which the deck
    includes: accepted, and it reaches LAMMPS (a shorter channel)."""
    runs = {}
    for lfac in (10, 6):
        r = cli("run", "-p", f"Lfac={lfac}", "-p", "res=3", "-p", "tend=0.1",
                "-o", tmp_path / f"L{lfac}")
        assert r.returncode == 0, r.stderr[-2000:]
        runs[lfac] = json.loads((tmp_path / f"L{lfac}" / "scene.json").read_text())["Lx"]
    assert json.loads((tmp_path / "L6" / "result.json").read_text())["params"]["Lfac"] == 6
    assert runs[6] < 0.7 * runs[10]


def test_sweep_refuses_a_misspelt_parameter_before_running(tmp_path):
    cfg = tmp_path / "s.toml"
    cfg.write_text("[defaults]\nres = 3\ntend = 0.1\n[[grid]]\nLup = [0.0, 0.5]\n"
                   "[[grid]]\nbta = 1.2\n")
    r = cli("sweep", cfg, "--no-progress")
    one_line_error(r, "'bta'", "beta")
    assert not (tmp_path / "runs").exists()
    one_line_error(cli("list", cfg), "'bta'")


# -- 3. config, --chunk and [sweep] errors ------------------------------------

GOOD = "[defaults]\nres = 3\ntend = 0.1\n[[grid]]\nLup = [0.0, 0.5]\n"


@pytest.mark.parametrize("text, words", [
    ("[sweep\noutdir = 'x'\n", ["invalid TOML", "line 1"]),
    ("[defaults]\nres = \n", ["invalid TOML"]),
    ("[[grid]]\nzip = { Lup = [0.0, 0.5], Llo = [0.0] }\n", ["zip", "unequal", "Llo"]),
    ("[sweep]\njob = 2\n" + GOOD, ["[sweep]", "'job'", "jobs"]),
    ("[sweep]\njobs = 0\n" + GOOD, ["jobs"]),
    ("[sweep]\nsteady = { window = 1.0 }\n" + GOOD, ["steady", "tol"]),
    ("[sweep]\ntimeout = -1\n" + GOOD, ["timeout"]),
    ("[sweep]\ntimeout = 'long'\n" + GOOD, ["timeout"]),
    ("[defaults]\nres = 3\n[grids]\nLup = 1\n", ["grids"]),
    ("grid = 3\n", ["grid"]),
])
@pytest.mark.parametrize("cmd", ["sweep", "list"])
def test_bad_config_one_line_error(tmp_path, text, words, cmd):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    one_line_error(cli(cmd, cfg), str(cfg.name), *words)
    assert not (tmp_path / "runs").exists()


def test_missing_config(tmp_path):
    one_line_error(cli("sweep", tmp_path / "none.toml"), "none.toml")


@pytest.mark.parametrize("chunk", ["3/3", "abc", "1/2/3", "1/0", "-1/2", "x/2"])
@pytest.mark.parametrize("cmd", ["sweep", "list"])
def test_bad_chunk_one_line_error(tmp_path, chunk, cmd):
    cfg = tmp_path / "s.toml"
    cfg.write_text(GOOD)
    one_line_error(cli(cmd, cfg, f"--chunk={chunk}"), "--chunk", repr(chunk))
    assert not (tmp_path / "runs").exists()


def test_bad_timeout_and_jobs_options(tmp_path):
    cfg = tmp_path / "s.toml"
    cfg.write_text(GOOD)
    one_line_error(cli("sweep", cfg, "--timeout", "0"), "--timeout")
    one_line_error(cli("sweep", cfg, "-j", "0"), "--jobs")
    assert not (tmp_path / "runs").exists()


def test_cli_run_bad_param_syntax(tmp_path):
    one_line_error(cli("run", "-p", "beta", "-o", tmp_path / "c"), "key=value", "'beta'")


def test_timeout_stops_one_case_and_the_others_run(tmp_path):
    """`sweep --timeout 8`: the first case (tend 100 at b/dx 3, minutes of
    work) is stopped after 8 s and recorded as failed (failed.json with the
    reason, no result.json); the next case still runs to its result. The
    next sweep retries only the stopped case."""
    cfg = tmp_path / "t.toml"
    cfg.write_text("[defaults]\nres = 3\n[[grid]]\ntend = [100.0, 0.1]\n")
    r = cli("sweep", cfg, "-j", "1", "--timeout", "8", "--no-progress", timeout=300)
    assert r.returncode == 1, r.stdout + r.stderr[-2000:]
    assert "2 cases, 1 run, 0 already done, 1 failed" in r.stdout
    assert "Traceback" not in r.stderr
    slow = next((tmp_path / "runs").glob("*tend100.0*"))
    fast = next((tmp_path / "runs").glob("*tend0.1*"))
    failed = [line for line in r.stderr.splitlines() if line.startswith("FAILED")]
    assert len(failed) == 1 and slow.name in failed[0] and "timeout" in failed[0]
    err = json.loads((slow / "failed.json").read_text())
    assert err["status"] == "failed" and "timeout" in err["error"] and "8 s" in err["error"]
    assert err["params"] == {"res": 3, "tend": 100.0}
    assert 8.0 <= err["wall_time"] < 60.0
    assert not (slow / "result.json").exists()
    assert json.loads((fast / "result.json").read_text())["status"] == "done"
    # list shows the stopped case as todo; a `[sweep] timeout` is read
    r = cli("list", cfg)
    assert sorted(line.split()[0] for line in r.stdout.splitlines()) == ["done", "todo"]
    cfg.write_text("[sweep]\ntimeout = 5\n" + cfg.read_text())
    r = cli("sweep", cfg, "--no-progress", timeout=300)
    assert r.returncode == 1 and "2 cases, 0 run, 1 already done, 1 failed" in r.stdout
    assert "5 s" in json.loads((slow / "failed.json").read_text())["error"]


def _case_process(sweep_pid):
    """The pid of the sweep's process that runs a case (spawned child)."""
    for task in pathlib.Path(f"/proc/{sweep_pid}/task").iterdir():
        for pid in (task / "children").read_text().split():
            cmd = pathlib.Path(f"/proc/{pid}/cmdline").read_bytes()
            if b"spawn_main" in cmd:
                return int(pid)
    return None


def test_a_case_whose_process_dies_does_not_stop_the_sweep(tmp_path):
    """The process of the first case is killed (SIGKILL, as a segfault or an
    MPI abort would end it) while LAMMPS runs: that case is recorded failed
    with the signal, and the next case still runs to its result."""
    import signal
    import time
    cfg = tmp_path / "k.toml"
    cfg.write_text("[defaults]\nres = 3\n[[grid]]\ntend = [100.0, 0.1]\n")
    proc = subprocess.Popen([sys.executable, "-m", "sph_slip", "sweep", str(cfg), "-j", "1",
                             "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=_env())
    try:
        victim, t0 = None, time.time()
        while victim is None and time.time() - t0 < 120:
            time.sleep(0.5)
            logs = list((tmp_path / "runs").glob("*tend100.0*/traj.dat"))
            victim = _case_process(proc.pid) if logs else None
        assert victim, "the first case did not start"
        os.kill(victim, signal.SIGKILL)
        out, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, out + err[-2000:]
    assert "2 cases, 1 run, 0 already done, 1 failed" in out
    assert "Traceback" not in err
    slow = next((tmp_path / "runs").glob("*tend100.0*"))
    fast = next((tmp_path / "runs").glob("*tend0.1*"))
    error = json.loads((slow / "failed.json").read_text())["error"]
    assert "died" in error and "SIGKILL" in error, error
    assert f"FAILED {slow}" in err and "SIGKILL" in err
    assert json.loads((fast / "result.json").read_text())["status"] == "done"


def test_python_api_still_raises(tmp_path):
    """The library functions raise ValueError (the CLI turns it into the line)."""
    from sph_slip import sweep
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[sweep\n")
    with pytest.raises(ValueError, match="invalid TOML"):
        sweep.load_config(cfg)
    with pytest.raises(ValueError, match="chunk"):
        sweep.parse_chunk("1/2/3")
    with pytest.raises(ValueError, match="unknown deck variable"):
        runner.run_case({"bta": 1.2}, pathlib.Path(tmp_path) / "c")
    assert not (tmp_path / "c").exists()
