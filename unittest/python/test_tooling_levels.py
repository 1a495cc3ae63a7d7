"""Accuracy levels (sph_slip.levels): the deck and the tooling agree on what
each level runs, and a target accuracy picks the cheapest level measured to
reach it."""
import pathlib
import re

import pytest

from sph_slip import levels, sweep

ROOT = pathlib.Path(__file__).resolve().parents[2]
DECK = ROOT / "examples" / "ellipse" / "in.ellipse"


def test_deck_and_tooling_map_levels_to_the_same_resolution():
    text = DECK.read_text()
    deck = dict(re.findall(r'"\$\{level\} == (\w+)"\s*(?:then\s*)?"variable res index (\d+)"', text))
    assert {k: int(v) for k, v in deck.items()} == {k: v["res"] for k, v in levels.LEVELS.items()}
    # the deck's default time step fraction is the one every level uses
    dt = float(re.search(r"variable dtfrac\s+index\s+(\S+)", text).group(1))
    assert all(v["dtfrac"] == dt for v in levels.LEVELS.values())


def test_levels_cost_more_and_err_less_with_resolution():
    res = [levels.LEVELS[n]["res"] for n in levels.ORDER]
    assert res == sorted(res) and len(set(res)) == len(res)
    measured = [(levels.LEVELS[n]["res"], levels.worst_error(n)) for n in levels.ORDER
                if levels.worst_error(n) is not None]
    assert measured, "no level has a measured error"
    errs = [e for _, e in measured]
    assert errs == sorted(errs, reverse=True)


def test_pick_is_the_cheapest_level_that_reaches_the_target():
    for name in levels.ORDER:
        e = levels.worst_error(name)
        if e is None:
            continue
        picked = levels.pick(e)
        assert levels.worst_error(picked) <= e
        # every cheaper level misses the target (or is unmeasured)
        for cheaper in levels.ORDER[:levels.ORDER.index(picked)]:
            ec = levels.worst_error(cheaper)
            assert ec is None or ec > e
    best = min(e for e in (levels.worst_error(n) for n in levels.ORDER) if e is not None)
    with pytest.raises(ValueError, match="no level is measured to reach"):
        levels.pick(0.5 * best)
    with pytest.raises(ValueError, match="positive"):
        levels.pick(0.0)


def test_resolve_sets_res_and_dtfrac_and_refuses_conflicts():
    assert levels.resolve({"beta": 1.4}) == {"beta": 1.4}
    r = levels.resolve({"beta": 2.0, "level": "standard"})
    assert r == {"beta": 2.0, "level": "standard", **levels.LEVELS["standard"]}
    e = levels.worst_error("coarse")
    assert levels.resolve({"accuracy": e})["res"] == levels.LEVELS[levels.pick(e)]["res"]
    with pytest.raises(ValueError, match="res"):
        levels.resolve({"level": "paper", "res": 7})
    with pytest.raises(ValueError, match="not both"):
        levels.resolve({"level": "paper", "accuracy": 0.1})
    with pytest.raises(ValueError, match="unknown level"):
        levels.resolve({"level": "fine"})


def test_sweep_config_with_levels_expands_to_resolutions():
    cfg = {"defaults": {"tend": 1.0}, "grid": [{"beta": [1.4, 2.0], "level": ["coarse", "paper"]}]}
    cases = sweep.expand(cfg)
    assert sorted((c["beta"], c["res"]) for c in cases) == [(1.4, 5), (1.4, 20), (2.0, 5), (2.0, 20)]
    assert all(c["dtfrac"] == 1.0 for c in cases)


def test_a_level_reaches_lammps_as_its_resolution(tmp_path):
    from sph_slip import runner
    res = runner.run_case({"level": "coarse", "tend": 0.1}, tmp_path / "case")
    assert res["params"]["res"] == levels.LEVELS["coarse"]["res"]
    import json
    scene = json.loads((tmp_path / "case" / "scene.json").read_text())
    assert scene["b"] / scene["dx"] == pytest.approx(levels.LEVELS["coarse"]["res"], rel=1e-12)
