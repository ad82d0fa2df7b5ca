"""Is the bridge damaged? A detector over two campaigns, its probability of detection and
the smallest damage a campaign design detects.

The statistic (one mode, one-sided: damage lowers stiffness and so the frequency): the
healthy baseline campaign's identified frequencies are regressed on the passes'
covariates x (temperature, speed; centred on the baseline's means), f = a + x beta, and
the test campaign's residuals r = f - (a + x beta) are averaged. Under "no change", with
the passes' scatter s (pooled over both campaigns: the same instrument and road),

    t = mean(r) / (s sqrt(1 / N_b + xbar_t^T (X_b^T X_b)^-1 xbar_t + 1 / N_t))

is Student's t with N_b + N_t - 2 - q degrees of freedom (q covariates): the prediction
error of a new group's mean, exact for normal scatter. The alarm is t below that
distribution's ``false_alarm`` quantile.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..validation import InputError, positive_int
from ._run import CampaignResult
from ._spec import MAX_PASSES

__all__ = ["MIN_FALSE_ALARM", "MIN_TRIALS", "Detection", "DetectionCurve", "DetectionRate", "detect",
           "detection_curve", "detection_rate", "detector_arguments",
           "minimum_detectable_damage"]

#: A rate resting on fewer trials (pairs whose statistic could be formed) is not shown as
#: a number and no minimum detectable damage is read from it: with 10 trials the 95 %
#: Wilson interval of a rate is at least 0.28 wide (0.72-1.00 for 10 of 10), with 1 trial
#: it spans 0.79 whatever the outcome.
MIN_TRIALS = 10
#: The smallest false-alarm probability a detector takes: below it no campaign could check
#: the rate (1e12 healthy pairs), and scipy's Student's t quantile returns +inf for some
#: degrees of freedom from ~1e-300 (5 of them at 1e-300), which would alarm on every pair.
MIN_FALSE_ALARM = 1e-12


@dataclass(frozen=True)
class Detection:
    """The detector's verdict on one test campaign against one baseline.

    Attributes
    ----------
    statistic : float
        t (module docstring); NaN where it could not be formed.
    threshold : float
        The alarm threshold: the t distribution's ``false_alarm`` quantile.
    alarm : bool
        statistic < threshold.
    shift : float
        The test passes' mean residual (Hz): the frequency change seen.
    reason : str
        "" or why there is no statistic (too few passes identified the mode).
    """

    statistic: float
    threshold: float
    alarm: bool
    shift: float
    reason: str = ""


def detect(baseline: CampaignResult, test: CampaignResult, *, mode: int = 1,
           false_alarm: float = 0.05, covariates: Sequence[str] | None = None) -> Detection:
    """Compare a test campaign with a healthy baseline (module docstring).

    Parameters
    ----------
    baseline, test : CampaignResult
    mode : int
        The bridge mode (1-based).
    false_alarm : float
        The probability of an alarm when nothing changed, in [MIN_FALSE_ALARM, 0.5).
    covariates : sequence of {"temperature", "speed", "traffic"}, optional
        What the baseline's frequencies are regressed on: the passes' temperature (the
        environment), speed (the identified frequency moves with it: the coupled
        system's band is crossed differently, and the identification's bias with it) and
        traffic (its mass on the bridge during the pass as mode 1 feels it:
        `CampaignResult.traffic`). Default: temperature and speed where the baseline's
        passes vary in them; traffic only when asked (measured: it correlates 0.33 with
        the identified frequency at 1000 vehicles/h and regressing on it did not raise the
        detection rate: docs/campaigns.md).

    Returns
    -------
    Detection
    """
    from scipy.stats import t as student

    for name, given in (("baseline", baseline), ("test", test)):
        if not isinstance(given, CampaignResult):
            raise InputError(f"`{name}` must be a CampaignResult (run_campaign), got "
                             f"{type(given).__name__} {given!r:.60}.")
    p, m = detector_arguments(false_alarm, mode, min(baseline.frequencies.shape[1],
                                                     test.frequencies.shape[1]), "identified")
    okb, okt = np.isfinite(baseline.frequencies[:, m]), np.isfinite(test.frequencies[:, m])
    fb, ft = baseline.frequencies[okb, m], test.frequencies[okt, m]
    values = {"temperature": (baseline.temperature[okb], test.temperature[okt]),
              "speed": (baseline.speed[okb], test.speed[okt])}
    if baseline.traffic is not None and test.traffic is not None:
        values["traffic"] = (baseline.traffic[okb], test.traffic[okt])
    if covariates is None:
        names = [k for k, (xb, xt) in values.items() if k != "traffic"
                 and xb.size > 1 and np.all(np.isfinite(xb))
                 and np.all(np.isfinite(xt)) and np.ptp(xb) > 0]
    else:
        names = list(covariates)
        for k in names:
            if k not in values:
                raise InputError(f"`covariates` entry {k!r}: accepted: {sorted(values)}.")
    n_b, n_t, q = fb.size, ft.size, len(names)
    dof = n_b + n_t - 2 - q
    threshold = float(student.ppf(p, max(dof, 1)))
    if n_t < 1 or n_b < q + 2 or dof < 1:
        return Detection(np.nan, threshold, False, np.nan,
                         f"mode {mode} identified in {n_b} baseline and {n_t} test passes: "
                         f"too few for the statistic (at least {q + 2} and 1)")
    centre = np.array([values[k][0].mean() for k in names])
    xb = np.column_stack([values[k][0] for k in names]) - centre if q else np.zeros((n_b, 0))
    xt = np.column_stack([values[k][1] for k in names]) - centre if q else np.zeros((n_t, 0))
    a = fb.mean()
    gram = xb.T @ xb
    if q and np.linalg.matrix_rank(gram) < q:
        return Detection(np.nan, threshold, False, np.nan,
                         f"mode {mode}: the baseline's passes do not vary in {names}: no slope "
                         "to compensate by")
    beta = np.linalg.solve(gram, xb.T @ (fb - a)) if q else np.zeros(0)
    rb = fb - a - xb @ beta
    rt = ft - a - xt @ beta
    shift = float(rt.mean())
    ss = float(np.sum(rb**2) + np.sum((rt - shift) ** 2))
    s = np.sqrt(ss / dof)
    d = xt.mean(axis=0)
    lever = float(d @ np.linalg.solve(gram, d)) if q else 0.0
    se = s * np.sqrt(1.0 / n_b + lever + 1.0 / n_t)
    if not se > 0:
        return Detection(np.nan, threshold, False, shift, f"mode {mode}: the passes' "
                         "frequencies do not scatter (no noise): no scale to judge a shift by")
    stat = shift / se
    return Detection(float(stat), threshold, bool(stat < threshold), shift)


def false_alarm_rate(value, name: str = "`false_alarm`") -> float:
    """A detector's false-alarm probability checked: a number in [MIN_FALSE_ALARM, 0.5)."""
    import numbers

    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not MIN_FALSE_ALARM <= float(value) < 0.5:
        raise InputError(f"{name} must lie in [{MIN_FALSE_ALARM:g}, 0.5), got {value!r} (below "
                         f"{MIN_FALSE_ALARM:g} no campaign could check the rate and Student's "
                         "t quantile is not computed reliably).")
    return float(value)


