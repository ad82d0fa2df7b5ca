"""Running a campaign: each pass simulated over the campaign's road, recorded, identified.

A pass is a run of its vehicle (or of two, for the "pair" method) over the bridge (its
stiffness at the pass's temperature) at the pass's speed, through the sensor (its noise
from the pass's own seed), the method's record made from it (the body, the contact point
or the pair residual, on the bridge: `driveby.analysis.methods`), then `identify` near
the bridge's frequencies at the pass's temperature. Passes whose conditions coincide (the
same logged speed and temperature, vehicle, method) share one run and one sensor
filtering, their noise drawn apart. How the runs are made — together, on one spatial
grid — is `driveby.campaign._runs`; the passes of one time base are identified as one
stack, each about its own expected frequencies (`identified_frequencies`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..validation import InputError, as_generator
from ._runs import make_runs, rule_factor, run_set, set_key, step_speed
from ._spec import Campaign, Fleet

__all__ = ["CampaignResult", "run_campaign", "run_campaigns"]


@dataclass(frozen=True, eq=False)
class CampaignResult:
    """What a campaign's passes found.

    Attributes
    ----------
    speed : ndarray
        (n_passes,) each pass's speed (m/s).
    temperature : ndarray
        (n_passes,) each pass's temperature (deg C; NaN without a temperature law).
    frequencies : ndarray
        (n_passes, n_modes) the frequencies `identify` found (Hz): a peak above the
        false-alarm threshold in the window about the pass's expected frequency; NaN where
        there was none. Whether it is the bridge's (and not the vehicle's, a driving
        harmonic or the road's) is not known in the field, and is not checked here: the
        campaign's scatter carries it into the detector.
    expected : ndarray
        (n_passes, n_modes) the bridge's frequencies at each pass's temperature (Hz):
        where each pass looked.
    vehicle : ndarray
        (n_passes,) the index of each pass's vehicle in the campaign's `Fleet` (0 for one
        vehicle).
    offset : ndarray
        (n_passes,) each pass's wheel path's lateral offset (m; 0 without a `Wander`).
    traffic : ndarray
        (n_passes,) the traffic's mass on the bridge while the pass's vehicle is on it, as
        mode 1 feels it (kg: each contact's static load / g times mode 1's squared shape
        at its position, of max 1, averaged over time; 0 without `Traffic`): what a site's
        weigh-in-motion station and cameras could log; a covariate of `detect`.
    """

    speed: np.ndarray
    temperature: np.ndarray
    frequencies: np.ndarray
    expected: np.ndarray
    vehicle: np.ndarray
    offset: np.ndarray | None = None
    traffic: np.ndarray | None = None

    @property
    def n_passes(self) -> int:
        return int(self.speed.size)

    @property
    def identified(self) -> np.ndarray:
        """(n_modes,) the number of passes that identified each mode."""
        return np.sum(np.isfinite(self.frequencies), axis=0)

    @property
    def pooled(self) -> np.ndarray:
        """(n_modes,) the mean identified frequency over the passes that identified it (Hz;
        NaN where none did)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanmean(self.frequencies, axis=0)

    @property
    def pooled_error(self) -> np.ndarray:
        """(n_modes,) the standard error of `pooled` (Hz): the passes' spread / sqrt(n)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanstd(self.frequencies, axis=0, ddof=1) / np.sqrt(self.identified)


def run_campaign(campaign: Campaign, seed=None, *, runs: dict | None = None) -> CampaignResult:
    """Run every pass of ``campaign`` (module docstring).

    Parameters
    ----------
    campaign : Campaign
    seed : int or numpy.random.Generator, optional
        Draws the passes' speeds and temperatures, then each pass's sensor noise.
    runs : dict, optional
        A cache of runs shared between calls (campaigns over the same bridge, vehicle,
        road and sensor at the same conditions reuse them): pass the same dict.

    Returns
    -------
    CampaignResult

    Raises
    ------
    InputError
        A drawn speed <= 0 (a distribution that reaches it), a temperature law that gives a
        non-positive stiffness.
    """
    return run_campaigns([(campaign, seed)], runs=runs)[0]


def run_campaigns(jobs, *, runs: dict | None = None) -> list[CampaignResult]:
    """`run_campaign` for many (campaign, seed) pairs at once: the runs of every campaign
    are made together (`_batch_runs`), and the passes of each time base are identified
    together (one stack of spectra, each pass about its own expected frequencies), the
    time bases one after the other. Each result equals what `run_campaign` gives for
    its pair (to the kernels' round-off)."""
    cache = {} if runs is None else runs
    plans = [plan_passes(c, as_generator(s), cache) for c, s in jobs]
    results = [(np.full((p.n, p.campaign.n_modes), np.nan),
                np.empty((p.n, p.campaign.n_modes))) for p in plans]
    groups: dict[tuple, list[tuple[int, int]]] = {}
    for j, p in enumerate(plans):
        for i in range(p.n):
            groups.setdefault(_key(p, i), []).append((j, i))
    _batch_runs(plans, groups, cache)
    sets: dict[tuple, list[tuple]] = {}  # the runs of one time base and record method
    for key, members in groups.items():
        sets.setdefault(set_key(key), []).append((key, members))
    for entries in sets.values():
        _identify_set(entries, plans, cache, results)
    return [CampaignResult(p.speeds, p.temperatures, f, e, p.vehicle_index, p.offsets,
                           _loads(p, cache)) for p, (f, e) in zip(plans, results, strict=True)]


def _loads(p: _Plan, cache: dict) -> np.ndarray:
    """Each pass's traffic mass on the bridge while its vehicle is on it (`traffic_load`)."""
    from ..model import traffic_load, vehicle_on_bridge

    out = np.zeros(p.n)
    if not any(p.traffic):
        return out
    length = p.campaign.bridge.length
    modal = p.campaign.bridge.modal_analysis(1)
    shape = modal.vertical_shapes[0] / np.max(np.abs(modal.vertical_shapes[0]))

    def weight(x):
        return np.interp(x, modal.node_positions, shape) ** 2

    for i in range(p.n):
        if p.traffic[i]:
            t, _, x, _ = pass_run(p, i, cache)
            on = vehicle_on_bridge(x[0], x[0] - p.vehicles[i].length, length)
            out[i] = traffic_load(p.traffic[i], t[on], length, weight)
    return out


def _identify_set(entries: list, plans: list, cache: dict, results: list) -> None:
    """The passes of one time base (``entries``: (key, members) of one `_set_key`) recorded
    with their noise and identified in stacks, each about its own expected frequencies."""
    from ..analysis import records_per_stack

    first = plans[entries[0][1][0][0]]
    c, vehicle = first.campaign, first.vehicles[entries[0][1][0][1]]
    speed, fv = float(first.speeds[entries[0][1][0][1]]), float(vehicle.frequencies()[0])
    method = declared_method(c.method)
    pending: list[tuple] = []  # (j, i, record, expected)
    where = (speed, c.bridge.length, fv)
    for _, members in entries:
        t, a, x, fb = pass_run(plans[members[0][0]], members[0][1], cache)
        for j, i in members:
            made = pass_record(method, c, vehicle, t, a, x, plans[j].noise_seeds[i])
            if pending and (pending[0][2][0].size != made[0].size
                            or not np.array_equal(pending[0][2][0], made[0])):
                _identify(pending, where, results)  # another time base (runs made apart)
            pending.append((j, i, made, fb))
            if len(pending) >= records_per_stack(made[0].size):
                _identify(pending, where, results)
    _identify(pending, where, results)


def _identify(pending: list[tuple], where: tuple, results: list) -> None:
    """Identify the ``pending`` passes' records ((j, i, (time, record), expected) on one time
    base) together, each about its own expected frequencies, into ``results``; empty it."""
    from ..analysis import identified_frequencies

    if not pending:
        return
    speed, length, fv = where
    found = identified_frequencies(pending[0][2][0], np.stack([r[1] for _, _, r, _ in pending]),
                                   speed, length, np.stack([e for *_, e in pending]), fv)
    for (j, i, _, fb), f in zip(pending, found, strict=True):
        results[j][0][i] = f
        results[j][1][i] = fb
    pending.clear()


def _batch_runs(plans, groups: dict, cache: dict) -> None:
    """The runs not yet in ``cache``, made together where they can be: the runs of one
    bridge, vehicle, sensor and method that differ only in speed, temperature (the
    bridge's stiffness factor) and road (passes on their own wheel paths, `Wander`) are
    one `simulate_passes` (each column its own speed and factor, one spatial grid; where
    it applies: `passes_apply`); otherwise the runs of one speed are one
    `simulate_batch` (a pass with traffic its own run); passes with traffic are one
    `simulate_passes` of their own where it applies. Every kernel's numbers equal
    single runs' at the same step to round-off (~1e-10)."""
    sets: dict[tuple, list] = {}
    for key, members in groups.items():
        if (*key, None) not in cache:
            j, i = members[0]
            sets.setdefault(run_set(plans[j].campaign, key), []).append((key, plans[j], i))
    for items in sets.values():
        _, p, i = items[0]
        made = make_runs(p.campaign, p.vehicles[i], [(float(q.speeds[k]), float(q.factors[k]),
                                                  q.roads[k]) for _, q, k in items],
                         cache, [q.traffic[k] for _, q, k in items])
        for (key, q, k), run in zip(items, made, strict=True):
            cache[(*key, None)] = run._replace(kept=(*run.kept, q.traffic[k]))


def _key(p: _Plan, i: int) -> tuple:
    """What pass ``i`` of ``p``'s run is made of: passes with one key share a run."""
    c = p.campaign
    return (id(c.bridge), id(p.vehicles[i]), id(p.roads[i]), id(c.sensor),
            p.options_key, float(p.speeds[i]), float(p.factors[i]),
            c.n_modes, c.method, float(c.spacing), rule_factor(c, float(p.factors[i])),
            step_speed(c, float(p.speeds[i])), c.bridge_modes,
            id(p.traffic[i]) if p.traffic[i] else None)


def pass_run(p: _Plan, i: int, cache: dict, n_connected: int | None = None) -> tuple:
    """Pass ``i``'s run (time, records without noise, front-contact positions, the
    bridge's frequencies at its temperature), from ``cache`` or made into it;
    ``n_connected`` as for `_run`."""
    key = (*_key(p, i), n_connected)
    if key not in cache:
        run = _run(p.campaign, p.vehicles[i], float(p.speeds[i]), float(p.factors[i]), cache,
                   p.traffic[i], p.roads[i], n_connected)
        cache[key] = run._replace(kept=(*run.kept, p.traffic[i]))
    run = cache[key]
    return run.time, run.records, run.positions, run.frequencies


@dataclass(frozen=True, eq=False)
class _Plan:
    """A campaign's passes drawn: logged speeds (m/s), temperatures (deg C, NaN without a
    law), stiffness factors, noise seeds and vehicles (their index in the fleet)."""

    campaign: Campaign
    speeds: np.ndarray
    temperatures: np.ndarray
    factors: np.ndarray
    noise_seeds: np.ndarray
    vehicle_index: np.ndarray
    vehicles: tuple
    traffic: tuple
    roads: tuple
    offsets: np.ndarray

    @cached_property
    def options_key(self) -> str:
        """The campaign's run options as a key (`_key`), written once."""
        return repr(sorted(self.campaign.options.items()))

    @property
    def n(self) -> int:
        return int(self.speeds.size)


def plan_passes(campaign: Campaign, rng: np.random.Generator, cache: dict) -> _Plan:
    """Draw a campaign's passes (in this order: speeds, temperatures, noise seeds, the
    fleet's vehicles, each pass's traffic, then the wheel paths' offsets); the wheel
    paths' roads are made once per (road, wander) in ``cache``."""
    n = campaign.n_passes
    speeds = _logged(campaign.speed.draw(rng, n), campaign.speed_step)
    if np.any(speeds <= 0):
        raise InputError(f"`speed` drew {float(np.min(speeds)):.3g} m/s: a pass needs a speed > 0 "
                         "(narrow the distribution).")
    law = campaign.temperature
    temps = (_logged(law.season.draw(rng, n), campaign.temperature_step) if law is not None
             else np.full(n, np.nan))
    factors = law.factor(temps) if law is not None else np.ones(n)
    seeds = rng.integers(0, 2**63 - 1, n)
    fleet = campaign.vehicle if isinstance(campaign.vehicle, Fleet) else Fleet((campaign.vehicle,))
    index = fleet.draw(rng, n)
    vehicles = tuple(fleet.vehicles[j] for j in index)
    traffic: tuple = ((),) * n
    if campaign.traffic is not None:
        extra = campaign.options.get("approach_length", 0.0) + campaign.options.get(
            "exit_length", 0.0) + 2 * campaign.spacing  # up to three vehicles (shapes)
        traffic = tuple(
            campaign.traffic.draw(np.random.default_rng(s), (campaign.bridge.length + extra
                                                             + v.length) / speed,
                                  campaign.bridge.length)
            for s, v, speed in zip(rng.integers(0, 2**63 - 1, n), vehicles, speeds,
                                   strict=True))
    offsets = np.zeros(n)
    roads: tuple = (campaign.road,) * n
    if campaign.wander is not None:
        offsets = campaign.wander.draw(rng, n)
        lines = _paths(campaign.road, campaign.wander, cache)
        roads = tuple(lines[round(float(y) / campaign.wander.step)] for y in offsets)
    return _Plan(campaign, speeds, temps, factors, seeds, index, vehicles, traffic, roads,
                 offsets)


def _paths(road, wander, cache: dict) -> dict:
    """The wheel paths of ``wander``'s grid beside ``road``, by grid index (one set per
    (road, wander) in ``cache``, kept with its sources so that the ids stay theirs)."""
    from ..model import wheel_paths

    key = ("paths", id(road), id(wander))
    if key not in cache:
        grid = wander.grid
        lines = wheel_paths(road, grid, wander.seed, waviness=wander.waviness)
        cache[key] = ({round(float(y) / wander.step): r for y, r in zip(grid, lines,
                                                                         strict=True)},
                      road, wander)
    return cache[key][0]


def _logged(values: np.ndarray, step: float | None) -> np.ndarray:
    """``values`` rounded to multiples of ``step`` (unchanged without one)."""
    return values if step is None else np.round(values / step) * step


def declared_method(name: str):
    from ..analysis import method_named

    return method_named(name)


def pass_record(method, campaign: Campaign, vehicle, t, a, x, noise_seed) -> tuple:
    """A pass's record of ``method`` (time, acceleration on the bridge): the run's sampled
    histories ``a`` (one row per vehicle, positions ``x``) with the pass's sensor noise,
    drawn vehicle by vehicle from ``noise_seed``."""
    from ..analysis import Measurement

    rng = np.random.default_rng(noise_seed)
    noisy = [row + campaign.sensor.noise(t.size, rng) if campaign.sensor is not None
             else row for row in a]
    tracks = [(t, row, xs) for row, xs in zip(noisy, x, strict=True)]
    try:
        return method.record(Measurement.of(tracks, vehicle, campaign.bridge.length))
    except InputError as exc:
        raise InputError(f"campaign method {method.name!r}: {exc}") from None


def _run(campaign: Campaign, vehicle, speed: float, factor: float, cache: dict,
         traffic: tuple = (), road=None, n_connected: int | None = None):
    """One pass's run (`driveby.campaign._runs.PassRun`: time, the vehicles' records
    through the sensor without its noise (one row per vehicle: the pair's two for the
    "pair" method), their front-contact positions, the bridge's frequencies at
    ``factor``, and the objects the cache's key names). ``n_connected``: that many of the
    vehicle ``spacing`` apart instead (the shapes' three connected vehicles). A call of
    one (`_runs`: the step of its `rule_factor` and `step_speed`, as in a call of many)."""
    return make_runs(campaign, vehicle, [(speed, factor, campaign.road if road is None else road)],
                     cache, [traffic], n_connected)[0]


