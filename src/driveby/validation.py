"""Input validation at the public boundary.

Every check raises [InputError][driveby.InputError] (a `ValueError`) whose message names the
parameter, the value it received and what is accepted.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from typing import Any

import numpy as np

__all__ = [
    "UNIFORM_JITTER", "DrivebyError", "InputError", "MeshWarning", "TimeStepWarning", "as_generator",
    "choice", "finite_array", "non_negative", "per_element", "positive", "positive_int", "real",
    "steps_uniform", "uniform_step",
]


class DrivebyError(Exception):
    """Base class of driveby's own exceptions."""


class InputError(DrivebyError, ValueError):
    """A parameter has a value that driveby does not accept."""


class TimeStepWarning(UserWarning):
    """The time step is coarser than driveby's accuracy rule asks for."""


class MeshWarning(UserWarning):
    """A mesh so fine that round-off, not discretisation, limits the bridge's accuracy."""


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_real_number(value: Any) -> bool:
    """int, float or a numpy real scalar (or 0-d array); never a bool or a string."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def real(name: str, value: Any) -> float:
    """Return ``value`` as a finite float or raise naming ``name``.

    Real numbers only: int, float and numpy real scalars; strings ("5") and booleans are
    refused rather than converted.
    """
    if not _is_real_number(value):
        raise InputError(f"`{name}` must be a real number, got {_show(value)}.")
    out = float(value)
    if not math.isfinite(out):
        raise InputError(f"`{name}` must be finite, got {out}.")
    return out


def positive(name: str, value: Any) -> float:
    """A finite number > 0."""
    out = real(name, value)
    if out <= 0.0:
        raise InputError(f"`{name}` must be > 0, got {out}.")
    return out


def non_negative(name: str, value: Any) -> float:
    """A finite number >= 0."""
    out = real(name, value)
    if out < 0.0:
        raise InputError(f"`{name}` must be >= 0, got {out}.")
    return out


def positive_int(name: str, value: Any) -> int:
    """An integer >= 1 (bools are refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(f"`{name}` must be an integer >= 1, got {_show(value)}.")
    if value < 1:
        raise InputError(f"`{name}` must be an integer >= 1, got {value}.")
    return int(value)


def choice(name: str, value: Any, options: Iterable[str]) -> Any:
    """One of a fixed set of strings."""
    opts = tuple(options)
    if value not in opts:
        raise InputError(f"`{name}` must be one of {', '.join(map(repr, opts))}; got {_show(value)}.")
    return value


def finite_array(name: str, value: Any, *, ndim: int | None = None) -> np.ndarray:
    """A float array with no NaN or inf."""
    try:
        raw = np.asarray(value)
        if raw.dtype.kind not in "iuf" and not (raw.dtype.kind == "O" and all(
                _is_real_number(v) for v in raw.ravel())):
            raise TypeError
        arr = raw.astype(float)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be an array of real numbers, got {_show(value)}.") from None
    if ndim is not None and arr.ndim != ndim:
        raise InputError(f"`{name}` must be {ndim}-dimensional, got shape {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.isfinite(arr.ravel()))[0])
        raise InputError(f"`{name}` must be finite; element {bad} is {arr.ravel()[bad]}.")
    return arr


def per_element(name: str, value: Any, n: int, *, strictly_positive: bool = True) -> np.ndarray:
    """A scalar broadcast to ``n`` values, or an array of exactly ``n`` values."""
    arr = finite_array(name, value)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    elif arr.shape != (n,):
        raise InputError(f"`{name}` must be a number or an array of {n} values, got shape {arr.shape}.")
    if strictly_positive and np.any(arr <= 0.0):
        bad = int(np.flatnonzero(arr <= 0.0)[0])
        raise InputError(f"`{name}` must be > 0; element {bad} is {arr[bad]}.")
    return arr


def as_generator(seed: Any) -> np.random.Generator:
    """A numpy Generator from ``seed`` (an int >= 0, a Generator, or None for fresh entropy)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
        raise InputError(f"`seed` must be an int, a numpy.random.Generator or None, got {seed!r}.")
    if seed is not None and seed < 0:
        raise InputError(f"`seed` must be >= 0, got {seed}.")
    return np.random.default_rng(seed)


#: Spread of the steps of a uniform time base accepted, relative to the step: the jitter of
#: text-formatted stamps.
UNIFORM_JITTER = 1e-3


def steps_uniform(dt: np.ndarray) -> bool:
    """True if the (positive) time steps ``dt`` (s) are uniform up to `UNIFORM_JITTER`:
    their spread at most the jitter times their median (the median lies between the least
    and the largest step: it is computed only where they do not decide)."""
    lo, hi = float(np.min(dt)), float(np.max(dt))
    spread = hi - lo
    if spread <= UNIFORM_JITTER * lo:
        return True
    if spread > UNIFORM_JITTER * hi:
        return False
    return bool(spread <= UNIFORM_JITTER * np.median(dt))


def uniform_step(t: np.ndarray, name: str = "time") -> float:
    """The step (s) of the strictly increasing, uniform time base ``t``: the one check of a
    uniformly sampled record (spectra, sensor, contact point, identification)."""
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise InputError(f"`{name}` must increase strictly.")
    if not steps_uniform(dt):
        raise InputError(f"`{name}` must be uniformly sampled (spread of the step "
                         f"{np.ptp(dt):.3g} s).")
    return float(dt.mean())
