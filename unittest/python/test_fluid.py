"""Fluid-only validation of pair sph/tvf + fix sph/tvf with real lmp runs."""
import shutil

import numpy as np
import pytest

from conftest import EXAMPLES, run_lmp, printed

DECKS = __import__("pathlib").Path(__file__).parent / "decks"


def test_taylor_green_decay_rate(tmp_path):
    """Re = 100, 50 x 50: the decay rate of max|u| over t in [0.1, 1] against
    the analytic -8 pi^2 / Re (the velocity decays as exp(-8 pi^2 t/Re)).
    Measured at the default step (dt = 1e-3, late on 17 Dec 2026): +0.13%
    (max|u|) and -0.43% (fitted amplitude); the bound is 3 times the larger,
    rounded up: 1.3% (at METHOD.md's step, dt = 5e-4: -0.20% and -0.55%,
    bound 1.7%)."""
    run_lmp(EXAMPLES / "taylor_green" / "in.taylor_green", tmp_path,
            {"n": 50, "tend": 1.0, "out": "tg.dat"})
    d = np.loadtxt(tmp_path / "tg.dat")
    assert np.all(np.isfinite(d))
    t, umax, amp = d[:, 0], d[:, 1], d[:, 4]
    m = (t >= 0.1) & (t <= 1.0 + 1e-9)
    exact = -8 * np.pi ** 2 / 100
    rate = np.polyfit(t[m], np.log(umax[m]), 1)[0]
    assert abs(rate / exact - 1) < 0.013, rate
    # the fitted Taylor-Green amplitude (less noisy than a maximum) agrees too
    rate_amp = np.polyfit(t[m], np.log(amp[m]), 1)[0]
    assert abs(rate_amp / exact - 1) < 0.013, rate_amp


def test_serial_equals_two_ranks(tmp_path):
    """The same deck on 1 and 2 MPI ranks: kinetic energy after 200 steps
    agrees to 1e-10 relative (only summation order differs). At the default
    step, twice the reference step here (acoustic-bound: shift over the
    reference, reset every 5 steps), so that one rank test runs that path
    (the ellipse's rank test is viscous-bound: METHOD.md's step)."""
    deck = EXAMPLES / "taylor_green" / "in.taylor_green"
    vars_ = {"n": 50, "tend": 0.2, "out": "tg.dat"}     # dt = 1e-3: 200 steps
    (tmp_path / "np1").mkdir()
    (tmp_path / "np2").mkdir()
    out1 = run_lmp(deck, tmp_path / "np1", vars_, np=1)
    out2 = run_lmp(deck, tmp_path / "np2", vars_, np=2)
    assert "1 by 2 by 1" in out2 or "2 by 1 by 1" in out2
    assert "Step" in out1 and "   200 " in out1
    e1 = printed(out1, "final kinetic energy")
    e2 = printed(out2, "final kinetic energy")
    assert e1 > 0
    assert abs(e1 - e2) <= 1e-10 * abs(e1), (e1, e2)


def _state(path):
    return np.loadtxt(path, skiprows=9)


def test_restart_continues_uninterrupted_run(tmp_path):
    """run 2N == run N, write_restart | read_restart, run N (bit for bit up to
    1e-13 relative: the restart carries the transport velocity and the last
    accelerations)."""
    deck = DECKS / "in.restart"
    run_lmp(deck, tmp_path, {"mode": "full"})
    run_lmp(deck, tmp_path, {"mode": "write"})
    run_lmp(deck, tmp_path, {"mode": "read"})
    full, cont = _state(tmp_path / "state.full"), _state(tmp_path / "state.read")
    assert full.shape == cont.shape and full.shape[0] == 24 * 24
    np.testing.assert_array_equal(full[:, 0], cont[:, 0])
    dx = full[:, 1:3] - cont[:, 1:3]
    dx -= np.round(dx)  # unit periodic box: an atom may sit on either side
    dv = full[:, 3:] - cont[:, 3:]
    assert np.abs(dx).max() <= 1e-13
    assert np.abs(dv).max() <= 1e-13 * np.abs(full[:, 3:]).max()
    # and the run did move: the written state differs from the start
    wrote = _state(tmp_path / "state.write")
    assert np.abs(full[:, 3:] - wrote[:, 3:]).max() > 1e-3


