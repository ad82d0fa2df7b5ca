"""Estimators of the bridge's modal state, each declared once (mode shapes, damping).

An estimator is made on the record of an identification method (`driveby.analysis.methods`:
"contact", "single", "pair"), or of a declared sensor array (`sensor_arrays`:
``"sensors"``, the pair's two contact-point records at one instant, each at its own
position, or ``"residuals"``, three connected vehicles at the pair's spacing, their
consecutive residuals at one instant: a third run per point, made only when an estimator
asks for it), and adds per-mode quantities to a sweep's rows: names, units, meaning.
Sweeps run the ones their ``[identification] estimators`` list names; the report shows what
they add. A new estimator is one `Estimator` and one `register_estimator` call.

The quantities are judged against the model the record came from: a shape by its modal
assurance criterion (MAC) against the FE eigenvector of the point's bridge, a damping ratio
against the coupled system's (`coupled_damping`, averaged over the crossing), the
prediction a drive-by estimate measures.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._registry import Registry, column_name

__all__ = ["EstimateInput", "Estimator", "estimators", "register_estimator", "unregister_estimator"]


@dataclass(frozen=True)
class EstimateInput:
    """What an estimator is given: a method's record on the bridge (time (s), acceleration
    (m/s^2), the first sample at the vehicle's entry), the speed (m/s), the point's bridge
    and vehicle, and how many modes; for ``"sensors"`` the acceleration is (n_sensors, nt)
    and ``positions`` (n_sensors, nt) their x (m)."""

    time: np.ndarray
    acceleration: np.ndarray
    speed: float
    bridge: Any
    vehicle: Any
    n_modes: int
    positions: np.ndarray | None = None


@dataclass(frozen=True)
class Estimator:
    """A declared estimator of the modal state.

    Attributes
    ----------
    name : str
        Identifier; its columns are ``{name}_{quantity}_{mode}`` and ``{name}_status``.
    title : str
        Words for tables and figures.
    record : str
        The identification method whose record it uses (``"contact"``, ...).
    quantities : tuple of (quantity, unit, meaning)
        What it adds per mode.
    estimate : callable
        ``estimate(EstimateInput) -> {quantity: (n_modes,) values}``; raises `InputError` with
        the reason when it cannot be made (the row's ``{name}_status``).
    """

    name: str
    title: str
    record: str
    quantities: tuple[tuple[str, str, str], ...]
    estimate: Callable[[EstimateInput], dict[str, np.ndarray]] = field(repr=False)

    def column(self, quantity: str, mode: int | None = None) -> str:
        """The name of one of its columns (``mode`` 1-based; None for ``status``)."""
        return column_name(self.name, quantity, mode)

    def columns(self, n_modes: int) -> list[tuple[str, str, str]]:
        """Every column it adds: (name, unit, meaning)."""
        out = [(self.column("status"), "", "ok, or why the estimate could not be made")]
        for k in range(1, n_modes + 1):
            out += [(self.column(q, k), unit, f"{meaning} (mode {k})")
                    for q, unit, meaning in self.quantities]
        return out


_REGISTRY: Registry[Estimator] = Registry("estimator")


def register_estimator(estimator: Estimator) -> Estimator:
    """Add an estimator to the ones sweeps may run (a name used once)."""
    return _REGISTRY.add(estimator)


def unregister_estimator(name: str) -> None:
    """Remove a registered estimator (a test's toy one)."""
    _REGISTRY.remove(name)


def estimators() -> tuple[Estimator, ...]:
    """The registered estimators, in registration order."""
    return _REGISTRY.items()


def _fe_shapes(bridge, n: int, x: np.ndarray) -> np.ndarray:
    modal = bridge.modal_analysis(n)
    return np.array([np.interp(x, modal.node_positions, s) for s in modal.vertical_shapes])


def _shape(rec: EstimateInput, method: str = "demodulation") -> dict[str, np.ndarray]:
    """MAC and quality of the shapes, as ``identify --shapes --damping`` finds them: the
    damping of the same record estimated first and its decay modelled (one record), or
    the short-time FDD (several sensors)."""
    from ._modal_state import damping_ratios, mac, mode_shapes

    fb = rec.bridge.frequencies(rec.n_modes)
    args = (rec.time, rec.acceleration, rec.speed, rec.bridge.length, fb)
    if method == "stfdd":
        ms = mode_shapes(*args, positions=rec.positions, method="stfdd")
    else:
        ms = mode_shapes(*args, damping=damping_ratios(*args))
    fe = _fe_shapes(rec.bridge, rec.n_modes, ms.x)
    return {"mac": np.array([mac(ms.shapes[k], fe[k]) for k in range(rec.n_modes)]),
            "quality": ms.quality}


@functools.lru_cache(maxsize=64)
def _coupled_damping_mean(bridge, vehicle, n: int) -> tuple[float, ...]:
    from ._coupled import coupled_damping

    xs = np.linspace(0.1, 0.9, 9) * bridge.length
    return tuple(np.mean([coupled_damping(bridge, vehicle, [x], n)[0] for x in xs], axis=0))


def _damping(rec: EstimateInput) -> dict[str, np.ndarray]:
    from ._modal_state import damping_ratios

    fb = rec.bridge.frequencies(rec.n_modes)
    d = damping_ratios(rec.time, rec.acceleration, rec.speed, rec.bridge.length, fb)
    coupled = np.asarray(_coupled_damping_mean(rec.bridge, rec.vehicle, rec.n_modes))
    return {"ratio": d.ratio, "error": d.ratio - coupled, "coupled": coupled}


_SHAPE_QUANTITIES = (("mac", "", "modal assurance criterion against the FE mode shape"),
                     ("quality", "", "how much the carrier is one standing shape (0 to 1)"))
register_estimator(Estimator("shape", "mode shape (contact point)", "contact",
                             _SHAPE_QUANTITIES, _shape))
register_estimator(Estimator("shape_single", "mode shape (body)", "single",
                             _SHAPE_QUANTITIES, _shape))
register_estimator(Estimator("shape_pair", "mode shape (pair residual)", "pair",
                             _SHAPE_QUANTITIES, _shape))
register_estimator(Estimator(
    "shape_sensors", "mode shape (two vehicles as sensors, STFDD)", "sensors",
    _SHAPE_QUANTITIES, functools.partial(_shape, method="stfdd")))
register_estimator(Estimator(
    "shape_residuals", "mode shape (three vehicles' residuals, STFDD)", "residuals",
    _SHAPE_QUANTITIES, functools.partial(_shape, method="stfdd")))
register_estimator(Estimator(
    "damping", "damping (contact point)", "contact",
    (("ratio", "", "damping ratio of the mode, coupled with the vehicle (NaN: none)"),
     ("error", "", "estimate minus the coupled system's damping ratio"),
     ("coupled", "", "the coupled system's damping ratio, averaged over the crossing")),
    _damping))
