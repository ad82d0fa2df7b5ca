"""Speed of a vehicle convoy: constant, constant acceleration, or a prescribed history.

All vehicles of a convoy share one speed history v(t) (m/s, > 0, in +x). The distance
travelled since t = 0 is s(t) = integral of v from 0 to t (m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..validation import InputError, finite_array, positive, real

__all__ = ["ConstantAcceleration", "ConstantSpeed", "SpeedHistory", "SpeedProfile", "as_speed_profile"]


class SpeedProfile:
    """Interface: speed(t), acceleration(t), distance(t) and its inverse."""

    def speed(self, t) -> np.ndarray:
        """v(t) (m/s) at times t (s)."""
        raise NotImplementedError

    def acceleration(self, t) -> np.ndarray:
        """dv/dt (m/s^2) at times t (s)."""
        raise NotImplementedError

    def distance(self, t) -> np.ndarray:
        """Distance travelled since t = 0 (m) at times t (s)."""
        raise NotImplementedError

    def time_to_travel(self, distance: float) -> float:
        """Time (s) at which ``distance`` (m) has been travelled."""
        raise NotImplementedError

    def max_speed(self, t_end: float) -> float:
        """Highest speed (m/s) on [0, t_end]."""
        raise NotImplementedError


@dataclass(frozen=True)
class ConstantSpeed(SpeedProfile):
    """v(t) = ``value`` (m/s)."""

    value: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "value", positive("speed", self.value))

    def speed(self, t):
        """v(t) (m/s) at times t (s)."""
        return np.full(np.shape(t), self.value)

    def acceleration(self, t):
        """dv/dt (m/s^2) at times t (s)."""
        return np.zeros(np.shape(t))

    def distance(self, t):
        """Distance travelled since t = 0 (m) at times t (s)."""
        return self.value * np.asarray(t, dtype=float)

    def time_to_travel(self, distance: float) -> float:
        return float(distance) / self.value

    def max_speed(self, t_end: float) -> float:
        return self.value


@dataclass(frozen=True)
class ConstantAcceleration(SpeedProfile):
    """v(t) = ``initial_speed`` + ``acceleration`` t (m/s, m/s^2); must stay > 0."""

    initial_speed: float
    rate: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "initial_speed", positive("initial_speed", self.initial_speed))
        object.__setattr__(self, "rate", real("rate", self.rate))

    def speed(self, t):
        """v(t) (m/s) at times t (s)."""
        return self.initial_speed + self.rate * np.asarray(t, dtype=float)

    def acceleration(self, t):
        """dv/dt (m/s^2) at times t (s)."""
        return np.full(np.shape(t), self.rate)

    def distance(self, t):
        """Distance travelled since t = 0 (m) at times t (s)."""
        t = np.asarray(t, dtype=float)
        return self.initial_speed * t + 0.5 * self.rate * t * t

    def time_to_travel(self, distance: float) -> float:
        v0, a = self.initial_speed, self.rate
        if a == 0.0:
            return distance / v0
        disc = v0 * v0 + 2 * a * distance
        if disc <= 0.0:
            raise InputError(
                f"`speed`: decelerating at {a} m/s^2 from {v0} m/s the convoy stops after "
                f"{-v0 * v0 / (2 * a):.3g} m, before covering {distance:.3g} m."
            )
        return float((np.sqrt(disc) - v0) / a)

    def max_speed(self, t_end: float) -> float:
        return float(max(self.initial_speed, self.initial_speed + self.rate * t_end))


@dataclass(frozen=True, eq=False)
class SpeedHistory(SpeedProfile):
    """Speed samples v(t_i) (m/s, > 0), linearly interpolated; t_0 must be 0.

    Beyond the last sample the speed is held constant.
    """

    time: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        t = finite_array("time", self.time, ndim=1)
        v = finite_array("values", self.values, ndim=1)
        if t.size != v.size or t.size < 2:
            raise InputError(f"`time` and `values` must have one length >= 2, got {t.size}, {v.size}.")
        if t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise InputError("`time` must start at 0 and increase strictly.")
        if np.any(v <= 0):
            raise InputError(f"`values` (speed) must be > 0, got min {v.min()}.")
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "values", v)
        dist = np.concatenate([[0.0], np.cumsum(np.diff(t) * (v[1:] + v[:-1]) / 2)])
        object.__setattr__(self, "_dist", dist)

    def speed(self, t):
        """v(t) (m/s) at times t (s)."""
        return np.interp(t, self.time, self.values)

    def acceleration(self, t):
        """dv/dt (m/s^2) at times t (s)."""
        slope = np.diff(self.values) / np.diff(self.time)
        i = np.searchsorted(self.time, t, side="right") - 1
        inside = (i >= 0) & (i < slope.size)
        return np.where(inside, slope[np.clip(i, 0, slope.size - 1)], 0.0)

    def distance(self, t):
        """Distance travelled since t = 0 (m) at times t (s)."""
        t = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(self.time, t, side="right") - 1, 0, self.time.size - 1)
        t0 = self.time[i]
        v0 = self.values[i]
        slope = np.append(np.diff(self.values) / np.diff(self.time), 0.0)[i]
        dt = t - t0
        return self._dist[i] + v0 * dt + 0.5 * slope * dt * dt  # type: ignore[attr-defined]

    def time_to_travel(self, distance: float) -> float:
        from scipy.optimize import brentq

        t_hi = 1.0
        while self.distance(t_hi) < distance:
            t_hi *= 2.0
        return float(brentq(lambda t: float(self.distance(t)) - distance, 0.0, t_hi, xtol=1e-12))

    def max_speed(self, t_end: float) -> float:
        inside = self.values[self.time <= t_end]
        return float(max(np.max(inside), float(self.speed(t_end))))


def as_speed_profile(speed) -> SpeedProfile:
    """A float (m/s) becomes [ConstantSpeed][driveby.ConstantSpeed]; a profile passes through."""
    if isinstance(speed, SpeedProfile):
        return speed
    return ConstantSpeed(speed)
