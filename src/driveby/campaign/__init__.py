"""Campaigns: many passes over one bridge, and whether it changed."""

from ._average import AveragedSpectrum, averaged_spectrum
from ._detect import (
    MIN_FALSE_ALARM,
    MIN_TRIALS,
    Detection,
    DetectionCurve,
    DetectionRate,
    curve_arguments,
    detect,
    detection_curve,
    detection_rate,
    false_alarm_rate,
    minimum_detectable_damage,
    target_probability,
)
from ._run import CampaignResult, run_campaign, run_campaigns
from ._shapes import (
    CampaignShapes,
    ShapeDetection,
    campaign_shapes,
    detect_shape,
    locate_change,
    shape_detection,
)
from ._spec import Campaign, Distribution, Fleet, Temperature, Traffic, Wander

__all__ = [
    "MIN_FALSE_ALARM",
    "MIN_TRIALS",
    "AveragedSpectrum",
    "Campaign",
    "CampaignResult",
    "CampaignShapes",
    "Detection",
    "DetectionCurve",
    "DetectionRate",
    "Distribution",
    "Fleet",
    "ShapeDetection",
    "Temperature",
    "Traffic",
    "Wander",
    "averaged_spectrum",
    "campaign_shapes",
    "curve_arguments",
    "detect",
    "detect_shape",
    "detection_curve",
    "detection_rate",
    "false_alarm_rate",
    "locate_change",
    "minimum_detectable_damage",
    "run_campaign",
    "run_campaigns",
    "shape_detection",
    "target_probability",
]
