"""Newmark-beta time integration: the scheme's constants and its accuracy.

The paper integrates Eq. (6) with Newmark's constant average acceleration method,
beta = 1/4, gamma = 1/2 (unconditionally stable, no numerical damping, second order).
For an undamped oscillator of circular frequency omega it elongates the period:
T_num / T = (omega dt / 2) / arctan(omega dt / 2), about 1 + (omega dt)^2 / 12.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..validation import InputError, positive

__all__ = ["AVERAGE_ACCELERATION", "Newmark", "max_omega_dt", "period_error"]


@dataclass(frozen=True)
class Newmark:
    """Newmark-beta parameters.

    Attributes
    ----------
    beta, gamma : float
        The scheme's parameters.
    """

    beta: float = 0.25
    gamma: float = 0.5

    def __post_init__(self) -> None:
        b, g = positive("beta", self.beta), positive("gamma", self.gamma)
        if g < 0.5 or b < 0.25 * (g + 0.5) ** 2 - 1e-12:
            raise InputError(
                f"`beta`={b}, `gamma`={g} is not unconditionally stable; "
                "need gamma >= 1/2 and beta >= (gamma + 1/2)^2 / 4."
            )

    def constants(self, dt: float) -> np.ndarray:
        """a0..a7 of the total-displacement form (Bathe's notation).

        K_eff = K + a0 M + a1 C; the right-hand side adds
        M (a0 u + a2 u' + a3 u'') + C (a1 u + a4 u' + a5 u''); then
        u''_{n+1} = a0 (u_{n+1} - u_n) - a2 u'_n - a3 u''_n and
        u'_{n+1} = u'_n + a6 u''_n + a7 u''_{n+1}.
        """
        b, g = self.beta, self.gamma
        return np.array([
            1 / (b * dt * dt), g / (b * dt), 1 / (b * dt), 1 / (2 * b) - 1,
            g / b - 1, dt / 2 * (g / b - 2), dt * (1 - g), g * dt,
        ])


#: The paper's scheme: constant average acceleration.
AVERAGE_ACCELERATION = Newmark(0.25, 0.5)


def period_error(omega_dt):
    """Relative period elongation of the average-acceleration scheme at omega*dt."""
    h = 0.5 * np.asarray(omega_dt, dtype=float)
    return h / np.arctan(h) - 1.0


def max_omega_dt(tolerance: float) -> float:
    """Largest omega*dt whose period error (average acceleration) is <= ``tolerance``."""
    return _max_omega_dt(positive("tolerance", tolerance))


@functools.lru_cache(maxsize=16)
def _max_omega_dt(tol: float) -> float:
    """`max_omega_dt` solved once per tolerance (every run's time-step rule asks)."""
    from scipy.optimize import brentq

    return float(brentq(lambda x: period_error(x) - tol, 1e-8, 1e3))
