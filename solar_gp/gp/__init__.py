"""The streaming sparse GP wing: numerical care, the old posterior, the bound, the GPy model, its training."""

from .linalg import get_jitter, set_jitter
from .osgpr import OSGPR
from .streaming import StreamingPrior

__all__ = ["OSGPR", "StreamingPrior", "get_jitter", "set_jitter"]
