"""What a campaign is: passes over one bridge and one road, their conditions drawn from
stated distributions.

SI units: speeds in m/s, temperatures in degrees Celsius, stiffness coefficients per
degree Celsius.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..validation import InputError, choice, non_negative, positive, positive_int, real

__all__ = ["Campaign", "Distribution", "Fleet", "Temperature", "Traffic", "Wander"]

#: The distributions a pass's conditions are drawn from.
KINDS = ("fixed", "normal", "uniform")


@dataclass(frozen=True)
class Distribution:
    """A pass quantity's distribution.

    Parameters
    ----------
    kind : {"fixed", "normal", "uniform"}
        ``fixed``: always ``a``; ``normal``: mean ``a``, standard deviation ``b``;
        ``uniform``: between ``a`` and ``b``.
    a, b : float
        Its parameters, in the quantity's unit.
    name : str
        The quantity, for messages.
    """

    kind: str
    a: float
    b: float = 0.0
    name: str = "value"

    def __post_init__(self) -> None:
        choice(f"{self.name} distribution", self.kind, KINDS)
        real(f"{self.name} a", self.a)
        real(f"{self.name} b", self.b)
        if self.kind == "normal" and self.b < 0:
            raise InputError(f"`{self.name}`: a normal distribution's scale (standard "
                             f"deviation) must be >= 0, got {self.b!r}.")
        if self.kind == "uniform" and self.b < self.a:
            raise InputError(f"`{self.name}`: a uniform distribution needs low <= high, got "
                             f"({self.a!r}, {self.b!r}).")

    @classmethod
    def fixed(cls, value: float, name: str = "value") -> Distribution:
        return cls("fixed", value, 0.0, name)

    @classmethod
    def normal(cls, mean: float, sd: float, name: str = "value") -> Distribution:
        return cls("normal", mean, sd, name)

    @classmethod
    def uniform(cls, low: float, high: float, name: str = "value") -> Distribution:
        return cls("uniform", low, high, name)

    @property
    def mean(self) -> float:
        """The distribution's mean, in the quantity's unit."""
        return float(self.a) if self.kind in ("fixed", "normal") else 0.5 * (self.a + self.b)

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` values."""
        if self.kind == "fixed":
            return np.full(n, float(self.a))
        if self.kind == "normal":
            return rng.normal(self.a, self.b, n)
        return rng.uniform(self.a, self.b, n)


#: The stiffness factors E(T) / E_ref a temperature law may reach over its season: concrete
#: loses ~0.2-0.4 % of E per deg C, 4-16 % over a 40 deg C year; a factor outside
#: [0.5, 1.5] is a coefficient or reference in the wrong unit.
MIN_TEMPERATURE_FACTOR, MAX_TEMPERATURE_FACTOR = 0.5, 1.5
#: The fastest pass speed a campaign draws (m/s: 540 km/h, above any road vehicle).
MAX_SPEED = 150.0


