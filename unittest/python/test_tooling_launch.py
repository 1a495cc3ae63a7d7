"""sph_slip.launch with the real lmp: the command line, the environment of
the child, the cache (reused when the key matches, run again when a deck
file or a variable changes), failures, the timeout and mpirun -np 2."""
import json
import os
import shutil

import pytest

from sph_slip import launch

DECK = """variable x index 1
variable p getenv PMIX_SPH_SLIP_TEST
include ${inc}
print "x=${x} y=${y} pmix=[${p}]"
print "ran" append ${out} screen no
info communication
"""


@pytest.fixture
def deck(tmp_path):
    """A deck that includes a second file (named by a variable), prints its
    variables and appends one line to runs.txt per lmp run."""
    (tmp_path / "in.t").write_text(DECK)
    (tmp_path / "inc.lmp").write_text("variable y index 7\n")
    return tmp_path / "in.t"


def runs(wd):
    f = wd / "runs.txt"
    return len(f.read_text().splitlines()) if f.exists() else 0


def test_run_passes_variables_and_cleans_the_mpi_environment(deck, tmp_path, monkeypatch):
    """-var values reach the deck; a PMIX_* variable of this process (as an
    MPI_Init leaves them) does not reach the child."""
    monkeypatch.setenv("PMIX_SPH_SLIP_TEST", "leaked")
    wd = tmp_path / "run"
    r = launch.run(deck, wd, dict(x=3, inc=tmp_path / "inc.lmp", out="runs.txt"), log="none")
    assert r.rc == 0 and r.ok and not r.cached and not r.timed_out, r.output[-2000:]
    assert "x=3 y=7 pmix=[]" in r.stdout
    assert "Nprocs = 1," in r.stdout
    assert r.cmd[:3] == [launch.lmp_path(), "-in", str(deck)]
    assert r.cmd[r.cmd.index("x") - 1:r.cmd.index("x") + 2] == ["-var", "x", "3"]
    assert r.wall > 0 and runs(wd) == 1 and not (wd / launch.CACHE).exists()


def test_cache_reuses_a_finished_run_and_reruns_when_a_deck_file_changes(deck, tmp_path):
    wd = tmp_path / "run"
    # out names a file of the run directory, an output: not part of the key
    v = dict(x=2, inc=tmp_path / "inc.lmp", out="runs.txt")
    first = launch.run(deck, wd, v, log="none", cache=True)
    assert first.rc == 0 and not first.cached and runs(wd) == 1
    rec = json.loads((wd / launch.CACHE).read_text())
    assert rec["format"] == launch.FORMAT and rec["rc"] == 0 and rec["cmd"] == first.cmd
    assert rec["variables"] == {"x": "2", "inc": str(tmp_path / "inc.lmp"), "out": "runs.txt"}
    # the deck and the included file (named by a variable), with their hashes
    assert set(rec["files"]) == {str(deck.resolve()), str((tmp_path / "inc.lmp").resolve())}
    assert rec["files"][str(deck.resolve())] == launch.sha256(deck)

    again = launch.run(deck, wd, v, log="none", cache=True)
    assert again.cached and runs(wd) == 1                   # lmp did not run (runs.txt exists now)
    assert (again.rc, again.stdout, again.cmd, again.key) == (first.rc, first.stdout, first.cmd,
                                                              first.key)
    assert launch.lookup(deck, wd, v, log="none").key == first.key

    (tmp_path / "inc.lmp").write_text("variable y index 8\n")   # an included file changes
    assert launch.lookup(deck, wd, v, log="none") is None
    third = launch.run(deck, wd, v, log="none", cache=True)
    assert not third.cached and runs(wd) == 2 and "x=2 y=8" in third.stdout
    assert third.key != first.key

    deck.write_text(DECK + "print done\n")                      # the deck itself changes
    assert not launch.run(deck, wd, v, log="none", cache=True).cached and runs(wd) == 3
    assert not launch.run(deck, wd, dict(v, x=5), log="none", cache=True).cached  # a variable
    assert runs(wd) == 4
    assert not launch.run(deck, wd, dict(v, x=5), log="none", cache=True, force=True).cached
    assert runs(wd) == 5


