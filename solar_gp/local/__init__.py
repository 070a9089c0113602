"""The local-models wing: partitioning (eq. 11), mixture weighting (eq. 17), the snapshot, SolarGP."""

from .mixture import WEIGHTING_RULES, mixture_predict
from .partition import Partition
from .snapshot import PredictorSnapshot
from .solar import SOLAR_WEIGHTING_RULES, SolarGP

__all__ = [
    "SOLAR_WEIGHTING_RULES",
    "WEIGHTING_RULES",
    "Partition",
    "PredictorSnapshot",
    "SolarGP",
    "mixture_predict",
]