@dataclass(frozen=True)
class Temperature:
    """The bridge's stiffness against temperature: E(T) = E_ref (1 + coefficient (T - reference)),
    T drawn per pass from ``season`` (deg C). Concrete's E falls ~0.2-0.4 % per deg C
    (coefficient -0.002 to -0.004 /deg C), which moves f by half that: field records show
    seasonal swings of a few percent.

    Parameters
    ----------
    coefficient : float
        d(E/E_ref)/dT (1/deg C).
    season : Distribution
        The pass temperatures (deg C).
    reference : float
        The temperature of the bridge model's E (deg C).
    """

    coefficient: float
    season: Distribution
    reference: float = 15.0

    def __post_init__(self) -> None:
        real("temperature coefficient", self.coefficient)
        real("temperature reference", self.reference)
        if not isinstance(self.season, Distribution):
            raise InputError(f"`season` must be a Distribution of temperatures (deg C), got "
                             f"{type(self.season).__name__} {self.season!r}.")
        d = self.season  # the season's ends: a normal's 4 sd
        ends = (d.a, d.b) if d.kind == "uniform" else (d.a - 4 * d.b, d.a + 4 * d.b)
        factors = [1.0 + self.coefficient * (t - self.reference) for t in ends]
        if not all(MIN_TEMPERATURE_FACTOR <= f <= MAX_TEMPERATURE_FACTOR for f in factors):
            raise InputError(
                f"the temperature law's stiffness factor reaches [{min(factors):.3g}, "
                f"{max(factors):.3g}] over the season ({ends[0]:g} to {ends[1]:g} deg C; "
                f"coefficient {self.coefficient:g} /deg C, reference {self.reference:g} deg C); "
                f"a season moves E by a few percent, within [{MIN_TEMPERATURE_FACTOR:g}, "
                f"{MAX_TEMPERATURE_FACTOR:g}]: check coefficient and reference.")

    def factor(self, temperature) -> np.ndarray:
        """E(T) / E_ref; refused where it is not positive."""
        out = 1.0 + self.coefficient * (np.asarray(temperature, dtype=float) - self.reference)
        if np.any(out <= 0):
            raise InputError(f"the temperature law gives a non-positive stiffness (factor "
                             f"{float(np.min(out)):.3g}): coefficient {self.coefficient:g} /deg C "
                             f"over the season's temperatures.")
        return out


