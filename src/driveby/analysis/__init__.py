"""The analysis: what a record says about the bridge, and what theory predicts it says.

Spectra and the detection threshold; identification of the bridge's frequencies from one
record or a stack (its parts: the expected windows and the blind search); the methods of
identification declared once (`Method`, `register`: their records, columns and outcomes);
the two-vehicle residual and the contact-point response; the bridge's mode shapes and
damping from a record (`mode_shapes`, `damping_ratios`); the coupled vehicle-bridge
frequencies and damping (the prediction an identification is judged against); the closed-form theory
of the paper's Section 6 (`closed_form`); internal forces from bridge displacements.
It reads model objects and plain arrays and never runs the solver.
"""

from . import closed_form
from ._arrays import SensorArray, register_sensor_array, sensor_arrays
from ._contact_point import contact_point_acceleration
from ._coupled import (
    CoupledCrossing,
    coupled_crossing,
    coupled_damping,
    coupled_frequencies,
    coupled_frequency_band,
    expected_identified_frequencies,
)
from ._detection import FALSE_ALARM
from ._estimators import (
    EstimateInput,
    Estimator,
    estimators,
    register_estimator,
    unregister_estimator,
)
from ._identification import (
    Identification,
    Peak,
    identified_frequencies,
    identify,
    identify_batch,
    records_per_stack,
)
from ._internal_forces import (
    Amplification,
    deflection_at,
    dynamic_amplification,
    section_forces,
    support_reactions,
)
from ._methods import (
    ENTRY_POINTS,
    MODE_QUANTITIES,
    OUTCOMES,
    TOLERANCE_CELLS,
    Column,
    Measurement,
    Method,
    PluginWarning,
    accepted,
    method_named,
    methods,
    outcome,
    register,
    unregister,
)
from ._modal_state import DampingEstimate, ModeShapes, damping_ratios, mac, mode_shapes
from ._pair import (
    ConnectedResiduals,
    PairResponse,
    PairWarning,
    connected_residuals,
    recommend_spacings,
    residual_sensors,
    spacing_factor,
    subtract_axles,
    subtract_pair,
    subtract_records,
)
from ._spectra import (
    ExpectedFrequencies,
    Spectrum,
    amplitude_spectrum,
    expected_frequencies,
    stacked_spectra,
)
from ._statistics import wilson_interval

__all__ = [
    "ENTRY_POINTS",
    "FALSE_ALARM",
    "MODE_QUANTITIES",
    "OUTCOMES",
    "TOLERANCE_CELLS",
    "Amplification",
    "Column",
    "ConnectedResiduals",
    "CoupledCrossing",
    "DampingEstimate",
    "EstimateInput",
    "Estimator",
    "ExpectedFrequencies",
    "Identification",
    "Measurement",
    "Method",
    "ModeShapes",
    "PairResponse",
    "PairWarning",
    "Peak",
    "PluginWarning",
    "SensorArray",
    "Spectrum",
    "accepted",
    "amplitude_spectrum",
    "closed_form",
    "connected_residuals",
    "contact_point_acceleration",
    "coupled_crossing",
    "coupled_damping",
    "coupled_frequencies",
    "coupled_frequency_band",
    "damping_ratios",
    "deflection_at",
    "dynamic_amplification",
    "estimators",
    "expected_frequencies",
    "expected_identified_frequencies",
    "identified_frequencies",
    "identify",
    "identify_batch",
    "mac",
    "method_named",
    "methods",
    "mode_shapes",
    "outcome",
    "recommend_spacings",
    "records_per_stack",
    "register",
    "register_estimator",
    "register_sensor_array",
    "residual_sensors",
    "section_forces",
    "sensor_arrays",
    "spacing_factor",
    "stacked_spectra",
    "subtract_axles",
    "subtract_pair",
    "subtract_records",
    "support_reactions",
    "unregister",
    "unregister_estimator",
    "wilson_interval",
]
