"""driveby: drive-by bridge monitoring.

Simulate vehicles crossing a bridge over a rough road (vehicle-bridge interaction by
finite elements and Newmark-beta) and study which bridge frequencies show in the
vehicle's response.

The package in layers, each importing only those before it:

- `driveby.model`: the bridge, road, vehicles and trucks, motion, sensor, run options and
  the library of named models (`presets`);
- `driveby.io`: atomic files, CSV/TOML, acceleration records;
- `driveby.analysis`: spectra, identification and its declared methods, the pair residual,
  the contact-point response, coupled frequencies, closed forms, internal forces;
- `driveby.solver`: assembly, the compiled step loops, results;
- `driveby.campaign`: many passes over one bridge, damage and its detection;
- `driveby.app`: the command line, output directories, scenario and sweep files, reports.

This namespace holds what a user of the library needs; the rest is in the packages.

Units and signs, once for the whole package: SI units (m, s, kg, N, Pa, Hz for
frequencies, rad/s for circular frequencies, rad/m for wavenumbers). x runs along the
bridge from its left support (x = 0) in the direction of travel. Vertical displacements,
velocities, accelerations and forces are positive upward; vehicle DOFs are measured from
their static equilibrium on a flat road; a contact force is the force on the surface
beneath the contact (a weight is negative). Rotations are counter-clockwise positive
(dw/dx for the bridge, nose-up for a vehicle's pitch).
"""

from . import analysis, campaign, io, model, solver
from .analysis import (
    Identification,
    PairWarning,
    amplitude_spectrum,
    closed_form,
    contact_point_acceleration,
    coupled_frequencies,
    damping_ratios,
    expected_frequencies,
    expected_identified_frequencies,
    identify,
    identify_batch,
    mode_shapes,
    recommend_spacings,
    spacing_factor,
    subtract_axles,
    subtract_pair,
    subtract_records,
)
from .model import (
    ISO_CLASSES,
    Bridge,
    ConstantAcceleration,
    ConstantSpeed,
    HalfCar,
    Newmark,
    QuarterCar,
    RoadProfile,
    RunOptions,
    Sensor,
    SpeedHistory,
    SprungMass,
    Truck,
    Vehicle,
    presets,
)
from .solver import (
    BatchResult,
    SimulationResult,
    separate_sources,
    simulate,
    simulate_batch,
    time_step_rule,
)
from .validation import DrivebyError, InputError, MeshWarning, TimeStepWarning
from .version import __version__

__all__ = [
    "ISO_CLASSES",
    "BatchResult",
    "Bridge",
    "ConstantAcceleration",
    "ConstantSpeed",
    "DrivebyError",
    "HalfCar",
    "Identification",
    "InputError",
    "MeshWarning",
    "Newmark",
    "PairWarning",
    "QuarterCar",
    "RoadProfile",
    "RunOptions",
    "Sensor",
    "SimulationResult",
    "SpeedHistory",
    "SprungMass",
    "TimeStepWarning",
    "Truck",
    "Vehicle",
    "__version__",
    "amplitude_spectrum",
    "analysis",
    "campaign",
    "closed_form",
    "contact_point_acceleration",
    "coupled_frequencies",
    "damping_ratios",
    "expected_frequencies",
    "expected_identified_frequencies",
    "identify",
    "identify_batch",
    "io",
    "mode_shapes",
    "model",
    "presets",
    "recommend_spacings",
    "separate_sources",
    "simulate",
    "simulate_batch",
    "solver",
    "spacing_factor",
    "subtract_axles",
    "subtract_pair",
    "subtract_records",
    "time_step_rule",
]