def target_probability(value, name: str = "`target`") -> float:
    """The P(detect) a minimum detectable damage is defined by: a number in (0, 1)."""
    import numbers

    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not 0.0 < float(value) < 1.0:
        raise InputError(f"{name} must lie in (0, 1), got {value!r}.")
    return float(value)


def detector_arguments(false_alarm, mode, available: int, what: str) -> tuple[float, int]:
    """A detector's ``false_alarm`` (`false_alarm_rate`) and ``mode`` (1-based, among the
    ``available`` modes the campaigns ``what``: "identified", "have") checked; returns the
    rate and the mode's 0-based index."""
    p = false_alarm_rate(false_alarm)
    m = positive_int("mode", mode) - 1
    if m >= available:
        raise InputError(f"`mode` {mode}: the campaigns {what} {available} modes.")
    return p, m


@dataclass(frozen=True)
class DetectionRate:
    """How often a detector alarmed over repeated campaign pairs.

    Attributes
    ----------
    rate : float
        Alarms / trials (trials: the pairs where the statistic could be formed).
    low, high : float
        The 95 % Wilson interval of ``rate``.
    alarms, trials : int
    unavailable : int
        Pairs without a statistic (too few passes identified the mode).
    """

    rate: float
    low: float
    high: float
    alarms: int
    trials: int
    unavailable: int

    @property
    def pairs(self) -> int:
        """The campaign pairs tried: trials plus the unavailable ones."""
        return self.trials + self.unavailable

    def enough(self, min_trials: int = MIN_TRIALS) -> bool:
        """Whether the rate rests on at least ``min_trials`` trials."""
        return self.trials >= min_trials

    def shown(self, min_trials: int = MIN_TRIALS) -> str:
        """The rate as a reader should see it: ``"0.85 [0.64, 0.95] (20 of 20 pairs)"``, or
        ``"too few identified passes (1 of 20 pairs)"`` below ``min_trials`` trials."""
        counted = f"{self.trials} of {self.pairs} pairs"
        if not self.enough(min_trials):
            return f"too few identified passes ({counted})"
        return f"{self.rate:.2f} [{self.low:.2f}, {self.high:.2f}] ({counted})"

    @classmethod
    def counted(cls, alarms: int, trials: int, unavailable: int) -> DetectionRate:
        """The rate and its Wilson interval from the counts (NaN without a trial)."""
        from ..analysis import wilson_interval

        low, high = wilson_interval(alarms, trials) if trials else (np.nan, np.nan)
        return cls(alarms / trials if trials else np.nan, low, high, int(alarms), int(trials),
                   int(unavailable))


