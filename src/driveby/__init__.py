"""driveby: drive-by bridge monitoring.

Simulate vehicles crossing a bridge over a rough road (vehicle-bridge interaction by
finite elements and Newmark-beta) and study which bridge frequencies show in the
vehicle's response.

Units and signs, once for the whole package: SI units (m, s, kg, N, Pa, Hz for
frequencies, rad/s for circular frequencies, rad/m for wavenumbers). x runs along the
bridge from its left support (x = 0) in the direction of travel. Vertical displacements,
velocities, accelerations and forces are positive upward; vehicle DOFs are measured from
their static equilibrium on a flat road; a contact force is the force on the surface
beneath the contact (a weight is negative). Rotations are counter-clockwise positive
(dw/dx for the bridge, nose-up for a vehicle's pitch).
"""

from . import closed_form
from .bridge import Bridge, ModalResult
from .contact_point import contact_point_acceleration
from .coupled import coupled_frequencies, coupled_frequency_band, expected_identified_frequencies
from .identification import Identification, Peak, identify, identify_batch
from .kinematics import ConstantAcceleration, ConstantSpeed, SpeedHistory, SpeedProfile
from .newmark import AVERAGE_ACCELERATION, Newmark
from .pair import (
    PairResponse,
    PairWarning,
    recommend_spacings,
    spacing_factor,
    subtract_axles,
    subtract_pair,
    subtract_records,
)
from .results import Crossing, SimulationResult, VehicleResponse
from .road import ISO_CLASSES, Harmonics, RoadProfile
from .sensor import Sensor
from .solver import (
    BatchChunk,
    BatchResult,
    RunOptions,
    VBISystem,
    assemble,
    simulate,
    simulate_batch,
)
from .sources import SourceSeparation, separate_sources
from .spectra import ExpectedFrequencies, Spectrum, amplitude_spectrum, expected_frequencies
from .time_step import TimeStepRule, time_step_rule
from .trucks import Truck
from .validation import DrivebyError, InputError, MeshWarning, TimeStepWarning
from .vehicles import GRAVITY, Contacts, HalfCar, QuarterCar, SprungMass, Vehicle
from .version import __version__

__all__ = [
    "AVERAGE_ACCELERATION",
    "GRAVITY",
    "ISO_CLASSES",
    "BatchChunk",
    "BatchResult",
    "Bridge",
    "ConstantAcceleration",
    "ConstantSpeed",
    "Contacts",
    "Crossing",
    "DrivebyError",
    "ExpectedFrequencies",
    "HalfCar",
    "Harmonics",
    "Identification",
    "InputError",
    "MeshWarning",
    "ModalResult",
    "Newmark",
    "PairResponse",
    "PairWarning",
    "Peak",
    "QuarterCar",
    "RoadProfile",
    "RunOptions",
    "Sensor",
    "SimulationResult",
    "SourceSeparation",
    "Spectrum",
    "SpeedHistory",
    "SpeedProfile",
    "SprungMass",
    "TimeStepRule",
    "TimeStepWarning",
    "Truck",
    "VBISystem",
    "Vehicle",
    "VehicleResponse",
    "__version__",
    "amplitude_spectrum",
    "assemble",
    "closed_form",
    "contact_point_acceleration",
    "coupled_frequencies",
    "coupled_frequency_band",
    "expected_frequencies",
    "expected_identified_frequencies",
    "identify",
    "identify_batch",
    "recommend_spacings",
    "separate_sources",
    "simulate",
    "simulate_batch",
    "spacing_factor",
    "subtract_axles",
    "subtract_pair",
    "subtract_records",
    "time_step_rule",
]
