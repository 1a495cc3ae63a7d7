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
  in the channel (beta 2, Re 10, no slip), |Y/d - Y_inf/d| against the
  Richardson extrapolation; absolute, in units of d.

None means not measured at that level (the paper level was not run in full:
its figures are the extrapolation's, marked ``estimated``). The time step is
the full stability limit on every level: halving it changed no error of the
chart by more than 0.01 points of percent (Poiseuille 0.0911% vs 0.0909%).
"""

# res = b/dx of the ellipse; the deck examples/ellipse/in.ellipse maps
# -var level NAME to the same res (test_levels checks that they agree)
LEVELS = {
    "coarse": dict(res=5, dtfrac=1.0),
    "standard": dict(res=10, dtfrac=1.0),
    "paper": dict(res=20, dtfrac=1.0),
}

# measured errors per level (see the module docstring); filled from the
# chart, doc/accuracy_cost.rst
ERRORS = {
    "coarse": dict(jeffery=0.0199, channel=None),
    "standard": dict(jeffery=None, channel=None),
    "paper": dict(jeffery=None, channel=None, estimated=True),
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
    would silently override the choice."""
    if "level" not in params and "accuracy" not in params:
        return dict(params)
    if "level" in params and "accuracy" in params:
        raise ValueError("give level or accuracy, not both")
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