def test_a_failed_run_is_rerun_unless_failures_are_cached(tmp_path):
    bad = tmp_path / "in.bad"
    bad.write_text('print "ran" append runs.txt screen no\nnot_a_command\n')
    wd = tmp_path / "run"
    r = launch.run(bad, wd, log="none", cache=True)
    assert r.rc != 0 and "ERROR" in r.output and runs(wd) == 1
    with pytest.raises(launch.LaunchError, match="Unknown command"):
        r.check()
    assert not launch.run(bad, wd, log="none", cache=True).cached and runs(wd) == 2
    kept = launch.run(bad, wd, log="none", cache=True, cache_failures=True)
    assert kept.cached and kept.rc == r.rc and runs(wd) == 2


def _alive(token):
    """Processes whose command line contains token (from /proc)."""
    out = []
    for d in os.listdir("/proc"):
        try:
            with open(f"/proc/{d}/cmdline", "rb") as f:
                if token.encode() in f.read():
                    out.append(int(d))
        except (OSError, ValueError):
            pass
    return out


def test_timeout_under_mpirun_leaves_no_process(tmp_path):
    """Open MPI starts the ranks in process groups of their own: the timeout
    stops mpirun with SIGTERM, which it passes on, so neither the ranks nor
    what they started (here a shell sleep) outlive it."""
    slow = tmp_path / "in.slowmpi"
    slow.write_text("shell sleep 31.75\nprint never\n")
    r = launch.run(slow, tmp_path, np=2, log="none", timeout=3)
    assert r.timed_out and r.rc == launch.TIMEOUT_RC and r.wall < 20
    assert _alive("sleep 31.75") == [] and _alive(str(slow)) == []


def test_timeout_kills_the_run(tmp_path):
    slow = tmp_path / "in.slow"
    slow.write_text("shell sleep 30\nprint never\n")
    r = launch.run(slow, tmp_path, log="none", timeout=2, cache=True, cache_failures=True)
    assert r.timed_out and r.rc == launch.TIMEOUT_RC and r.wall < 20
    assert "TIMEOUT after 2 s" in r.stdout and "never" not in r.stdout
    # a timed-out run is never reused
    assert launch.cached(tmp_path).timed_out
    r2 = launch.run(slow, tmp_path, log="none", timeout=1, cache=True, cache_failures=True)
    assert not r2.cached and r2.timed_out


def test_mpirun_two_ranks(deck, tmp_path):
    wd = tmp_path / "mpi"
    r = launch.run(deck, wd, dict(inc=tmp_path / "inc.lmp", out="runs.txt"), np=2, log="log.lammps",
                   timeout=300)
    assert r.rc == 0, r.output[-3000:]
    assert r.cmd[:4] == ["mpirun", "-np", "2", "--oversubscribe"]
    assert "Nprocs = 2," in r.stdout and "x=1 y=7" in r.stdout
    assert (wd / "log.lammps").exists() and runs(wd) == 1     # print ... append: rank 0 only


def test_relative_deck_is_taken_from_the_callers_directory(deck, tmp_path, monkeypatch):
    """A relative deck path names the deck as seen from here, not from the
    run directory lmp runs in."""
    monkeypatch.chdir(tmp_path)
    r = launch.run("in.t", "rel", dict(inc="../inc.lmp", out="runs.txt"), log="none",
                   cache=True)
    assert r.rc == 0 and "y=7" in r.stdout and r.cmd[2] == str(deck)
    assert str((tmp_path / "inc.lmp").resolve()) in r.files      # outside the run directory


