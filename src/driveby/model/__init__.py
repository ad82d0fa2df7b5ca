"""The model: what crosses what, over which road, how fast, measured how.

Descriptions only, validated on construction and immutable: the bridge (beam elements,
its modes), the road (ISO 8608 profiles and their harmonics), the vehicles (sprung mass,
quarter car, half car, trucks as data), the motion (speed profiles), the sensor, the run
options (start convention, time step, Newmark parameters, limits) and the library of named
models with their sources (`presets`). Nothing here integrates or identifies: the solver
(`driveby.solver`) and the analysis (`driveby.analysis`) read these objects.
"""

from . import presets
from ._bridge import (
    DEFAULT_ELEMENTS,
    DENSE_EIGEN_LIMIT,
    ON_BRIDGE_TOLERANCE,
    Bridge,
    ModalResult,
    hermite,
    vehicle_on_bridge,
)
from ._damage import StiffnessLoss, damaged, first_order_shift, strain_energy_share
from ._harmonic_grid import Harmonics
from ._kinematics import ConstantAcceleration, ConstantSpeed, SpeedHistory, SpeedProfile, as_speed_profile
from ._newmark import AVERAGE_ACCELERATION, Newmark, max_omega_dt
from ._quantity import check_fields, file_keys, quantity
from ._road import ISO_CLASSES, ISO_GEOMETRIC_MEAN, PAPER_GD0, RoadProfile, derivatives_of_many
from ._run import DEFAULT_MEMORY_LIMIT, DEFAULT_TIME_LIMIT, RunOptions, Start
from ._sensor import Sensor
from ._traffic import TrafficVehicle, as_traffic, traffic_load
from ._trucks import Axle, AxleGroup, Body, Hinge, Truck
from ._vehicles import GRAVITY, Contacts, HalfCar, QuarterCar, SprungMass, Vehicle, convoy
from ._wander import isotropic_coherence, wheel_paths

__all__ = [
    "AVERAGE_ACCELERATION",
    "DEFAULT_ELEMENTS",
    "DEFAULT_MEMORY_LIMIT",
    "DEFAULT_TIME_LIMIT",
    "DENSE_EIGEN_LIMIT",
    "GRAVITY",
    "ISO_CLASSES",
    "ISO_GEOMETRIC_MEAN",
    "ON_BRIDGE_TOLERANCE",
    "PAPER_GD0",
    "Axle",
    "AxleGroup",
    "Body",
    "Bridge",
    "ConstantAcceleration",
    "ConstantSpeed",
    "Contacts",
    "HalfCar",
    "Harmonics",
    "Hinge",
    "ModalResult",
    "Newmark",
    "QuarterCar",
    "RoadProfile",
    "RunOptions",
    "Sensor",
    "SpeedHistory",
    "SpeedProfile",
    "SprungMass",
    "Start",
    "StiffnessLoss",
    "TrafficVehicle",
    "Truck",
    "Vehicle",
    "as_speed_profile",
    "as_traffic",
    "check_fields",
    "convoy",
    "damaged",
    "derivatives_of_many",
    "file_keys",
    "first_order_shift",
    "hermite",
    "isotropic_coherence",
    "max_omega_dt",
    "presets",
    "quantity",
    "strain_energy_share",
    "traffic_load",
    "vehicle_on_bridge",
    "wheel_paths",
]