@dataclass(frozen=True, eq=False)
class Fleet:
    """The vehicles a campaign's passes are made with: each pass draws one, with the
    ``weights``' probabilities (default equal). Vehicles drawn from parameter
    distributions are a list built from them (`Fleet.drawn`).

    Parameters
    ----------
    vehicles : sequence of Vehicle
    weights : sequence of float, optional
        Relative frequencies of the vehicles among the passes (>= 0, not all 0).
    """

    vehicles: tuple
    weights: tuple | None = None

    def __post_init__(self) -> None:
        vehicles = tuple(self.vehicles)
        if not vehicles:
            raise InputError("a `Fleet` needs at least one vehicle.")
        object.__setattr__(self, "vehicles", vehicles)
        if self.weights is not None:
            w = tuple(non_negative("weights", x) for x in self.weights)
            if len(w) != len(vehicles) or sum(w) <= 0:
                raise InputError(f"`weights` must give one non-negative weight per vehicle "
                                 f"({len(vehicles)}), not all 0; got {list(self.weights)}.")
            object.__setattr__(self, "weights", w)

    @classmethod
    def drawn(cls, make, n_models: int, seed=None) -> Fleet:
        """``n_models`` vehicles ``make(rng)`` builds from a generator seeded by ``seed``
        (its parameters drawn from stated distributions), equally likely."""
        from ..validation import as_generator

        rng = as_generator(seed)
        return cls(tuple(make(rng) for _ in range(positive_int("n_models", n_models))))

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` indices into ``vehicles``."""
        if len(self.vehicles) == 1:
            return np.zeros(n, dtype=int)
        p = None if self.weights is None else np.asarray(self.weights) / sum(self.weights)
        return rng.choice(len(self.vehicles), size=n, p=p)


#: How far a wheel path may lie from the road's line (m): half a 3.5 m lane and more.
MAX_WANDER = 2.0
#: Most lateral lines a wander may make (each line is a road profile of its own).
MAX_WANDER_LINES = 1000


@dataclass(frozen=True, eq=False)
class Wander:
    """Each pass's wheel path across the lane: its lateral offset from the campaign road's
    line drawn from ``offset`` and logged at ``step``, the road under it the line at that
    offset on one isotropic surface (`driveby.model.wheel_paths`, seeded by ``seed``: the
    surface is the bridge's, the same for every campaign that shares this object's seed).

    Parameters
    ----------
    offset : Distribution
        The lateral offset (m; a normal of standard deviation 0.1-0.3 m is typical).
    step : float
        The lateral grid (m): offsets are rounded to it and clipped to 4 scales (passes at
        one grid line share the line's profile).
    seed : int
        The surface beside the campaign road's line.
    waviness : float
        The road spectrum's exponent w (2 for ISO 8608's default).
    """

    offset: Distribution
    step: float = 0.05
    seed: int = 0
    waviness: float = 2.0

    def __post_init__(self) -> None:
        if not isinstance(self.offset, Distribution):
            raise InputError(f"wander `offset` must be a Distribution, got "
                             f"{type(self.offset).__name__}.")
        positive("wander step", self.step)
        positive("wander waviness", self.waviness)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer) \
                or self.seed < 0:
            raise InputError(f"wander `seed` must be an integer >= 0, got {self.seed!r}.")
        d = self.offset
        lo, hi = (d.a, d.b) if d.kind == "uniform" else (d.a - 4 * d.b, d.a + 4 * d.b)
        if not (np.isfinite(lo) and np.isfinite(hi)) or max(abs(lo), abs(hi)) > MAX_WANDER:
            raise InputError(f"wander `offset` reaches {max(abs(lo), abs(hi)):.3g} m from the "
                             f"road's line (4 standard deviations); wheel paths lie within "
                             f"{MAX_WANDER:g} m of it (a 3.5 m lane).")
        lines = (hi - lo) / self.step + 1
        if lines > MAX_WANDER_LINES:
            raise InputError(f"wander step {self.step:g} m makes {lines:.3g} lines across "
                             f"the lane, more than {MAX_WANDER_LINES} (each its own road "
                             "profile): a coarser step.")

    @property
    def grid(self) -> np.ndarray:
        """The lateral lines (m) passes may drive on: multiples of ``step`` within four
        scales of the distribution's centre (its ends for a uniform)."""
        d = self.offset
        if d.kind == "uniform":
            lo, hi = d.a, d.b
        else:
            lo, hi = d.a - 4 * d.b, d.a + 4 * d.b
        return np.arange(np.floor(lo / self.step), np.ceil(hi / self.step) + 1) * self.step

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` offsets on the grid (m)."""
        g = self.grid
        return np.clip(np.round(self.offset.draw(rng, n) / self.step) * self.step, g[0], g[-1])


@dataclass(frozen=True, eq=False)
class Traffic:
    """Background traffic: other vehicles crossing during a pass, drawn per pass.

    Each direction is a stream of ``flow / 2`` vehicles an hour (``opposite`` shares it
    otherwise) arriving at its end of the bridge during the pass: headways are a minimum
    (``spacing`` at the stream's mean speed) plus an exponential delay, the shifted
    exponential of traffic engineering's free-flowing streams, which keeps the flow and
    no two vehicles of a lane closer than ``spacing`` on arrival. Each vehicle is a sprung
    mass (its mass and body frequency drawn, its damping ratio stated) at its own constant
    speed. The bridge is clear of traffic and at rest at t = 0 (the run's start
    convention); vehicles arriving after the run's end are not drawn. Vehicles of one
    lane do not interact: a faster one may pass a slower one on the bridge.

    Parameters
    ----------
    flow : float
        Vehicles an hour, both directions together (>= 0).
    mass : Distribution
        Each vehicle's mass (kg; > 0 once drawn).
    speed : Distribution
        Each vehicle's speed (m/s; > 0 once drawn).
    frequency : Distribution
        Each vehicle's body frequency (Hz; > 0 once drawn); default 2 Hz (heavy vehicles'
        body bounce is 1.5-3 Hz).
    damping_ratio : float
        The suspension's damping ratio (default 0.1).
    opposite : float
        The share of the flow in the opposite direction (0-1; default 0.5).
    spacing : float
        The least distance between two arrivals in one lane (m; default 10).
    lane_road, opposite_road : RoadProfile, optional
        The roads of the same-direction lane and of the opposite one; None: the
        campaign's road (the instrumented vehicle's profile).
    """

    flow: float
    mass: Distribution
    speed: Distribution
    frequency: Distribution = field(default_factory=lambda: Distribution.fixed(2.0, "frequency"))
    damping_ratio: float = 0.1
    opposite: float = 0.5
    spacing: float = 10.0
    lane_road: Any = None
    opposite_road: Any = None

    def __post_init__(self) -> None:
        non_negative("traffic flow", self.flow)
        for name in ("mass", "speed", "frequency"):
            if not isinstance(getattr(self, name), Distribution):
                raise InputError(f"traffic `{name}` must be a Distribution, got "
                                 f"{type(getattr(self, name)).__name__}.")
        non_negative("traffic damping_ratio", self.damping_ratio)
        if not 0.0 <= real("traffic opposite", self.opposite) <= 1.0:
            raise InputError(f"traffic `opposite` must be a share in [0, 1], got "
                             f"{self.opposite!r}.")
        positive("traffic spacing", self.spacing)
        for name in ("mass", "frequency"):  # every vehicle drawn must be a vehicle
            d = getattr(self, name)
            low = d.a if d.kind in ("fixed", "uniform") else d.a - 4 * d.b
            if not low > 0:
                unit = "kg" if name == "mass" else "Hz"
                raise InputError(f"traffic `{name}` must be > 0 {unit} for every vehicle "
                                 f"drawn (its low end{'' if d.kind != 'normal' else ', mean - 4 sd'} "
                                 f"is {low:g} {unit}).")
        mean_speed = self.speed.mean
        if mean_speed <= 0:
            raise InputError(f"traffic `speed` must have a positive mean, got {mean_speed:g} "
                             "m/s.")
        for share in (1.0 - self.opposite, self.opposite):
            density = self.flow * share / 3600.0 / mean_speed  # vehicles per metre of lane
            if density * self.spacing >= 1.0:
                raise InputError(
                    f"traffic `flow` {self.flow:g} vehicles/h is "
                    "denser than the bridge can hold: "
                    f"{density * 1000:.3g} vehicles/km in a lane at the mean speed "
                    f"{mean_speed:g} m/s, where a `spacing` of {self.spacing:g} m holds at "
                    f"most {1000 / self.spacing:.3g}.")

    def draw(self, rng: np.random.Generator, duration: float, bridge_length: float) -> tuple:
        """The vehicles arriving within ``duration`` (s) of t = 0, both directions (a tuple
        of `driveby.model.TrafficVehicle`, the same-direction stream first)."""
        from ..model import SprungMass, TrafficVehicle

        out = []
        mean_speed = self.speed.mean
        for direction, share, road in ((1, 1.0 - self.opposite, self.lane_road),
                                       (-1, self.opposite, self.opposite_road)):
            rate = self.flow * share / 3600.0  # vehicles/s
            if rate <= 0:
                continue
            least = self.spacing / mean_speed
            mean_delay = 1.0 / rate - least  # > 0: checked against the lane's capacity
            t = 0.0
            while True:
                t += least + rng.exponential(mean_delay)
                if t >= duration:
                    break
                m, v, f = (float(d.draw(rng, 1)[0]) for d in (self.mass, self.speed,
                                                               self.frequency))
                for value, name in ((m, "mass"), (v, "speed"), (f, "frequency")):
                    if value <= 0:
                        raise InputError(f"traffic `{name}` drew {value:.3g}: it must be > 0 "
                                         "(narrow the distribution).")
                k = m * (2 * np.pi * f) ** 2
                c = 2 * self.damping_ratio * np.sqrt(k * m)
                out.append(TrafficVehicle(SprungMass(m, k, c), t, v, direction, road))
        return tuple(out)


#: Passes one campaign may make: each is a record held (its samples) and identified, and
#: 1e4 passes of the paper's 15 s crossing at 200 Hz hold ~0.25 GB of records.
MAX_PASSES = 10_000
#: The `simulate` keywords a campaign's ``options`` may set (the rest are its own: the
#: speed is drawn, the road, vehicles and traffic are fields).
CAMPAIGN_OPTIONS = frozenset({"start", "approach_length", "exit_length", "dt",
                              "rigid_bridge", "gravity", "newmark", "n_modes", "memory_limit",
                              "time_limit"})


@dataclass(frozen=True)
class Campaign:
    """Passes of one vehicle over one bridge and one road (the road does not change
    between passes: averaging buys only what the passes' differences allow).

    Parameters
    ----------
    bridge : Bridge
        The bridge as modelled at the temperature law's reference (healthy or damaged).
    vehicle : Vehicle or Fleet
        The instrumented vehicle, or the fleet each pass draws its vehicle from.
    road : RoadProfile
        The road every pass drives over.
    n_passes : int
        How many passes (>= 1).
    speed : Distribution
        The pass speeds (m/s), each > 0 once drawn.
    sensor : Sensor, optional
        The instrument (its noise drawn per pass); default the exact response.
    temperature : Temperature, optional
        The stiffness per pass; default the bridge as given for every pass.
    n_modes : int
        Bridge modes identified per pass.
    options : dict
        `simulate` keywords common to every pass (``start``, ``approach_length``, ``dt``).
    speed_step, temperature_step : float, optional
        The resolution (m/s, deg C) the passes' speeds and temperatures are logged at:
        each drawn value is rounded to a multiple of it, and passes with equal rounded
        values share one run (their noise apart). Default: exact, every pass its own run.
    method : str
        The identification method whose record each pass gives (`driveby.analysis.methods`:
        ``"single"`` the body, ``"contact"`` the contact point, ``"pair"`` the residual of
        two connected vehicles of the pass's model ``spacing`` apart; a plugin's by its
        name or ``"package.module:NAME"``, `driveby.analysis.method_named`). Each pass
        drives the method's ``vehicles`` connected vehicles.
    spacing : float
        The connected vehicles' spacing (m), for a method of more than one vehicle.
    traffic : Traffic, optional
        Background traffic, drawn per pass (then every pass is its own run).
    wander : Wander, optional
        Each pass's wheel path across the lane; default the road's line every pass.
    bridge_modes : int or {"sensor", "all"}
        The bridge modes the passes are integrated on (a modal truncation,
        `simulate_batch`'s: docs/verification.md "Modal truncation"). ``"sensor"``
        (default): the modes below twice the sensor's anti-alias cut-off (and at least the
        modes of interest), all of them without a sensor; ``"all"``: every mode (exact); an
        integer: that many (the lowest).
    """

    bridge: Any
    vehicle: Any
    road: Any
    n_passes: int
    speed: Distribution
    sensor: Any = None
    temperature: Temperature | None = None
    n_modes: int = 1
    options: dict = field(default_factory=dict)
    speed_step: float | None = None
    temperature_step: float | None = None
    method: str = "single"
    spacing: float = 0.0
    traffic: Traffic | None = None
    wander: Wander | None = None
    bridge_modes: int | str = "sensor"

    @property
    def run_options(self):
        """The passes' [RunOptions][driveby.RunOptions], made from ``options``."""
        from ..model import RunOptions

        return RunOptions(**self.options)

    def __post_init__(self) -> None:
        from ..model import Bridge, RoadProfile, RunOptions, Vehicle

        n = positive_int("n_passes", self.n_passes)
        if n > MAX_PASSES:
            raise InputError(f"`n_passes` {n} is more than {MAX_PASSES} passes in one campaign "
                             "(each pass is a record held and identified).")
        if not isinstance(self.bridge, Bridge):
            raise InputError(f"`bridge` must be a driveby.Bridge, got "
                             f"{type(self.bridge).__name__} {self.bridge!r:.60}.")
        if self.road is not None and not isinstance(self.road, RoadProfile):
            raise InputError(f"`road` must be a driveby.RoadProfile or None (smooth), got "
                             f"{type(self.road).__name__} {self.road!r:.60}.")
        if not isinstance(self.vehicle, Vehicle | Fleet):
            raise InputError(f"`vehicle` must be a driveby vehicle or a Fleet, got "
                             f"{type(self.vehicle).__name__} {self.vehicle!r:.60}.")
        if not isinstance(self.options, dict) or not set(self.options) <= CAMPAIGN_OPTIONS:
            given = sorted(self.options) if isinstance(self.options, dict) else self.options
            raise InputError(f"`options` must be a dict of simulate keywords among "
                             f"{sorted(CAMPAIGN_OPTIONS)} (speed, road, vehicles and traffic "
                             f"are the campaign's own), got {given!r}.")
        try:  # the passes' RunOptions, checked now (each run takes it as one object)
            RunOptions(**self.options)
        except InputError as exc:
            raise InputError(f"`options`: {exc}") from None
        if isinstance(self.bridge_modes, str):
            choice("bridge_modes", self.bridge_modes, ("sensor", "all"))
        else:
            kept = positive_int("bridge_modes", self.bridge_modes)
            have = int(self.bridge.flexural_dofs.size)
            if kept > have:
                raise InputError(f"`bridge_modes` {kept}: the bridge's mesh has {have} flexural "
                                 f"modes; give at most {have}, or \"all\".")
        positive_int("n_modes", self.n_modes)
        if not isinstance(self.speed, Distribution):
            raise InputError(f"`speed` must be a Distribution, got {type(self.speed).__name__}.")
        if self.speed.kind == "uniform" and self.speed.a <= 0:
            raise InputError(f"`speed`: a uniform distribution's low end must be > 0 m/s, got "
                             f"{self.speed.a!r}.")
        if self.speed.kind in ("fixed", "normal"):
            non_negative("speed", self.speed.a)
        top = self.speed.b if self.speed.kind == "uniform" else self.speed.a + (
            4 * self.speed.b if self.speed.kind == "normal" else 0.0)
        if not top <= MAX_SPEED:
            raise InputError(f"`speed` reaches {top:g} m/s (a normal's mean + 4 sd), faster than "
                             f"{MAX_SPEED:g} m/s: a speed in m/s?")
        for name in ("speed_step", "temperature_step"):
            if getattr(self, name) is not None:
                positive(name, getattr(self, name))
        from ..analysis import method_named

        try:  # a registered name, or "package.module:NAME" (registered now)
            declared = method_named(self.method)
        except InputError as exc:
            raise InputError(f"`method`: {exc}") from None
        if self.wander is not None and not isinstance(self.wander, Wander):
            raise InputError(f"`wander` must be a Wander or None, got "
                             f"{type(self.wander).__name__}.")
        if self.wander is not None and (self.road is None or self.road.is_smooth):
            raise InputError("`wander` has no effect on a smooth road (every wheel path is "
                             "the same smooth line): leave it out or give a rough road.")
        if self.traffic is not None and not isinstance(self.traffic, Traffic):
            raise InputError(f"`traffic` must be a Traffic or None, got "
                             f"{type(self.traffic).__name__}.")
        if self.sensor is not None:  # the instrument must sample the modes identified
            nyquist = 0.5 * float(self.sensor.sampling_rate)
            top = float(self.bridge.frequencies(self.n_modes)[-1])
            if nyquist <= top:
                raise InputError(f"the sensor's sampling_rate {self.sensor.sampling_rate:g} Hz "
                                 f"samples below mode {self.n_modes}'s {top:.3g} Hz (its Nyquist "
                                 f"frequency is {nyquist:g} Hz): give a sampling_rate above "
                                 f"{2 * top:.3g} Hz.")
        if declared.vehicles > 1:  # connected vehicles `spacing` apart
            positive("spacing", self.spacing)
            on = self.options.get("start", "on-bridge") == "on-bridge"
            if on and (declared.vehicles - 1) * self.spacing >= float(self.bridge.length):
                raise InputError(f"`spacing` {self.spacing:g} m: both vehicles of the pair start "
                                 f"on the bridge (start = 'on-bridge'), so it must be below the "
                                 f"bridge's {float(self.bridge.length):g} m.")
            fleet = self.vehicle.vehicles if isinstance(self.vehicle, Fleet) else (self.vehicle,)
            longest = max(float(getattr(v, "length", 0.0)) for v in fleet)
            if self.spacing <= longest:
                raise InputError(f"`spacing` {self.spacing:g} m must exceed the longest "
                                 f"vehicle's length {longest:g} m (the pair would overlap).")