def test_lmp_path_order(monkeypatch, tmp_path):
    """The argument, $SPH_SLIP_LMP, ROOT/build/lammps-build/lmp, lmp on
    PATH, the bare name: each step seen on its own, in a fake ROOT and a
    PATH of one directory made here."""
    root, bindir = tmp_path / "root", tmp_path / "bin"
    built = root / "build" / "lammps-build" / "lmp"
    built.parent.mkdir(parents=True)
    bindir.mkdir()
    monkeypatch.setattr(launch, "ROOT", root)
    monkeypatch.setenv("PATH", str(bindir))
    monkeypatch.setenv("SPH_SLIP_LMP", "/some/lmp")
    assert launch.lmp_path("/other/lmp") == "/other/lmp"
    assert launch.lmp_path() == "/some/lmp"
    monkeypatch.delenv("SPH_SLIP_LMP")
    assert launch.lmp_path() == "lmp"                     # nothing anywhere
    on_path = bindir / "lmp"
    on_path.write_text("#!/bin/sh\n")
    on_path.chmod(0o755)
    assert launch.lmp_path() == str(on_path)
    built.write_text("#!/bin/sh\n")
    assert launch.lmp_path() == str(built)                # the build before PATH


IF_DECK = """variable b index 1
if "${b} == 1" then "include ${inc}" else &
   "include other.lmp"
print "y=${y}" append ${out} screen no
"""


def test_includes_in_the_branches_of_an_if_are_keyed(tmp_path):
    """An include inside an if, in either branch, is part of the key: a
    changed file of the branch taken runs again, and so does one of the
    branch not taken (every branch is keyed: which one runs is LAMMPS'
    decision at run time)."""
    wd = tmp_path / "run"
    wd.mkdir()
    (tmp_path / "in.if").write_text(IF_DECK)
    (tmp_path / "taken.lmp").write_text("variable y index 7\n")
    (wd / "other.lmp").write_text("variable y index 8\n")
    v = dict(inc=tmp_path / "taken.lmp", out="runs.txt")
    r = launch.run(tmp_path / "in.if", wd, v, log="none", cache=True, check=True)
    assert "y=7" in (wd / "runs.txt").read_text()
    assert str((tmp_path / "taken.lmp").resolve()) in r.files
    assert str((wd / "other.lmp").resolve()) in r.files
    assert launch.run(tmp_path / "in.if", wd, v, log="none", cache=True).cached
    (tmp_path / "taken.lmp").write_text("variable y index 9\n")
    r = launch.run(tmp_path / "in.if", wd, v, log="none", cache=True)
    assert not r.cached and runs(wd) == 2 and (wd / "runs.txt").read_text().endswith("y=9\n")
    (wd / "other.lmp").write_text("variable y index 10\n")
    assert not launch.run(tmp_path / "in.if", wd, v, log="none", cache=True).cached
    assert runs(wd) == 3


def test_an_include_the_key_cannot_follow_is_refused_for_the_cache(tmp_path):
    """An include named by a string variable the deck computes: refused with
    cache=True (CacheError naming the include and the variable, nothing run);
    without the cache it runs."""
    (tmp_path / "in.s").write_text('variable f string inc.lmp\ninclude ${f}\n'
                                   'print "ran y=${y}" append runs.txt screen no\n')
    wd = tmp_path / "run"
    wd.mkdir()
    (wd / "inc.lmp").write_text("variable y index 5\n")
    with pytest.raises(launch.CacheError, match=r"include \$\{f\}.*f is neither passed"):
        launch.run(tmp_path / "in.s", wd, log="none", cache=True)
    assert runs(wd) == 0 and not (wd / launch.CACHE).exists()
    assert launch.run(tmp_path / "in.s", wd, log="none", check=True).rc == 0
    assert runs(wd) == 1


