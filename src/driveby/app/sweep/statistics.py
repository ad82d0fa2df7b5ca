"""Statistics of sweep rows: Wilson intervals and identification tables."""

from __future__ import annotations

import math

from ...analysis import wilson_interval

__all__ = ["error_table", "identification_table", "wilson_interval"]


def _method(name: str):
    from ...analysis import methods

    for m in methods():
        if m.name == name:
            return m
    raise KeyError(f"no identification method {name!r}")


def identification_table(rows, by: tuple[str, str], method: str, mode: int,
                         outcome: str = "identified"):
    """Probability of the ``outcome`` ("identified" or "misidentified") of ``mode`` by
    ``method`` over the seeds, per cell of ``by``: a DataFrame with columns by + [n, k, p,
    low, high, unavailable].

    Rows whose identification could not be made (status other than "ok": a record too
    short, a failed subtraction) are not trials: they are counted apart in
    ``unavailable``, and p is NaN in a cell with no trial.
    """
    import pandas as pd

    m = _method(method)
    col = m.column(outcome, mode)
    status = m.column("status")
    out = []
    for key, grp in rows.groupby(list(by)):
        usable = grp[grp[status] == "ok"] if status in grp else grp
        k, n = int(usable[col].sum()), len(usable)
        lo, hi = wilson_interval(k, n)
        out.append(dict(zip(by, key if isinstance(key, tuple) else (key,), strict=True))
                   | {"n": n, "k": k, "p": k / n if n else math.nan, "low": lo, "high": hi,
                      "unavailable": len(grp) - n})
    return pd.DataFrame(out)


def error_table(rows, by: tuple[str, ...], method: str, mode: int):
    """Accuracy of the estimates of ``mode`` by ``method`` per cell of ``by``, over the rows
    where a peak was detected (identified or misidentified): median and 90th percentile of |f - f_bare| and of
    |f - f_coupled| (Hz), with the number of estimates. A DataFrame with columns by +
    [n, bare_median, bare_p90, coupled_median, coupled_p90]."""
    import numpy as np
    import pandas as pd

    m = _method(method)
    ok = rows[rows[m.column("detected", mode)] == 1]
    out = []
    for key, grp in ok.groupby(list(by)):
        bare = np.abs(grp[m.column("error", mode)].to_numpy(float))
        cpl = np.abs(grp[m.column("coupled_error", mode)].to_numpy(float))
        out.append(dict(zip(by, key if isinstance(key, tuple) else (key,), strict=True))
                   | {"n": len(grp), "bare_median": float(np.median(bare)),
                      "bare_p90": float(np.percentile(bare, 90)),
                      "coupled_median": float(np.median(cpl)),
                      "coupled_p90": float(np.percentile(cpl, 90))})
    return pd.DataFrame(out, columns=[*by, "n", "bare_median", "bare_p90", "coupled_median",
                                      "coupled_p90"])
