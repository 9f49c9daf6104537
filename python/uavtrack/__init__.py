"""uavtrack: optimal roll-command policies for vision-based target tracking with a small UAV.

Implements Quintero & Hespanha, "Vision-based Target Tracking with a Small UAV:
Optimization-based Control Strategies": the paper's models and cost, the stochastic optimal
policy μ* and the game-theoretic policy γ*, with a Rust core (``uavtrack._core``).
"""

from uavtrack import _core
from uavtrack.config import (
    PRESETS,
    Config,
    ConfigError,
    load_config,
    load_preset,
)
from uavtrack.exceptions import PolicyFileError, PolicyFormatError
from uavtrack.policy import Policy, load_policy
from uavtrack.solver import solve

__version__: str = _core.__version__

__all__ = [
    "PRESETS",
    "Config",
    "ConfigError",
    "Policy",
    "PolicyFileError",
    "PolicyFormatError",
    "__version__",
    "load_config",
    "load_policy",
    "load_preset",
    "solve",
]
