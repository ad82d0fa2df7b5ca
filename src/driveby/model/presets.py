"""The library of named models, each with its source: the paper's bridge and vehicles, the
VBI-2D verification case V01, and the trucks (VBI-2D's, and two examples that are not
literature values) — `models` lists them all, `model` builds one by name.

Sources
-------
- The paper: Y.B. Yang, Y.C. Li, K.C. Chang, "Effect of road surface roughness on the
  response of a moving vehicle for identification of bridge frequencies", *Interaction
  and Multiscale Mechanics* 5(4), 347-368 (2012). Section 4: a 30 m simply supported
  bridge (E = 27.5 GPa, I = 0.175 m^4, 1000 kg/m) and test vehicles of 1000 kg with
  k_v = 170 kN/m (Case 1, f_v = 2.07 Hz) and 3947 kN/m (Case 2, f_v = 10 Hz); Example 3
  pairs the Case 1 vehicle with one of 100 kg and 17 kN/m.
- VBI-2D, D. Cantero's road vehicle-bridge interaction simulation tool and verification
  framework for Matlab (NTNU; github.com/DanielCanteroNTNU/VBI-2D), verification case V01:
  a 25 m beam (E = 35 GPa, I = 1.3901 m^4, 18358 kg/m) crossed by a sprung mass of
  5750 kg on 1.595 MN/m at 25 m/s.

The cross-section area only enters the axial DOFs, which do not couple with the flexural
response of a straight beam (docs/conventions.md); 2 m^2 (paper) and 1 m^2 (V01) are
nominal.

Examples
--------
>>> from driveby import presets
>>> round(float(presets.paper_bridge().frequencies(1)[0]), 3)
3.829
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from ..validation import InputError
from ._bridge import DEFAULT_ELEMENTS, Bridge
from ._vehicles import SprungMass

__all__ = ["CASE1_VEHICLE", "CASE2_VEHICLE", "EXAMPLE3_LIGHT_VEHICLE", "PAPER_BRIDGE",
           "PAPER_SPEED", "V01_BRIDGE", "V01_SPEED", "V01_VEHICLE", "NamedModel",
           "case1_vehicle", "case2_vehicle", "model", "models", "paper_bridge", "v01_bridge",
           "v01_vehicle"]

#: The paper's bridge (Section 4): simply supported, SI units.
PAPER_BRIDGE = MappingProxyType(dict(length=30.0, E=27.5e9, I=0.175, mass_per_length=1000.0,
                                     area=2.0))
#: Case 1 vehicle (f_v = 2.07 Hz < f_b,1), undamped sprung mass.
CASE1_VEHICLE = MappingProxyType(dict(mass=1000.0, stiffness=170e3))
#: Case 2 vehicle (f_v = 10 Hz > f_b,1).
CASE2_VEHICLE = MappingProxyType(dict(mass=1000.0, stiffness=3.947e6))
#: Example 3's light vehicle (f_v = 2.08 Hz, a tenth of the Case 1 mass).
EXAMPLE3_LIGHT_VEHICLE = MappingProxyType(dict(mass=100.0, stiffness=17e3))
#: The paper's vehicle speed (m/s).
PAPER_SPEED = 2.0

#: VBI-2D verification case V01: the beam.
V01_BRIDGE = MappingProxyType(dict(length=25.0, E=3.5e10, I=1.3901, mass_per_length=18358.0,
                                   area=1.0))
#: VBI-2D V01: the sprung mass (undamped; the ramp variant adds c = 4e5 N s/m).
V01_VEHICLE = MappingProxyType(dict(mass=5750.0, stiffness=1.595e6))
#: VBI-2D V01: the speed (m/s).
V01_SPEED = 25.0


def _simple_span(params: Mapping[str, float], n_elements: int,
                 damping_ratio: float | tuple[float, float],
                 damping_modes: tuple[int, int]) -> Bridge:
    """A simply supported span of ``params`` (length, E, I, mass_per_length, area)."""
    return Bridge.simply_supported(params["length"], params["E"], params["I"],
                                   params["mass_per_length"], params["area"], n_elements,
                                   damping_ratio=damping_ratio, damping_modes=damping_modes)


def paper_bridge(n_elements: int = DEFAULT_ELEMENTS, *,
                 damping_ratio: float | tuple[float, float] = 0.0,
                 damping_modes: tuple[int, int] = (1, 2)) -> Bridge:
    """The paper's 30 m bridge with ``n_elements`` elements.

    ``damping_ratio`` and ``damping_modes`` are those of
    [Bridge.simply_supported][driveby.Bridge.simply_supported] (Rayleigh damping; the
    paper's bridge is undamped)."""
    return _simple_span(PAPER_BRIDGE, n_elements, damping_ratio, damping_modes)


def case1_vehicle(damping: float = 0.0) -> SprungMass:
    """The Case 1 vehicle (1000 kg, 170 kN/m); ``damping`` in N s/m."""
    return SprungMass(damping=damping, **CASE1_VEHICLE)


def case2_vehicle(damping: float = 0.0) -> SprungMass:
    """The Case 2 vehicle (1000 kg, 3947 kN/m); ``damping`` in N s/m."""
    return SprungMass(damping=damping, **CASE2_VEHICLE)


def v01_bridge(n_elements: int = 60, *,
               damping_ratio: float | tuple[float, float] = 0.0,
               damping_modes: tuple[int, int] = (1, 2)) -> Bridge:
    """VBI-2D's V01 beam with ``n_elements`` elements (60 in VBI-2D's own FE model);
    ``damping_ratio`` and ``damping_modes`` as in
    [Bridge.simply_supported][driveby.Bridge.simply_supported] (V01 is undamped)."""
    return _simple_span(V01_BRIDGE, n_elements, damping_ratio, damping_modes)


def v01_vehicle(damping: float = 0.0) -> SprungMass:
    """VBI-2D's V01 sprung mass; ``damping`` in N s/m."""
    return SprungMass(damping=damping, **V01_VEHICLE)


_PAPER = ("Y.B. Yang, Y.C. Li, K.C. Chang, Interaction and Multiscale Mechanics 5(4), 347-368 "
          "(2012)")
_V01 = "VBI-2D (D. Cantero, NTNU), verification case V01"


@dataclass(frozen=True)
class NamedModel:
    """A model of the library: its name, kind ("bridge", "vehicle", "truck"), where its
    parameters come from, and how to build it (``make()``, default mesh)."""

    name: str
    kind: str
    source: str
    make: Callable[[], Any]


def models() -> dict[str, NamedModel]:
    """Every named model, by name, with its source."""
    from ._trucks import PRESET_SOURCES, Truck

    out = [NamedModel("paper-bridge", "bridge", f"{_PAPER}, Section 4", paper_bridge),
           NamedModel("paper-case1-vehicle", "vehicle", f"{_PAPER}, Case 1 (f_v = 2.07 Hz)",
                      case1_vehicle),
           NamedModel("paper-case2-vehicle", "vehicle", f"{_PAPER}, Case 2 (f_v = 10 Hz)",
                      case2_vehicle),
           NamedModel("paper-example3-light-vehicle", "vehicle",
                      f"{_PAPER}, Example 3 (100 kg, 17 kN/m)",
                      lambda: SprungMass(**EXAMPLE3_LIGHT_VEHICLE)),
           NamedModel("vbi2d-V01-bridge", "bridge", f"{_V01}: the 25 m beam", v01_bridge),
           NamedModel("vbi2d-V01-vehicle", "vehicle", f"{_V01}: the sprung mass", v01_vehicle)]
    out += [NamedModel(name, "truck", PRESET_SOURCES[name], functools.partial(Truck.preset, name))
            for name in Truck.presets()]
    return {m.name: m for m in out}


def model(name: str) -> Any:
    """Build the named model (`models` lists them)."""
    lib = models()
    if name not in lib:
        raise InputError(f"`name` must be one of {', '.join(map(repr, sorted(lib)))}; got "
                         f"{name!r}.")
    return lib[name].make()

