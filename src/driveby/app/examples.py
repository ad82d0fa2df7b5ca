"""The commented example files ``driveby example-scenario``, ``example-sweep`` and
``example-campaign`` print: one grammar (docs/files.md), their defaults the model's
constants (`DEFAULT_ELEMENTS`, `PAPER_SPEED`, `FALSE_ALARM`), their unit comments the
declared units (tests/test_grammar.py)."""

from __future__ import annotations

from ..analysis import FALSE_ALARM
from ..model import DEFAULT_ELEMENTS
from ..model.presets import PAPER_SPEED

__all__ = ["CAMPAIGN", "SCENARIO", "SWEEP"]

SCENARIO = f"""\
# driveby scenario: one simulation. SI units; see docs/conventions.md.
[bridge]
type = "simply_supported"   # or "continuous" (then give spans = [25.0, 25.0])
length = 30.0               # m
E = 27.5e9                  # Pa
I = 0.175                   # m^4
mass_per_length = 1000.0    # kg/m
area = 2.0                  # m^2
elements_per_span = {DEFAULT_ELEMENTS:<7d} # (n_elements: the whole bridge's, one span)
damping_ratio = 0.0         # Rayleigh, modes 1 and 2

[[vehicles]]                # rear vehicle first
type = "sprung_mass"        # sprung_mass | quarter_car | half_car
mass = 1000.0               # kg
stiffness = 170e3           # N/m
damping = 0.0               # N s/m
offset = 0.0                # m ahead of the rear vehicle

[[vehicles]]
type = "sprung_mass"
mass = 1000.0
stiffness = 170e3
offset = 3.0

[road]
type = "iso8608"            # iso8608 | smooth | samples (file = "profile.csv", columns x,r)
class = "B"
seed = 1
convention = "iso"          # "iso" or "paper"
reading = "standard"        # "standard" (2 pi) or "literal" (Eq. 3 as printed)
tyre_envelope = 0.0         # m (moving average), 0 = none

[motion]
speed = {PAPER_SPEED:<19} # m/s at t = 0
acceleration = 0.0          # m/s^2 (constant)
start = "on-bridge"         # or "approach"
approach_length = 0.0       # m (approach only)
exit_length = 0.0           # m (approach only)

[solver]
dt = 0.0                    # s; 0 = driveby's accuracy rule
rigid_bridge = false

[sensor]                    # the instrument on every vehicle (recorded.csv, the report)
sampling_rate = 0.0         # Hz; 0 = the run's own rate
noise_rms = 0.0             # m/s^2; with sampling_rate 0: no sensor (the exact response)
seed = 1                    # of the noise (vehicle i draws from [seed, i])

[output]
netcdf = true
csv = false
plots = true
"""


SWEEP = f"""\
# driveby sweep file: a scenario's tables and a [grid] (the sweep is the product of its
# lists; each key is a path into the tables). SI units; see docs/files.md.
[bridge]                 # simply supported span
length = 30.0            # m
E = 27.5e9               # Pa
I = 0.175                # m^4
mass_per_length = 1000.0 # kg/m
area = 2.0               # m^2
elements_per_span = {DEFAULT_ELEMENTS}

[[vehicles]]             # the vehicle the methods drive (the pair: two of it)
type = "sprung_mass"
mass = 1000.0            # kg
stiffness = 170e3        # N/m (or frequency = 2.07, Hz)
damping = 0.0            # N s/m

[road]
convention = "paper"     # road preset: "iso" or "paper"
reading = "literal"      # Eq. (3): "standard" (2 pi) or "literal"

[motion]
start = "on-bridge"      # used where approach_length = 0

[identification]
false_alarm = {FALSE_ALARM:<10g} # per mode
spacing = 3.0            # m: the pair's vehicles apart

[grid]                   # paths: motion.speed, motion.acceleration,
                         # motion.approach_length, road.class, road.seed, road.convention,
                         # road.reading, identification.spacing, bridge.length,
                         # bridge.damping_ratio, sensor.noise_rms, sensor.sampling_rate,
                         # vehicles.0.frequency, vehicles.0.stiffness, vehicles.0.damping,
                         # any field (bridge.E, vehicles.0.KEY, sensor.KEY), or
                         # vehicles = [{{name = "car", ...}}, ...] (whole vehicles)
"road.class" = ["A", "B", "C"]
"motion.speed" = [1.0, 2.0, 4.0]
"road.seed" = [1, 2, 3, 4, 5]
"""


#: A commented campaign file (`driveby example-campaign`).
CAMPAIGN = """\
# A drive-by campaign: how small a stiffness loss can N passes of one car see?
# (driveby campaign FILE --out DIR; docs/campaigns.md)
[bridge]                 # the paper's 30 m bridge by default (any scenario [bridge])
damping_ratio = 0.0

[[vehicles]]             # the instrumented vehicle (one; any scenario vehicle)
type = "sprung_mass"
mass = 1000.0
stiffness = 170e3

[road]                   # the one road every pass drives over
type = "smooth"

[motion]
start = "on-bridge"

[sensor]                 # needed: the passes differ by their noise
sampling_rate = 200.0
noise_rms = 0.01

[campaign]
passes = [3, 10, 30]     # passes per campaign (baseline and test alike)
repeats = 50             # campaign pairs per cell
speed_mean = 5.0         # m/s; each pass's speed ~ N(speed_mean, speed_sd)
speed_sd = 0.5
speed_step = 0.25        # m/s: the speeds are logged at this resolution (shared runs)
false_alarm = 0.05
target = 0.9             # P(detect) that defines the minimum detectable damage
seed = 1
# shapes = true          # also the shape detector and the located zone (three connected
# shape_repeats = 10     #   vehicles `spacing` apart, at the largest pass count)
# bridge_modes = "all"   # the bridge's modes integrated: "sensor" (default: below twice
#                        #   the sensor's cut-off), "all" (exact), or a count

[identification]
method = "single"        # "single" (body), "contact" (contact point) or "pair" (the
spacing = 3.0            #   residual of two such vehicles this far apart, m)

[temperature]            # optional: E(T) = E_ref (1 + coefficient (T - reference))
coefficient = -0.003     # 1/degC
mean = 15.0              # degC: the season
sd = 8.0
step = 2.0               # degC: logged at this resolution

[damage]                 # EI lost over [location - length/2, location + length/2]
location = 15.0
length = 3.0
severities = [0.02, 0.05, 0.1, 0.2]

# [traffic_stream]       # optional: other vehicles on the bridge, drawn per pass
# flow = 600.0           # vehicles an hour, both directions
# mass_min = 1500.0      # kg: each a sprung mass of uniform mass in [mass_min, mass_max]
# mass_max = 20000.0
# speed_mean = 15.0      # m/s: N(speed_mean, speed_sd)
# speed_sd = 2.0
# frequency = 2.0        # Hz: their body frequency
# opposite = 0.5         # the share going the other way

# [wander]               # optional: each pass's wheel path across the lane (a rough
#                        #   [road] only: every path of a smooth road is the same)
# sd = 0.2               # m: offset ~ N(0, sd), on the isotropic surface beside the road
# step = 0.05            # m: the lateral grid
# seed = 0               # the surface beside the road's line
"""
