"""SOLAR-GP: sparse online locally adaptive regression using Gaussian processes (Wilcox & Yip, 2020)."""

from .gp import OSGPR, StreamingPrior, get_jitter, set_jitter

__version__ = "0.1.0"

__all__ = ["OSGPR", "StreamingPrior", "get_jitter", "set_jitter"]