@pytest.mark.parametrize("reset", [0, 10])
def test_sound_wave_keeps_its_amplitude_with_staged_density(tmp_path, reset):
    """A standing sound wave in a periodic box (decks/in.acoustic, c = 10,
    eta = 1e-4, dt/auto 1, density staged: the fix's default, given
    explicitly by the deck) over 54 periods (t = 5.5; period 2 pi/omega =
    0.1005 with the lattice's omega = 62.51, doc/integration.rst): the
    largest kinetic energy of each period stays within 2% (issue 12's bound)
    of the viscous envelope exp(-nu k^2 t) of the Morris term (2.2% of decay
    by t = 5.5); the leapfrog keeps a sound mode's amplitude exactly, so what
    is left is the viscous decay (measured within 0.1% of it; the kicked
    staging: x2.4e5 by t = 1)."""
    run_lmp(DECKS / "in.acoustic", tmp_path,
            {"reset": reset, "tend": 5.5, "every": 2, "out": "ke.dat"})
    t, ke = np.loadtxt(tmp_path / "ke.dat", usecols=(0, 1)).T
    ke /= ke[0]
    assert np.all(np.isfinite(ke))
    period, nu_k2 = 2 * np.pi / 62.51, 1e-4 * (2 * np.pi) ** 2
    starts = np.arange(0.0, 5.5 - period, period)
    assert len(starts) >= 50
    dev = [ke[(t >= a) & (t < a + period)].max() / np.exp(-nu_k2 * a) - 1 for a in starts]
    assert max(np.abs(dev)) < 0.02, (min(dev), max(dev))


def test_sound_wave_grows_with_kicked_density(tmp_path):
    """The same wave with density kicked (the density half-kicked
    with the last drho/dt, as the velocity): explicit Euler in the acoustic
    coupling, each mode grows by sqrt(1 + w^2 dt^2) per step; the kinetic
    energy is more than 10 times its start by t = 1 (measured 2.4e5 with
    reset 0). Why 'density staged' exists (doc/integration.rst)."""
    run_lmp(DECKS / "in.acoustic", tmp_path,
            {"reset": 0, "tend": 1.0, "every": 20, "out": "ke.dat", "density": "kicked"})
    t, ke = np.loadtxt(tmp_path / "ke.dat", usecols=(0, 1)).T
    assert ke[-1] > 10 * ke[0], ke[-1] / ke[0]


def test_sound_wave_time_step_convergence_is_second_order_with_staged_density(tmp_path):
    """Linear sound wave (amplitude 1e-3, eta = 1e-4, density staged) to
    t = 0.5 at dt/auto 1, 1/2 and 1/16: the error of the velocity field
    against dt/16 drops by more than 3.6 when dt is halved (second order:
    4.05 measured; kicked: 2.5). At METHOD.md's coefficient dt/acoustic
    0.25, so that no step of the ladder is above the reference step."""
    err = {}
    ref = None
    for frac in (0.0625, 1.0, 0.5):
        d = tmp_path / f"f{frac:g}"
        d.mkdir()
        run_lmp(DECKS / "in.acoustic", d, {"amp": 1e-3, "eta": 1e-4, "tend": 0.5, "density": "staged",
                                            "dtfrac": frac, "every": 100000, "state": "state",
                                            "fluid_opts": "dt/acoustic 0.25"})
        s = _state(d / "state")
        if ref is None:
            ref = s
            continue
        err[frac] = np.linalg.norm(s[:, 3:5] - ref[:, 3:5]) / np.linalg.norm(ref[:, 3:5])
    assert err[1.0] / err[0.5] > 3.6, err
    assert err[1.0] < 1e-3, err


