"""Identification methods, each declared once, and the outcome of a method for a mode.

A method says what it needs (how many connected vehicles, ``vehicles``, and whether it
needs the vehicle's parameters, ``vehicle_model``), how its record is made from what a
crossing measured (``record``, from a `Measurement`), which coupled prediction its
frequencies are judged against (`Method.prediction`: by default the coupled frequencies of
its ``vehicles`` connected vehicles on the bridge; a method may declare its own,
``predict``), and the
columns it adds to a sweep's rows (names, units, meaning). The sweeps, their report,
campaigns and the command line read these declarations; a new method is one `Method` and
one `register` call, and every column name is made by `Method.column` alone.

Methods from outside driveby: a package declares an entry point in the group
``driveby.methods`` whose object is a `Method` (registered the first time `methods` is
called), and a file or the command line may name one as ``"package.module:NAME"``
(`method_named`).

The outcome of a method for a mode is one of `OUTCOMES`, the same everywhere:

* ``identified``: a peak was detected (above the false-alarm threshold) and lies in the
  `accepted` band of the coupled prediction;
* ``misidentified``: detected, but farther than that (a driving harmonic, the vehicle, a
  roughness peak taken for the bridge);
* ``hidden``: nothing detected;
* ``unavailable``: the identification could not be made (a record too short, a failed
  subtraction, a vehicle without the parameters the method needs).

The accepted band is ``[f_low - TOLERANCE_CELLS / T, f_high + TOLERANCE_CELLS / T]``:
f_low and f_high the lowest and highest coupled frequency of the mode during the crossing
(`driveby.analysis.coupled_frequency_band`: the carrier sweeps through them, so the record's peak
lies between them), widened by one frequency-resolution cell 1/T of the record (T its
duration, s; a peak of a finite record is not located better than that). A peak outside
it belongs to something else: the mode's band is a few percent wide at most (Case 1: 3.829
to 3.881 Hz for one car), while driving harmonics sit n v / L apart.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from ..validation import InputError
from ._registry import Registry, column_name

__all__ = ["ENTRY_POINTS", "MODE_QUANTITIES", "OUTCOMES", "TOLERANCE_CELLS", "Column",
           "Measurement", "Method", "PluginWarning", "accepted", "method_named", "methods",
           "outcome", "register", "unregister"]

#: The outcomes of a method for a mode, in the order maps and tables show them.
OUTCOMES = ("identified", "misidentified", "hidden", "unavailable")
#: Widening of the accepted band, in frequency-resolution cells (1/T) of the record.
TOLERANCE_CELLS = 1.0


def accepted(duration: float, low_hz, high_hz) -> tuple[np.ndarray, np.ndarray]:
    """The accepted band (Hz) of an identification: the coupled band ``[low_hz, high_hz]``
    widened by ``TOLERANCE_CELLS / duration`` each side; ``duration`` the record's (s)."""
    cell = TOLERANCE_CELLS / float(duration)
    return (np.asarray(low_hz, dtype=float) - cell, np.asarray(high_hz, dtype=float) + cell)


def outcome(available: bool, detected: bool, frequency_hz: float, low_hz: float,
            high_hz: float) -> str:
    """The outcome (one of `OUTCOMES`) of one method for one mode, ``[low_hz, high_hz]``
    the accepted band."""
    if not available:
        return "unavailable"
    if not detected:
        return "hidden"
    return "identified" if low_hz <= frequency_hz <= high_hz else "misidentified"


@dataclass(frozen=True)
class Column:
    """One column of a sweep's rows: its name, unit ("" for none) and meaning."""

    name: str
    unit: str
    meaning: str


#: The per-mode quantities every method adds: (quantity, unit, meaning).
MODE_QUANTITIES: tuple[tuple[str, str, str], ...] = (
    ("outcome", "", "identified, misidentified, hidden or unavailable"),
    ("identified", "", "1 if the outcome is identified, else 0"),
    ("misidentified", "", "1 if the outcome is misidentified, else 0"),
    ("detected", "", "1 if a peak was detected above the threshold (right or wrong)"),
    ("frequency", "Hz", "the detected frequency (NaN if none)"),
    ("error", "Hz", "detected minus the bare bridge's frequency"),
    ("coupled_error", "Hz", "detected minus the coupled prediction"),
    ("accepted_low", "Hz", "lower end of the accepted band"),
    ("accepted_high", "Hz", "upper end of the accepted band"),
    ("visibility", "dB", "peak over the noise floor in the search window"),
)


