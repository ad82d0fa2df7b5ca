"""Campaigns: many passes over one bridge, and whether it changed."""

from ._detect import (
    Detection,
    DetectionRate,
    detect,
    detection_rate,
    minimum_detectable_damage,
)
from ._run import CampaignResult, run_campaign
from ._spec import Campaign, Distribution, Temperature

__all__ = ["Campaign", "CampaignResult", "Detection", "DetectionRate", "Distribution",
           "Temperature", "detect", "detection_rate", "minimum_detectable_damage",
           "run_campaign"]
