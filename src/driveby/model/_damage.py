"""Damage of a bridge: flexural stiffness lost over zones of the deck, support changes.

A zone is a `StiffnessLoss` (location, length, severity): EI is multiplied by
1 - severity over [location - length / 2, location + length / 2] (m). An element partly
inside a zone has its EI scaled by 1 - severity x (the fraction of its length inside), so
that its strain energy is right to first order in the overlap (a finer mesh resolves the
zone's ends exactly). Zones that overlap compound: (1 - s1)(1 - s2).

The first-order frequency change of a local loss (Rayleigh's quotient perturbed):

    delta(omega_n^2) / omega_n^2 = -severity * int_zone EI phi_n''^2 dx / int_0^L EI phi_n''^2 dx,

so delta f / f ~ -severity / 2 * (the zone's share of the mode's strain energy). It holds
to ~10 % of the shift up to severity 0.1 (measured: a 3 m zone at the paper's midspan);
beyond, the softened zone draws the curvature in. Holding the moments instead (the
complementary energy: on a determinate span the moments are the equilibrium's) gives

    f' / f ~ (1 + share * severity / (1 - severity))^(-1/2),

within 0.5 % of the FE shift to severity 0.4 there (`first_order_shift`). A uniform loss
alpha gives f -> f sqrt(1 - alpha) exactly.

A support change (a stiffened, seized or settled bearing) is a rotational spring at the
support (`Bridge.support_springs`, N m/rad): a simple span's first mode rises towards the
pinned-clamped one (f ratio 1.5622 for an infinitely stiff spring at one end: (3.9266 / pi)^2,
3.9266 the first root of tan(bL) = tanh(bL)).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..validation import InputError, positive, positive_int, real

__all__ = ["StiffnessLoss", "damaged", "first_order_shift", "strain_energy_share"]


@dataclass(frozen=True)
class StiffnessLoss:
    """Flexural stiffness lost over a zone of the deck.

    Parameters
    ----------
    location : float
        x of the zone's centre (m).
    length : float
        Length of the zone (m).
    severity : float
        Fraction of EI lost, in (0, 1).
    """

    location: float
    length: float
    severity: float

    def __post_init__(self) -> None:
        real("location", self.location)
        positive("length", self.length)
        s = real("severity", self.severity)
        if not 0.0 < s < 1.0:
            raise InputError(f"`severity` must lie in (0, 1) (the fraction of EI lost), got "
                             f"{self.severity!r}.")

    @property
    def zone(self) -> tuple[float, float]:
        """(start, end) of the zone (m)."""
        return (self.location - 0.5 * self.length, self.location + 0.5 * self.length)


def damaged(bridge, zones: StiffnessLoss | Sequence[StiffnessLoss] = (), *,
            support_springs: Sequence[float] | None = None):
    """A copy of ``bridge`` with the stiffness losses of ``zones`` and, if given, the
    rotational ``support_springs`` (N m/rad, one per support; module docstring).

    Raises
    ------
    InputError
        A zone that reaches outside the bridge, springs that do not match the supports.
    """
    zones = [zones] if isinstance(zones, StiffnessLoss) else list(zones)
    x = bridge.node_positions
    length = bridge.length
    factor = np.ones(bridge.n_elements)
    for z in zones:
        if not isinstance(z, StiffnessLoss):
            raise InputError(f"`zones` must be StiffnessLoss objects, got {type(z).__name__}.")
        lo, hi = z.zone
        if lo < -1e-9 * length or hi > length * (1 + 1e-9):
            raise InputError(f"the zone {lo:.4g} to {hi:.4g} m (location {z.location:g} m, "
                             f"length {z.length:g} m) reaches outside the {length:g} m bridge.")
        inside = np.clip(np.minimum(x[1:], hi) - np.maximum(x[:-1], lo), 0.0, None)
        factor *= 1.0 - z.severity * inside / np.diff(x)
    return bridge.with_rigidity(bridge.flexural_rigidity * factor,
                                support_springs=support_springs)


def strain_energy_share(bridge, zone: tuple[float, float], n_modes: int = 3) -> np.ndarray:
    """Each mode's share of its strain energy inside ``zone`` (m), from the FE mode shapes
    and element stiffness matrices (elements partly inside counted by their fraction):
    the first-order frequency change of a loss `severity` there is
    -severity / 2 x this share (module docstring)."""
    from scipy.linalg import eigh

    n = positive_int("n_modes", n_modes)
    kk, mm, _ = bridge.matrices("flexural")
    _, vec = eigh(kk, mm, subset_by_index=[0, n - 1])
    ke, _, _ = bridge.element_matrices()
    dofs = bridge.element_dofs  # (n_el, 4) into the flexural DOFs, -1 where restrained
    x = bridge.node_positions
    inside = np.clip(np.minimum(x[1:], zone[1]) - np.maximum(x[:-1], zone[0]), 0.0, None)
    frac = inside / np.diff(x)
    out = []
    for phi in vec.T:
        local = np.where(dofs >= 0, phi[np.maximum(dofs, 0)], 0.0)  # (n_el, 4)
        energy = np.einsum("ei,eij,ej->e", local, ke, local)
        out.append(float(energy @ frac / energy.sum()))
    return np.array(out)


def first_order_shift(share, severity: float, *, form: str = "stiffness"):
    """The relative frequency change f'/f - 1 of a loss ``severity`` over a zone holding
    ``share`` of the mode's strain energy (module docstring): ``"stiffness"`` the first
    order -severity share / 2, ``"flexibility"`` (1 + share s / (1 - s))^(-1/2) - 1."""
    s = real("severity", severity)
    if not 0.0 < s < 1.0:
        raise InputError(f"`severity` must lie in (0, 1), got {severity!r}.")
    share = np.asarray(share, dtype=float)
    if form == "stiffness":
        return -0.5 * s * share
    if form == "flexibility":
        return (1.0 + share * s / (1.0 - s)) ** -0.5 - 1.0
    raise InputError(f"`form` must be 'stiffness' or 'flexibility', got {form!r}.")