def detection_rate(make_baseline: Callable[[int], CampaignResult],
                   make_test: Callable[[int], CampaignResult], repeats: int, *,
                   mode: int = 1, false_alarm: float = 0.05, seed: int = 0) -> DetectionRate:
    """P(alarm) over ``repeats`` independent campaign pairs: ``make_baseline(seed)`` and
    ``make_test(seed)`` run a campaign from a seed (`run_campaign`), the seeds distinct
    across pairs and between the two campaigns of a pair."""
    n = positive_int("repeats", repeats)
    alarms = trials = missing = 0
    for r in range(n):
        d = detect(make_baseline(seed + 2 * r), make_test(seed + 2 * r + 1), mode=mode,
                   false_alarm=false_alarm)
        if d.reason:
            missing += 1
            continue
        trials += 1
        alarms += int(d.alarm)
    return DetectionRate.counted(alarms, trials, missing)


def minimum_detectable_damage(severities: Sequence[float], rates: Sequence[DetectionRate], *,
                              target: float = 0.9, min_trials: int = MIN_TRIALS) -> float:
    """The smallest severity whose detection rate reaches ``target`` (and every larger one
    does), NaN if none: from rates measured at increasing ``severities``. A rate on fewer
    than ``min_trials`` trials is not read: it never counts as reaching the target."""
    s = np.asarray(severities, dtype=float)
    if s.size != len(rates) or np.any(np.diff(s) <= 0):
        raise InputError("`severities` must increase and pair with `rates`.")
    target = target_probability(target)
    hit = np.array([r.enough(min_trials) and r.rate >= target for r in rates])
    for i in range(s.size):
        if hit[i:].all():
            return float(s[i])
    return float("nan")


