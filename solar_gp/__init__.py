"""SOLAR-GP: sparse online locally adaptive regression using Gaussian processes (Wilcox & Yip, 2020)."""

from .gp import OSGPR, StreamingPrior, get_jitter, set_jitter
from .local import PredictorSnapshot, SolarGP

__version__ = "0.1.0"

__all__ = ["OSGPR", "PredictorSnapshot", "SolarGP", "StreamingPrior", "get_jitter", "set_jitter"]