def test_a_second_process_in_the_same_run_directory_is_refused(tmp_path):
    """Two processes: a child runs a deck that sleeps 4 s in directory wd
    (launch.run); a run started here in wd meanwhile stops at once with
    BusyError naming the child's pid and touches nothing; once the child has
    ended, the same call runs."""
    import subprocess
    import sys
    import time
    deck = tmp_path / "in.sleep"
    deck.write_text('print "ran" append runs.txt screen no\nshell touch started\n'
                    'shell sleep 4\n')
    wd = tmp_path / "wd"
    wd.mkdir()
    code = ("import sys; from sph_slip import launch; "
            "sys.exit(launch.run(sys.argv[1], sys.argv[2], log='none', cache=True).rc)")
    child = subprocess.Popen([sys.executable, "-c", code, str(deck), str(wd)],
                             env=launch.clean_env())
    try:
        t0 = time.time()
        while not (wd / "started").exists():
            assert child.poll() is None and time.time() - t0 < 60, "the child did not start"
            time.sleep(0.05)
        t1 = time.time()
        with pytest.raises(launch.BusyError, match=rf"pid {child.pid} .*is running in this"):
            launch.run(deck, wd, log="none", cache=True)
        assert time.time() - t1 < 2.0                     # at once, not after the child
        assert runs(wd) == 1 and not (wd / launch.CACHE).exists()
        assert child.wait(60) == 0
    finally:
        if child.poll() is None:
            child.kill()
    assert json.loads((wd / launch.CACHE).read_text())["rc"] == 0
    r = launch.run(deck, wd, log="none")                   # free again
    assert r.rc == 0 and runs(wd) == 2


def test_clean_env_and_fmt():
    env = launch.clean_env({"PMIX_RANK": "0", "OMPI_COMM_WORLD_SIZE": "2", "OMPI_MCA_ess_x": "1",
                            "OMPI_MCA_rmaps_base_oversubscribe": "1", "PATH": "/bin"}, EXTRA=3)
    assert env == {"OMPI_MCA_rmaps_base_oversubscribe": "1", "PATH": "/bin", "EXTRA": "3"}
    assert [launch.fmt(v) for v in (True, False, 0.1, 3, "a b", os.sep)] == \
        ["1", "0", "0.1", "3", "a b", os.sep]


# -- what the case runner (result.json) shares with launch ------------------

def test_case_result_records_its_inputs_and_a_changed_deck_is_not_done(tmp_path):
    """runner.run_case records in result.json the sha256 of the deck and of
    common (launch.deck_files, the list the launch cache keys); is_done with
    the current inputs, as the sweep and `list` ask, is False once the deck
    has changed (here a copy of the flagship deck, one comment added)."""
    from sph_slip import runner
    deck = tmp_path / "in.ellipse"
    shutil.copyfile(runner.DECK, deck)
    params, d = dict(res=3, tend=0.02), tmp_path / "c"
    res = runner.run_case(params, d, deck=deck)
    inputs = runner.case_inputs(params, d, deck=deck)
    assert inputs[str(deck.resolve())] == launch.sha256(deck)
    assert inputs[str(runner.COMMON.resolve())] == launch.sha256(runner.COMMON)
    assert res["inputs"] == inputs
    assert json.loads((d / runner.RESULT).read_text())["inputs"] == inputs
    assert runner.is_done(d, inputs)
    deck.write_text(deck.read_text() + "# edited\n")
    assert not runner.is_done(d, runner.case_inputs(params, d, deck=deck))
    assert runner.is_done(d)                              # present, inputs not asked


def test_case_runner_refuses_a_directory_another_process_holds(tmp_path):
    """Two processes: a child holds the case directory's lock
    (launch.dir_lock, as launch.run and run_case do); run_case here stops
    with BusyError naming the child's pid, before LAMMPS starts (no
    log.lammps, no failed.json)."""
    import subprocess
    import sys
    from sph_slip import runner
    d = tmp_path / "c"
    code = ("import sys; from sph_slip import launch\n"
            "with launch.dir_lock(sys.argv[1]):\n"
            "    print('held', flush=True); sys.stdin.read()\n")
    child = subprocess.Popen([sys.executable, "-c", code, str(d)], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True, env=launch.clean_env())
    try:
        assert child.stdout.readline().strip() == "held"
        with pytest.raises(launch.BusyError, match=rf"pid {child.pid} .*is running in this"):
            runner.run_case(dict(res=3, tend=0.02), d)
        assert sorted(p.name for p in d.iterdir()) == [launch.LOCK]
    finally:
        child.communicate("", timeout=30)
    assert child.returncode == 0