@dataclass(frozen=True, eq=False)
class DetectionCurve:
    """P(detect) against damage severity and the number of passes.

    Attributes
    ----------
    severities : ndarray
        (n_s,) the damage severities tried (fraction of EI lost in the zone).
    passes : ndarray
        (n_p,) the passes per campaign tried.
    rates : tuple of tuple of DetectionRate
        ``rates[i][j]``: N = passes[i], severity j.
    false_alarms : tuple of DetectionRate
        Per pass count, the alarms of healthy against healthy (the stated rate, checked).
    minimum : ndarray
        (n_p,) the minimum detectable damage (`minimum_detectable_damage`; NaN where no
        severity tried reaches the target).
    target : float
        The P(detect) the minimum is defined by.
    statistics : ndarray
        (n_p, 1 + n_s, repeats) the detector's statistic of every pair: index 0 the healthy
        test, then each severity (NaN where it could not be formed).
    thresholds : ndarray
        (n_p, 1 + n_s, repeats) the alarm thresholds they were compared with.
    """

    severities: np.ndarray
    passes: np.ndarray
    rates: tuple
    false_alarms: tuple
    minimum: np.ndarray
    target: float
    statistics: np.ndarray
    thresholds: np.ndarray

    @property
    def probability(self) -> np.ndarray:
        """(n_p, n_s) the detection rates (whatever their trials: see `DetectionRate.shown`)."""
        return np.array([[r.rate for r in row] for row in self.rates])

    def minimum_shown(self, i: int) -> str:
        """The minimum detectable damage of ``passes[i]`` as a reader should see it: the
        severity, "> tried" (no severity reached the target), or why none could be read."""
        if np.isfinite(self.minimum[i]):
            return f"{self.minimum[i]:g}"
        few = [f"{s:g}" for s, r in zip(self.severities, self.rates[i], strict=True)
               if not r.enough()]
        if few:
            return "not determined: too few identified passes at severity " + ", ".join(few)
        return "> tried"


#: Passes a detection curve may make in all (every pass count's repeats of a baseline,
#: a healthy test and a test per severity): at ~4 ms a pass identified (docs/campaigns.md)
#: a million is about an hour on 2 cores.
MAX_CURVE_PASSES = 1_000_000


def curve_arguments(passes, repeats, baseline_passes, n_severities: int,
                    seed) -> tuple[list[int], int, int | None]:
    """A detection curve's pass counts, repeats and baseline passes checked, with its seed
    and its size (`MAX_CURVE_PASSES`) before any campaign runs; returns the pass counts,
    the repeats and the baseline's passes (None: as each test's)."""
    from ..validation import as_generator

    if isinstance(passes, str | bytes) or not hasattr(passes, "__len__") or len(passes) == 0:
        raise InputError(f"`passes` must be a non-empty list of pass counts, got {passes!r}.")
    counts = [positive_int("passes", n) for n in passes]
    reps = positive_int("repeats", repeats)
    nb = None if baseline_passes is None else positive_int("baseline_passes", baseline_passes)
    if min([nb] if nb is not None else counts) < 2:
        raise InputError("a baseline campaign needs >= 2 passes for its scatter: give "
                         f"`baseline_passes` >= 2 (got passes {counts}, baseline_passes "
                         f"{baseline_passes!r}).")
    for n in [*counts, *([nb] if nb is not None else [])]:
        if n > MAX_PASSES:
            raise InputError(f"a pass count {n} is more than {MAX_PASSES} passes in one "
                             "campaign.")
    total = reps * sum((nb if nb is not None else n) + n * (1 + n_severities) for n in counts)
    if total > MAX_CURVE_PASSES:
        raise InputError(f"this detection curve makes {total} passes (repeats x the pass "
                         f"counts' baselines and tests), more than {MAX_CURVE_PASSES} (about "
                         "an hour here): fewer repeats or pass counts.")
    as_generator(seed)  # an int >= 0
    return counts, reps, nb


