"""The model: what crosses what, over which road, how fast, measured how.

Descriptions only, validated on construction and immutable: the bridge (beam elements,
its modes), the road (ISO 8608 profiles and their harmonics), the vehicles (sprung mass,
quarter car, half car, trucks as data), the motion (speed profiles), the sensor, the run
options (start convention, time step, Newmark parameters, limits) and the library of named
models with their sources (`presets`). Nothing here integrates or identifies: the solver
(`driveby.solver`) and the analysis (`driveby.analysis`) read these objects.
"""

from . import presets
from ._bridge import Bridge, ModalResult, vehicle_on_bridge
from ._damage import StiffnessLoss, damaged, first_order_shift, strain_energy_share
from ._harmonic_grid import Harmonics
from ._kinematics import ConstantAcceleration, ConstantSpeed, SpeedHistory, SpeedProfile
from ._newmark import AVERAGE_ACCELERATION, Newmark
from ._road import ISO_CLASSES, RoadProfile
from ._run import RunOptions, Start
from ._sensor import Sensor
from ._traffic import TrafficVehicle
from ._trucks import Axle, AxleGroup, Body, Hinge, Truck
from ._vehicles import GRAVITY, Contacts, HalfCar, QuarterCar, SprungMass, Vehicle, convoy
from ._wander import isotropic_coherence, wheel_paths

__all__ = ["AVERAGE_ACCELERATION", "GRAVITY", "ISO_CLASSES", "Axle", "AxleGroup", "Body", "Bridge",
           "ConstantAcceleration", "ConstantSpeed", "Contacts", "HalfCar", "Harmonics", "Hinge",
           "ModalResult", "Newmark", "QuarterCar", "RoadProfile", "RunOptions", "Sensor",
           "SpeedHistory", "SpeedProfile", "SprungMass", "Start", "StiffnessLoss", "TrafficVehicle",
           "Truck",
           "Vehicle", "convoy", "damaged", "first_order_shift", "isotropic_coherence", "presets",
           "strain_energy_share", "vehicle_on_bridge", "wheel_paths"]
