"""Accuracy levels of the flagship deck, chosen from the accuracy-cost chart.

A case may name a level (``level = "standard"``) or a target error
(``accuracy = 0.01``) instead of a resolution. :func:`resolve` turns either
into the deck variables ``res`` (b/dx) and ``dtfrac`` (time step as a
fraction of the stability limit), so result.json and the case id record
what was run.

The errors below were measured by ``bench/accuracy_cost.py``
(doc/accuracy_cost.rst), on the chart's problems (b) and (c):

- ``jeffery``: period of the Jeffery orbit of a 2:1 ellipse in shear,
  |T/T_J - 1|, at the level's b/dx;
- ``channel``: equilibrium lateral position Y/d of a tumbling 2:1 ellipse
  in the channel (beta 2, Re 10, no slip), |Y/d - Y_inf/d|, absolute, in
  units of d. Y/d was measured at b/dx 4, 5, 7 and 10 (0.3215, 0.3326,
  0.3454, 0.3522). The Richardson fit through 5, 7 and 10 gives
  Y_inf/d = 0.3585 with order 2.03, i.e. errors 2.6%, 0.63% and 0.15% of d
  at b/dx 5, 10 and 20. The order is not established (4, 5, 7 give 0.93),
  so the table holds the upper end of the bracket, the extrapolation from
  b/dx 7 and 10 with order 1 (Y_inf/d = 0.3679): 3.5%, 1.57% and 0.79%.

None means not measured at that level. The paper level (b/dx 20) was not
run: its channel figure is the extrapolation's, and it is marked ``estimated``. The time step is
the full stability limit on every level: halving it changed no error of the
chart by more than 0.01 points of percent (Poiseuille 0.0911% vs 0.0909%).
The chart was measured at METHOD.md's step (13 Dec 2026). At the default
step since the night of 17 Dec (the acoustic coefficient doubled) the
Jeffery figure is unchanged (its viscous limit binds) and the channel's
b/dx 5 Y/d moved from 0.3326 to 0.3342, inside the fit's band of 0.0019
(doc/accuracy_cost.rst); b/dx 7 and 10 were not re-run.
"""

# res = b/dx of the ellipse; the deck examples/ellipse/in.ellipse maps
# -var level NAME to the same res (test_levels checks that they agree)
LEVELS = {
    "coarse": dict(res=5, dtfrac=1.0),
    "standard": dict(res=10, dtfrac=1.0),
    "paper": dict(res=20, dtfrac=1.0),
}

# errors per level (see the module docstring), from the chart of
# doc/accuracy_cost.rst (13 Dec 2026)
ERRORS = {
    "coarse": dict(jeffery=0.0199, channel=0.035),
    "standard": dict(jeffery=None, channel=0.0157),
    "paper": dict(jeffery=None, channel=0.0079, estimated=True),
}

ORDER = ("coarse", "standard", "paper")    # cheapest first


def worst_error(name):
    """The largest measured error of a level (None if nothing was measured)."""
    errs = [v for k, v in ERRORS[name].items() if k != "estimated" and v is not None]
    return max(errs) if errs else None


def pick(accuracy):
    """The cheapest level whose measured errors are all at most `accuracy`.

    A level with no measurement is skipped: it is not known to qualify."""
    accuracy = float(accuracy)
    if not accuracy > 0.0:
        raise ValueError(f"accuracy must be a positive error (e.g. 0.01), got {accuracy}")
    for name in ORDER:
        e = worst_error(name)
        if e is not None and e <= accuracy:
            return name
    best = min((n for n in ORDER if worst_error(n) is not None), key=worst_error, default=None)
    raise ValueError(f"no level is measured to reach accuracy {accuracy:g}: the best is "
                     f"{best} ({worst_error(best):g})" if best else
                     f"no level has a measured error (accuracy {accuracy:g} asked)")


def resolve(params):
    """params with ``level`` or ``accuracy`` replaced by res and dtfrac.

    ``level`` is kept in the result (the deck accepts and checks it); an
    explicit res or dtfrac next to a level or accuracy is an error, since it
    would silently override the choice. Resolving is idempotent: params
    that resolve() returned (a level with exactly its own res and dtfrac)
    come back unchanged, so a second call cannot fail."""
    if "level" not in params and "accuracy" not in params:
        return dict(params)
    if "level" in params and "accuracy" in params:
        raise ValueError("give level or accuracy, not both")
    own = LEVELS.get(params.get("level"), {}) if isinstance(params.get("level"), str) else {}
    if own and all(k in params and params[k] == v and type(params[k]) is type(v)
                   for k, v in own.items()):
        return dict(params)                      # already resolved
    clash = {"res", "dtfrac"} & set(params)
    if clash:
        raise ValueError(f"{sorted(clash)} given together with "
                         f"{'level' if 'level' in params else 'accuracy'}: drop one")
    out = dict(params)
    name = out.pop("accuracy", None)
    name = pick(name) if name is not None else out["level"]
    if name not in LEVELS:
        raise ValueError(f"unknown level {name!r}: one of {', '.join(ORDER)}")
    out["level"] = name
    out.update(LEVELS[name])
    return out


def table():
    """Rows (level, res, dtfrac, jeffery error, channel error, estimated)."""
    return [(n, LEVELS[n]["res"], LEVELS[n]["dtfrac"], ERRORS[n].get("jeffery"),
             ERRORS[n].get("channel"), bool(ERRORS[n].get("estimated"))) for n in ORDER]