def _tg_amplitude(tmp_path, name, C, opts):
    """Taylor-Green Re 1000, 40 x 40, METHOD.md's pb = rho0 c^2, no density
    diffusion (the map's scene), at dt/acoustic C: fitted amplitude over the
    exact one at t = 3, and the largest density deviation after t = 0.5."""
    wd = tmp_path / name
    wd.mkdir()
    run_lmp(EXAMPLES / "taylor_green" / "in.taylor_green", wd,
            {"n": 40, "Re": 1000, "tend": 3.0, "delta": 0.0, "pb": 100.0, "out": "tg.dat",
             "fluid_opts": f"dt/acoustic {C} {opts}"})
    d = np.loadtxt(wd / "tg.dat")
    assert np.all(np.isfinite(d))
    return d[-1, 4] / d[-1, 2], d[d[:, 0] > 0.5, 3].max(), (wd / "log.lammps").read_text()


def test_taylor_green_is_step_independent_above_the_reference_step(tmp_path):
    """METHOD.md's shift v~ - v = dt/2 a_b and the reset every 10 steps both
    scale with the step, so the answer does too: at C = 0.8 the amplitude at
    t = 3 is 17% above C = 0.25's (measured 0.959 against 0.818 with
    dt/reference none, doc/integration.rst). With the default dt/reference
    0.25, a step above 0.25 h/c shifts and resets as a step of 0.25 h/c does:
    C = 0.8 takes 3.2 times fewer steps for the same answer (measured 0.811
    against 0.818, 0.9%; density deviation after t = 0.5 2.4% against 2.5%).
    The bound 2% is twice the measured difference and 8 times below METHOD's;
    at C = 0.25 the default is METHOD's to the last digit."""
    a25, r25, log25 = _tg_amplitude(tmp_path, "ref25", 0.25, "")
    m25, _, mlog25 = _tg_amplitude(tmp_path, "method25", 0.25, "dt/reference none")
    a80, r80, log = _tg_amplitude(tmp_path, "ref80", 0.8, "")
    m80, _, _ = _tg_amplitude(tmp_path, "method80", 0.8, "dt/reference none")
    ke = lambda text: printed(text, "final kinetic energy")  # noqa: E731
    assert ke(log25) == ke(mlog25) and a25 == m25
    assert "> dt/reference" not in log25          # not in force at the reference step
    assert "> dt/reference 0.000625: transport shift over 0.000625, density summation every 3 steps" in log
    assert abs(a80 / a25 - 1) < 0.02, (a25, a80)
    assert m80 / a25 - 1 > 0.10, (a25, m80)            # what dt/reference removes
    assert r80 < 1.25 * r25, (r25, r80)    # density no worse than 1.25x (measured 0.95x)


def test_viscous_step_limit_on_taylor_green_re1(tmp_path):
    """Taylor-Green at Re 1 (40 x 40; the viscous limit binds, 8 times below
    the acoustic one): METHOD.md's viscous coefficient 0.125 h^2/nu is 4 times
    inside the explicit viscous term's stability limit. Measured on 17 Dec
    2026: dt/viscous 0.5 runs to t = 0.025 with the fitted amplitude 1.1% below
    exact (0.125: 1.4% above; the same 0.1 dx random start), 0.7 blows up by
    t = 0.01 (the linear bound of forward-Euler diffusion with this kernel's
    Laplacian lies between). Asserted: 0.5 within 3% of exact, 0.7 stops with
    fix sph/tvf's unstable-run message."""
    from sph_slip import launch
    deck = EXAMPLES / "taylor_green" / "in.taylor_green"
    res = {}
    for cv in (0.5, 0.7):
        res[cv] = launch.run(deck, tmp_path / f"cv{cv}", dict(n=40, Re=1, tend=0.025,
                                                              fluid_opts=f"dt/viscous {cv}"),
                             timeout=600)
    assert res[0.5].rc == 0, res[0.5].stdout[-2000:]
    assert "viscous 0.0003125" in res[0.5].stdout
    d = np.loadtxt(tmp_path / "cv0.5" / "tg.dat")
    assert abs(d[-1, 4] / d[-1, 2] - 1) < 0.03, d[-1]
    assert res[0.7].rc != 0 and "the run is unstable" in res[0.7].stdout