@dataclass(frozen=True)
class Measurement:
    """What one grid point measured, from which each method makes its record.

    Attributes
    ----------
    single : Track
        The vehicle alone (`driveby.io.Track`: sample times (s), body acceleration
        (m/s^2), front contact position (m); a tuple ``t, a, x``).
    pair : (Track, Track)
        Rear and front vehicle of the pair.
    vehicle : Vehicle or None
        The (one) vehicle's model; None where it is not known (a measured record without
        the vehicle's parameters: its contacts are then taken as one point).
    bridge_length : float
        Length of the bridge (m): records are kept where the vehicle is on it.
    tracks : tuple of Track
        The records of ``n`` connected vehicles of the model, rear first, for a method of
        ``vehicles = n`` (`Method`); ``connected(n)`` gives them (the single and pair
        records for 1 and 2).
    """

    single: tuple
    pair: tuple
    vehicle: Any
    bridge_length: float
    tracks: tuple = ()

    @classmethod
    def of(cls, tracks, vehicle, bridge_length: float) -> Measurement:
        """The measurement of one crossing's connected vehicles, rear first (their
        `Track`s, or a `driveby.io.Record`): the single vehicle's where there is one,
        the pair's where there are two."""
        from ..io import Record, Track

        rows = tracks.tracks() if isinstance(tracks, Record) else tuple(Track(*t)
                                                                        for t in tracks)
        return cls(rows[0] if len(rows) == 1 else (), tuple(rows) if len(rows) == 2 else (),
                   vehicle, float(bridge_length), rows)

    def connected(self, n: int) -> tuple:
        """The records of ``n`` connected vehicles, rear first (InputError if not measured)."""
        if len(self.tracks) == n:
            return self.tracks
        if n == 1 and self.single:
            return (self.single,)
        if n == 2 and self.pair:
            return tuple(self.pair)
        raise InputError(f"no record of {n} connected vehicles was measured.")


def _on_bridge(crossing: Measurement, t, a, x):
    from ..model import vehicle_on_bridge

    # the contacts follow one path: the rear one is the vehicle's length behind the front
    length = 0.0 if crossing.vehicle is None else crossing.vehicle.length
    on = vehicle_on_bridge(x, x - length, crossing.bridge_length)
    return t[on], a[on]


def _single(c: Measurement):
    return _on_bridge(c, *c.single)


def _contact(c: Measurement):
    from ._contact_point import contact_point_acceleration

    t, a, x = c.single
    if c.vehicle is None:
        raise InputError("contact-point response: the vehicle's parameters are needed.")
    try:
        ac = contact_point_acceleration(t, a, c.vehicle)
    except InputError as exc:
        raise InputError(f"contact-point response: {exc}") from None
    return _on_bridge(c, t, ac, x)


def _pair(c: Measurement):
    import warnings

    from ._pair import PairWarning, subtract_records

    (tr, ar, xr), (tf, af, xf) = c.pair
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PairWarning)
        try:
            p = subtract_records(tr, xr, ar, tf, xf, af, window=(0.0, c.bridge_length))
        except InputError as exc:
            raise InputError(f"subtraction: {exc}") from None
    return p.time, p.acceleration


@dataclass(frozen=True)
class Method:
    """An identification method, declared once.

    Attributes
    ----------
    name : str
        The prefix of its columns (``single``).
    title : str
        Words for figures and tables (``single vehicle``).
    needs : str
        What it needs, in words (shown by the report).
    coupled : {"single", "pair"}
        What its prediction is called: the vehicle alone ("single") or connected vehicles
        ("pair"); the default of ``vehicles`` (1, 2). The prediction itself is
        `prediction`, of the method's own convoy.
    record : callable
        ``record(crossing) -> (time, acceleration)``: its record from a `Measurement`;
        raises `InputError` with the reason when it cannot be made (the mode outcomes are
        then ``unavailable`` and the reason is the row's ``{name}_status``).
    vehicles : int
        Connected vehicles of the model (``spacing`` apart, rear first) whose records it
        reads (`Measurement.connected`); 0 (default): 1 for "single", 2 for "pair".
    vehicle_model : bool
        Whether it needs the vehicle's parameters (e.g. the contact-point response).
    predict : callable, optional
        ``predict(bridge, vehicles, offsets, n_modes) -> (mean, low, high)``, each
        (n_modes,) Hz: the frequencies it should find, for its convoy (its ``vehicles``
        first vehicles, rear first, and their offsets, m). Default: the coupled
        bridge-vehicles frequencies averaged over the crossing and their lowest and
        highest during it (`coupled_crossing`), what a method that reads the bridge
        through those vehicles finds.
    """

    name: str
    title: str
    needs: str
    coupled: str
    record: Callable[[Measurement], tuple[np.ndarray, np.ndarray]] = field(repr=False)
    vehicles: int = 0
    vehicle_model: bool = False
    predict: Callable[..., Any] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.vehicles == 0:  # not given: as its coupled prediction
            object.__setattr__(self, "vehicles", 1 if self.coupled == "single" else 2)
        if isinstance(self.vehicles, bool) or not isinstance(self.vehicles, int) \
                or not 1 <= self.vehicles <= 3:
            raise InputError(f"method {self.name!r}: vehicles must be 1, 2 or 3 (connected "
                             f"vehicles), got {self.vehicles!r}.")

    def prediction(self, bridge, vehicles, offsets, n_modes: int) -> np.ndarray:
        """(3, n_modes) Hz: the mean, lowest and highest frequency this method should find
        on ``bridge``, from the run's convoy ``vehicles`` and ``offsets`` (m, rear first;
        the method reads its first ``vehicles`` of them)."""
        k = self.vehicles
        vs, xs = tuple(vehicles)[:k], tuple(float(x) for x in offsets)[:k]
        if len(vs) < k or len(xs) < k:
            raise InputError(f"method {self.name!r} reads {k} connected vehicles; the "
                             f"convoy has {min(len(vs), len(xs))}.")
        if self.predict is None:
            return np.asarray(_coupled_band(bridge, vs, xs, int(n_modes)))
        try:
            out = np.asarray(self.predict(bridge, vs, xs, int(n_modes)), dtype=float)
        except InputError:
            raise
        except Exception as exc:  # a plugin's failure is named, not a traceback
            raise InputError(f"method {self.name!r}: its prediction failed: {exc}") from None
        if out.shape != (3, n_modes) or not np.isfinite(out).all():
            raise InputError(f"method {self.name!r}: predict must return finite (mean, low, "
                             f"high) of {n_modes} modes each (Hz), got shape {out.shape}.")
        return out

    def column(self, quantity: str, mode: int | None = None) -> str:
        """The name of a column of this method (``mode`` 1-based; None for ``status``)."""
        return column_name(self.name, quantity, mode)

    def columns(self, n_modes: int) -> list[Column]:
        """Every column this method adds to a row, with units and meaning."""
        out = [Column(self.column("status"), "", "ok, or why the identification could not "
                                                 "be made")]
        for k in range(1, n_modes + 1):
            out += [Column(self.column(q, k), unit, f"{meaning} (mode {k})")
                    for q, unit, meaning in MODE_QUANTITIES]
        return out


