"""How a campaign's runs are made: the solver calls, their time step, their modes.

The runs of one bridge, vehicle, sensor and method that differ only in speed,
temperature (the bridge's stiffness factor) and road (wheel paths) are one
`simulate_passes` call: every pass on one spatial grid, each its own dt = dx / v, its own
stiffness factor in the shared modes (docs/campaigns.md "How the passes are run"). A
pass's step is its campaign's alone (`step_speed`, `rule_factor`), so its numbers do not
depend on which other passes share its call. Passes with traffic are one such call too
(each pass its own contacts: `simulate_passes`' ``traffic``). A bridge the modal kernel
does not take and a campaign with a ``dt`` of its own are `simulate_batch` calls (one
speed each; a pass with traffic alone). `kept_modes` says which bridge modes the runs integrate.
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np

from ._spec import Campaign

__all__ = ["CUTOFF_MULTIPLE", "PASS_OPTIONS", "RULE_FACTOR", "PassRun", "convoy", "expected_at",
           "kept_modes", "make_runs", "passes_apply", "rule_factor", "run_set", "sampled",
           "scaled", "set_key", "speed_floor", "step_speed", "traffic_bound"]


class PassRun(NamedTuple):
    """A pass's run: its sample times (s), its vehicles' records through the sensor
    without its noise (one row per vehicle), their front-contact x (m), the bridge's
    frequencies at the pass's temperature (Hz), and the objects the run's cache key names
    by id (kept alive, so that their ids stay theirs)."""

    time: np.ndarray
    records: np.ndarray
    positions: np.ndarray
    frequencies: np.ndarray
    kept: tuple


def set_key(key: tuple) -> tuple:
    """All of a run's key (`driveby.campaign._run._key`) but its road (third entry) and
    stiffness factor (seventh): the runs of one time base (the same speed and
    `rule_factor`), identified together."""
    return key[:2] + key[3:6] + key[7:]


def run_set(campaign: Campaign, key: tuple) -> tuple:
    """The runs made in one call: all of `_key` but road, speed, stiffness factor and
    traffic for `simulate_passes` (the passes with traffic, each its own contacts, in a
    call of their own); but road and factor (one speed) for `simulate_batch`, where a pass
    with traffic is alone."""
    if passes_apply(campaign):
        return ("passes", *key[:2], *key[3:5], *key[7:-1], key[-1] is not None)
    return ("batch", *set_key(key))


def passes_apply(campaign: Campaign) -> bool:
    """Whether a campaign's runs can be `simulate_passes`: the modal kernel takes its
    bridge (flexible, at most MODAL_LIMIT DOFs; no support springs under a temperature law,
    which would change its modes), no time step of the user's (a spatial grid sets it) and
    no option `simulate_passes` does not have."""
    from ..solver import MODAL_LIMIT

    b, o = campaign.bridge, campaign.options
    # a file's campaign states dt = None (the rule's) and rigid_bridge = False: no effect
    # on the passes (0.1 ran every file's campaign by simulate_batch because of them)
    return (set(o) <= PASS_OPTIONS | {"dt", "rigid_bridge"} and o.get("dt") is None
            and not o.get("rigid_bridge", False)
            and int(b.flexural_dofs.size) <= MODAL_LIMIT
            and not (b.support_springs and campaign.temperature is not None))


#: The `simulate` options a campaign's passes may share with `simulate_passes`.
PASS_OPTIONS = frozenset({"start", "approach_length", "exit_length", "gravity", "newmark",
                          "n_modes", "memory_limit", "time_limit"})


def traffic_bound(campaign: Campaign) -> tuple:
    """One traffic vehicle at the high ends of the campaign's traffic distributions (its
    speed, its frequency; mean + 4 sd for a normal), both lanes: the step of a call of
    passes with traffic is this one's, so that it depends on the campaign alone, unless a
    pass drew beyond it (then that pass's own, for the call)."""
    from ..model import SprungMass, TrafficVehicle

    t = campaign.traffic
    if t is None:
        return ()

    def high(d) -> float:
        return float(d.a + 4.0 * d.b if d.kind == "normal" else d.b if d.kind == "uniform"
                     else d.a)

    f = high(t.frequency)
    car = SprungMass(1.0, (2.0 * np.pi * f) ** 2)
    return tuple(TrafficVehicle(car, 0.0, high(t.speed), 1, road)
                 for road in (t.lane_road, t.opposite_road))


def speed_floor(campaign: Campaign) -> float:
    """The slowest speed (m/s) whose accuracy rule sets the spatial step of the campaign's
    passes: the speed distribution's low end (a normal's mean - 3 sd, at least a quarter
    of its mean); a slower pass takes its own speed's step."""
    d = campaign.speed
    if d.kind == "normal":
        return float(max(d.a - 3.0 * d.b, 0.25 * d.a))
    return float(d.a)


def step_speed(campaign: Campaign, speed: float) -> float:
    """The speed whose accuracy rule sets a pass's spatial step (`speed_floor`, or the
    pass's own where it is slower): so that a pass's numbers do not depend on which others
    share its call."""
    floor = speed_floor(campaign)
    return floor if speed >= floor else float(speed)


def make_runs(campaign: Campaign, vehicle, columns: list[tuple], cache: dict,
              traffic: list | None = None, n_connected: int | None = None) -> list[PassRun]:
    """The runs of ``columns`` ((speed, stiffness factor, road) each, one `run_set`): one
    `driveby.campaign._run._run` tuple each; ``traffic`` each column's traffic (a `run_set`
    of `simulate_batch` holds one pass where there is traffic)."""
    traffic = list(traffic) if traffic is not None else [()] * len(columns)
    if passes_apply(campaign):
        return _run_passes(campaign, vehicle, columns, cache, n_connected, traffic)
    return _run_batch(campaign, vehicle, columns[0][0], [f for _, f, _ in columns], cache,
                      [r for _, _, r in columns], traffic[0], n_connected)


def _run_passes(campaign: Campaign, vehicle, columns: list[tuple], cache: dict,
                n_connected: int | None, traffic: list) -> list[PassRun]:
    """`make_runs` by `simulate_passes` (one `rule_factor` and `step_speed` among the columns):
    the bridge at the rule factor, each column its own factor relative to it, the spatial
    step of `pass_step` at the step speed; each speed's columns through the sensor
    together."""
    from ..solver import pass_step, simulate_passes

    vehicles, offsets = convoy(campaign, vehicle, n_connected)
    n = len(vehicles)
    speeds = np.array([v for v, _, _ in columns])
    factors = [f for _, f, _ in columns]
    top = rule_factor(campaign, max(factors))
    bridge = scaled(campaign.bridge, top, cache)
    v_step = step_speed(campaign, float(np.min(speeds)))
    dx = pass_step(bridge, vehicles, v_step, campaign.road, n_modes=campaign.run_options.n_modes)
    if any(traffic):  # the campaign's traffic at its fastest and stiffest (one step for all)
        dx = min([dx, *(pass_step(bridge, vehicles, v_step, campaign.road, traffic=t,
                                  n_modes=campaign.run_options.n_modes)
                        for t in (traffic_bound(campaign), *traffic) if t)])
    res = simulate_passes(bridge, vehicles, speeds, offsets, [r for _, _, r in columns],
                          stiffness_factors=[f / top for f in factors], dx=dx,
                          bridge_modes=kept_modes(campaign), options=campaign.run_options,
                          traffic=traffic if any(traffic) else None)
    acc = res.vehicle_acceleration
    if acc is None:  # kept by default: an invariant, not an input
        raise RuntimeError("simulate_passes kept no vehicle acceleration")
    x = np.asarray(res.front_contact_x)[:n]
    out: list = [None] * len(columns)
    for v in np.unique(speeds):  # one time base per speed: its columns sampled together
        idx = np.flatnonzero(speeds == v)
        t2, a2, x2 = sampled(campaign, res.time(int(idx[0])),
                             acc[idx, :n].reshape(idx.size * n, -1), x)
        a2 = a2.reshape(idx.size, n, -1)
        for j, k in enumerate(idx):
            f, road = columns[k][1], columns[k][2]
            out[k] = PassRun(t2, a2[j], x2, expected_at(campaign, f, cache),
                             (campaign.bridge, vehicle, road, campaign.sensor))
    return out


def _run_batch(campaign: Campaign, vehicle, speed: float, factors: list[float], cache: dict,
               roads: list, traffic: tuple = (), n_connected: int | None = None) -> list[PassRun]:
    """`make_runs` by `simulate_batch` (one speed and `rule_factor` among the columns): the
    bridge at that factor, each column its own factor relative to it."""
    from ..solver import simulate_batch

    vehicles, offsets = convoy(campaign, vehicle, n_connected)
    n = len(vehicles)
    top = rule_factor(campaign, max(factors))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the time-step rule's note
        batch = simulate_batch(scaled(campaign.bridge, top, cache), vehicles, speed, offsets, roads,
                               stiffness_factors=[f / top for f in factors], traffic=traffic,
                               bridge_modes=kept_modes(campaign),
                               options=campaign.run_options)
    acc = batch.vehicle_acceleration
    if acc is None:  # kept by default: an invariant, not an input
        raise RuntimeError("simulate_batch kept no vehicle acceleration")
    x = np.asarray(batch.front_contact_x)[:n]
    out = []
    for k, (road, f) in enumerate(zip(roads, factors, strict=True)):
        t2, a2, x2 = sampled(campaign, batch.time, np.asarray(acc[k])[:n], x)
        out.append(PassRun(t2, a2, x2, expected_at(campaign, f, cache),
                           (campaign.bridge, vehicle, road, campaign.sensor)))
    return out


def convoy(campaign: Campaign, vehicle, n_connected: int | None) -> tuple[list, list | None]:
    """The vehicles a pass's run drives (one; the pair's two; ``n_connected``) and their
    offsets, ``spacing`` apart."""
    from ..analysis import method_named

    n = n_connected or method_named(campaign.method).vehicles
    return [vehicle] * n, [k * campaign.spacing for k in range(n)] if n > 1 else None


def sampled(campaign: Campaign, t, a, x) -> tuple:
    """A run's (time, records, front-contact positions) through the campaign's sensor
    (filter and sampling, no noise yet), as they are without one."""
    if campaign.sensor is None:
        return t, a, x
    t2, a2 = campaign.sensor.sample(t, a)
    return t2, a2, np.stack([np.interp(t2, t, row) for row in x])


#: With a temperature law, every pass of factor <= RULE_FACTOR is integrated at the time
#: step of the bridge stiffened by RULE_FACTOR (a stiffness 10 % above the reference's:
#: 5 % more steps than the reference's own), so that a pass's numbers do not depend on
#: which others share its batch; a stiffer pass takes its own bridge's step.
RULE_FACTOR = 1.1


def rule_factor(campaign: Campaign, factor: float) -> float:
    """The stiffness factor whose bridge sets the time step of a pass of ``factor``: 1
    without a temperature law, `RULE_FACTOR` or the pass's own where it is stiffer."""
    if campaign.temperature is None:
        return 1.0
    return max(RULE_FACTOR, factor)


#: "sensor" truncation: the modes below this many times the sensor's anti-alias cut-off
#: are integrated (docs/verification.md "Modal truncation").
CUTOFF_MULTIPLE = 2.0


def kept_modes(campaign: Campaign) -> int | None:
    """The bridge modes a campaign's runs keep (`Campaign.bridge_modes`): None for all
    (``"all"``; ``"sensor"`` without a sensor, or a bridge the modal kernel does not take),
    else a count."""
    from ..solver import MODAL_LIMIT

    m = campaign.bridge_modes
    dofs = int(campaign.bridge.flexural_dofs.size)
    if m == "all" or dofs > MODAL_LIMIT or campaign.run_options.rigid_bridge:
        return None
    if not isinstance(m, str):
        return int(m)
    sensor = campaign.sensor
    if sensor is None:
        return None
    cutoff = sensor.cutoff if sensor.cutoff is not None else 0.4 * sensor.sampling_rate
    below = int(np.count_nonzero(campaign.bridge.frequencies(dofs) <= CUTOFF_MULTIPLE * cutoff))
    return max(below, campaign.n_modes, campaign.run_options.n_modes)


def expected_at(campaign: Campaign, factor: float, cache: dict) -> np.ndarray:
    """The bridge's first ``n_modes`` frequencies at a stiffness ``factor`` (Hz): the
    reference's times sqrt(factor) (exact for a uniform change of E: K scales, M stays),
    or the scaled bridge's own modal analysis where support springs do not scale."""
    bridge = campaign.bridge
    if bridge.support_springs:
        return scaled(bridge, factor, cache).frequencies(campaign.n_modes)
    return bridge.frequencies(campaign.n_modes) * np.sqrt(factor)


def scaled(bridge, factor: float, cache: dict):
    """The bridge with its E scaled by ``factor`` (EI and EA; a uniform change): one object
    per (bridge, factor) in ``cache`` (so its modes are computed once), kept with its
    source so that the id stays its own."""
    if factor == 1.0:
        return bridge
    key = ("bridge", id(bridge), float(factor))
    if key not in cache:
        cache[key] = (bridge.with_rigidity(bridge.flexural_rigidity * factor,
                                           bridge.axial_rigidity * factor), bridge)
    return cache[key][0]