def detection_curve(campaign, damage: Callable[[float], object], severities: Sequence[float],
                    passes: Sequence[int], repeats: int, *, mode: int = 1,
                    false_alarm: float = 0.05, target: float = 0.9, seed: int = 0,
                    baseline_passes: int | None = None,
                    progress: Callable[[int, int], None] | None = None) -> DetectionCurve:
    """The detection rate of a campaign design against damage severity and pass count.

    For each pass count N and repeat r, one healthy baseline campaign (``baseline_passes``
    passes, default N) is compared with a healthy test campaign (the false alarms) and
    with a test campaign on ``damage(s)`` for every severity s (common random numbers:
    the same baseline for every severity of a repeat). Runs are shared through one cache:
    a campaign's cost is its distinct pass conditions (`Campaign.speed_step`) plus one
    identification per pass.

    Parameters
    ----------
    campaign : Campaign
        The healthy campaign; its ``n_passes`` is replaced by each of ``passes``.
    damage : callable
        ``damage(severity) -> Bridge``: the damaged bridge (e.g. `damaged` with a
        `StiffnessLoss` of that severity).
    severities : sequence of float
        Increasing severities in (0, 1).
    passes : sequence of int
        Passes per campaign (>= 1; the baseline needs >= 2 for a scatter).
    repeats : int
        Campaign pairs per cell.
    mode, false_alarm : as for `detect`.
    target : float
        P(detect) defining the minimum detectable damage (0.9 in the issue).
    seed : int
        Every campaign's seed derives from it, its pass count, repeat and severity.
    baseline_passes : int, optional
        Passes of the baseline campaign (default: as the test's).
    progress : callable, optional
        ``progress(done, total)`` after each pass count (``total = len(passes)``).

    Returns
    -------
    DetectionCurve
    """
    from dataclasses import replace

    from ..model import Bridge
    from ._run import run_campaigns
    from ._spec import Campaign

    if not isinstance(campaign, Campaign):
        raise InputError(f"`campaign` must be a driveby.campaign.Campaign, got "
                         f"{type(campaign).__name__} {campaign!r:.60}.")
    false_alarm_rate(false_alarm)  # every check before any campaign runs
    target = target_probability(target)
    sev = np.asarray(severities, dtype=float)
    if sev.ndim != 1 or sev.size == 0 or np.any(np.diff(sev) <= 0):
        raise InputError(f"`severities` must increase, got {list(severities)}.")
    counts, reps, nb_fixed = curve_arguments(passes, repeats, baseline_passes, sev.size, seed)
    hurt = [damage(float(s)) for s in sev]
    for s, b in zip(sev, hurt, strict=True):
        if not isinstance(b, Bridge):
            raise InputError(f"`damage({s:g})` must return the damaged driveby.Bridge, got "
                             f"{type(b).__name__} {b!r:.60}.")
    cache: dict = {}
    rate = DetectionRate.counted

    rows, fas, minimum = [], [], []
    stats = np.full((len(counts), sev.size + 1, reps), np.nan)
    limits = np.full_like(stats, np.nan)
    for k, n in enumerate(counts):
        nb = n if nb_fixed is None else nb_fixed
        tests = [replace(campaign, n_passes=n)] + [replace(campaign, bridge=b, n_passes=n)
                                                   for b in hurt]
        base = replace(campaign, n_passes=nb)
        jobs = []
        for r in range(reps):  # the repeat's baseline, then its healthy and damaged tests
            jobs.append((base, np.random.default_rng([seed, n, r, 0])))
            jobs += [(c, np.random.default_rng([seed, n, r, j + 1])) for j, c in enumerate(tests)]
        found = run_campaigns(jobs, runs=cache)
        tallies = np.zeros((len(tests), 3), dtype=int)  # alarms, trials, unavailable
        per = len(tests) + 1
        for r in range(reps):
            for j in range(len(tests)):
                d = detect(found[r * per], found[r * per + 1 + j], mode=mode,
                           false_alarm=false_alarm)
                stats[k, j, r], limits[k, j, r] = d.statistic, d.threshold
                if d.reason:
                    tallies[j, 2] += 1
                else:
                    tallies[j, 0] += int(d.alarm)
                    tallies[j, 1] += 1
        fas.append(rate(*tallies[0]))
        row = tuple(rate(*tallies[j + 1]) for j in range(sev.size))
        rows.append(row)
        minimum.append(minimum_detectable_damage(sev.tolist(), row, target=target))
        if progress is not None:
            progress(k + 1, len(counts))
    return DetectionCurve(sev, np.array(counts), tuple(rows), tuple(fas), np.array(minimum),
                          float(target), stats, limits)