@lru_cache(maxsize=256)
def _coupled_band(bridge, vehicles: tuple, offsets: tuple, n: int) -> tuple:
    """The default prediction, computed once per (bridge, convoy, modes): a sweep asks for
    it at every point of one bridge and vehicle."""
    from ._coupled import coupled_crossing

    along = coupled_crossing(bridge, list(vehicles), list(offsets), n)
    return tuple(along.mean), tuple(along.low), tuple(along.high)


_REGISTRY: Registry[Method] = Registry("method")


def register(method: Method) -> Method:
    """Add a method to the ones sweeps run and reports show (a name used once)."""
    if method.coupled not in ("single", "pair"):
        raise InputError(f"method {method.name!r}: coupled must be 'single' or 'pair', got "
                         f"{method.coupled!r}.")
    return _REGISTRY.add(method)


def unregister(name: str) -> None:
    """Remove a registered method (a test's toy method)."""
    _REGISTRY.remove(name)


#: The entry-point group of methods from outside driveby.
ENTRY_POINTS = "driveby.methods"
_PLUGINS_LOADED = [False]


class PluginWarning(UserWarning):
    """A method plugin that could not be loaded (it is left out; the rest work)."""


def _load_plugins() -> None:
    """Register every `Method` of the ``driveby.methods`` entry points, once."""
    if _PLUGINS_LOADED[0]:
        return
    _PLUGINS_LOADED[0] = True
    import warnings
    from importlib.metadata import entry_points

    for ep in entry_points(group=ENTRY_POINTS):
        try:
            method = ep.load()
            if not isinstance(method, Method):
                raise TypeError(f"it is a {type(method).__name__}, not a driveby Method")
            if _REGISTRY.get(method.name) is not method:
                register(method)
        except Exception as exc:  # a broken plugin must not stop driveby: it is named
            warnings.warn(f"method plugin {ep.name!r} ({ep.value}) left out: {exc}",
                          PluginWarning, stacklevel=3)


def methods() -> tuple[Method, ...]:
    """The registered methods, in registration order (the ``driveby.methods`` entry
    points' included)."""
    _load_plugins()
    return _REGISTRY.items()


def method_named(spec: str) -> Method:
    """The method ``spec`` names: a registered name (`methods`), or ``"package.module:NAME"``,
    a `Method` imported (and registered) from there."""
    import importlib

    if not isinstance(spec, str):
        raise InputError(f"a method is a name or \"package.module:NAME\", got {spec!r}.")
    known = {m.name: m for m in methods()}
    if spec in known:
        return known[spec]
    module, sep, attr = spec.partition(":")
    if not sep:
        raise InputError(f"method {spec!r} is not registered; registered: {sorted(known)} "
                         "(or name one as \"package.module:NAME\").")
    try:
        method = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise InputError(f"method {spec!r} cannot be imported: {exc}.") from None
    if not isinstance(method, Method):
        raise InputError(f"method {spec!r} is a {type(method).__name__}, not a driveby Method.")
    if _REGISTRY.get(method.name) is not method:
        register(method)
    return method


register(Method("single", "single vehicle", "one vehicle's body acceleration", "single",
                _single))
register(Method("pair", "subtracted pair", "two identical vehicles' records, synchronised by "
                "position", "pair", _pair))
register(Method("contact", "contact point", "one vehicle's record and its parameters "
                "(mass, stiffness, damping)", "single", _contact, vehicle_model=True))
