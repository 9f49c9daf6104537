"""uavtrack: optimal roll-command policies for vision-based target tracking with a small UAV.

Implements Quintero & Hespanha, "Vision-based Target Tracking with a Small UAV:
Optimization-based Control Strategies": the paper's models and cost, the stochastic optimal
policy μ* and the game-theoretic policy γ*, with a Rust core (``uavtrack._core``).
"""

from typing import TYPE_CHECKING, Any

from uavtrack import _core
from uavtrack.config import (
    PRESETS,
    Config,
    ConfigError,
    load_config,
    load_preset,
)
from uavtrack.exceptions import PolicyFileError, PolicyFormatError
from uavtrack.policy import Policy, PolicyLibrary, load_library, load_policy
from uavtrack.solver import solve, solve_library

if TYPE_CHECKING:
    from uavtrack.design_search import design
    from uavtrack.identify import TargetFit, fit_target

__version__: str = _core.__version__

__all__ = [
    "PRESETS",
    "Config",
    "ConfigError",
    "Policy",
    "PolicyFileError",
    "PolicyFormatError",
    "PolicyLibrary",
    "TargetFit",
    "__version__",
    "design",
    "fit_target",
    "load_config",
    "load_library",
    "load_policy",
    "load_preset",
    "solve",
    "solve_library",
]


_LAZY = {
    "TargetFit": "uavtrack.identify",
    "fit_target": "uavtrack.identify",
    "design": "uavtrack.design_search",
}
"""Names exported from modules that load the simulator: imported when first used, so that
``import uavtrack`` (and the CLI's ``--help``) stays light."""


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'uavtrack' has no attribute {name!r}")
