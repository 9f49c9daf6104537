"""Type stub of the compiled extension ``uavtrack._core`` (kept by hand; the bindings are in
src/python/). Checked against the built extension by ``python -m mypy.stubtest uavtrack._core``.

The underscore names (``_ItemSamples``, ``_StageInfo``, ...) exist only here, for type
checking: import them under ``if TYPE_CHECKING:``.
"""

from collections.abc import Sequence
from os import PathLike
from typing import Final, NotRequired, TypeAlias, TypedDict, final

import numpy as np
from numpy.typing import NDArray

_F64: TypeAlias = NDArray[np.float64]
_F32: TypeAlias = NDArray[np.float32]
_U8: TypeAlias = NDArray[np.uint8]
_U32: TypeAlias = NDArray[np.uint32]
_I64: TypeAlias = NDArray[np.int64]

class _StageInfo(TypedDict):
    number: int
    n_mixed: int
    has_values: bool
    value_offset: float
    value_scale: float

__all__ = [
    "BINARY_FORMAT_VERSION",
    "BINARY_MAGIC",
    "LIBRARY_FORMAT_VERSION",
    "LIBRARY_MAGIC",
    "MAX_COMMANDS",
    "MAX_TARGET_ACTIONS",
    "MIXED",
    "PROB_BITS",
    "SAMPLE_BLOCK",
    "SAMPLINGS",
    "SIMD_PATHS",
    "SUCCESSORS",
    "WARP_FRAC_BITS",
    "GameSolver",
    "LibraryBinary",
    "PolicyBinary",
    "RollLibrary",
    "StageResult",
    "StageTables",
    "StochasticSolver",
    "VisionObserver",
    "__version__",
    "apparent_target",
    "azimuth_penalty",
    "cost_terms",
    "encode_library",
    "encode_policy",
    "line_of_sight",
    "matrix_games",
    "quantize",
    "relative_state",
    "sample_target",
    "simd_paths",
    "target_action_set",
    "target_step",
    "turn_rate_std",
    "uav_action_set",
    "uav_step",
]

__version__: Final[str]

# -- constants ------------------------------------------------------------------------------

SAMPLE_BLOCK: Final[int]
"""Samples summed in f32 before each f64 flush of the stochastic stage (64)."""
WARP_FRAC_BITS: Final[int]
"""Fractional bits of the fixed-point warps of ``StochasticSolver.item_samples`` (14)."""
MIXED: Final[int]
"""The action code of a mixed state in pure-action tables (255)."""
MAX_TARGET_ACTIONS: Final[int]
"""The most target actions |D(v)| (9): the row length of a game stage's ``target_mixed``."""
SAMPLINGS: Final[tuple[str, ...]]
"""Every ``sampling=`` scheme of ``StochasticSolver``: ("mc", "lhs", "sobol", "lattice")."""
SUCCESSORS: Final[tuple[str, ...]]
"""Every ``successor=`` of ``StochasticSolver``: ("nearest", "multilinear")."""
SIMD_PATHS: Final[tuple[str, ...]]
"""Every kernel-path name ``simd=`` accepts: ("auto", "avx512", "avx2", "scalar")."""
MAX_COMMANDS: Final[int]
"""The largest roll set |C| of a policy binary (15)."""
BINARY_FORMAT_VERSION: Final[int]
BINARY_MAGIC: Final[bytes]
"""The policy-binary format version the reader opens and the encoder writes (2)."""
LIBRARY_FORMAT_VERSION: Final[int]
LIBRARY_MAGIC: Final[bytes]
"""The wind-library format version (3) and magic (FORMAT.md, "Wind libraries")."""
PROB_BITS: Final[int]
"""Bits of the policy binary's probability unit: mixed probabilities are multiples of
2**-PROB_BITS (15)."""

# -- models ---------------------------------------------------------------------------------

def relative_state(uav: _F64, target: _F64) -> _F64: ...
def apparent_target(psi: _F64, v: _F64, wind: tuple[float, float]) -> tuple[_F64, _F64]: ...
def line_of_sight(zeta: _F64, altitude: float) -> tuple[_F64, _F64, _F64]: ...
def cost_terms(zeta: _F64, cost: dict[str, float]) -> _F64: ...
def azimuth_penalty(
    azimuth: _F64, azimuth_lo: float, azimuth_hi: float, lambda1: float
) -> _F64: ...
def uav_step(
    states: _F64,
    commands: _F64,
    *,
    airspeed: float,
    gravity: float,
    roll_rate: float,
    period: float,
) -> _F64: ...
def uav_action_set(roll: float, commands: Sequence[float], delta: float) -> list[float]: ...
def target_step(
    states: _F64, omega: _F64, accel: _F64, *, period: float, max_speed: float
) -> _F64: ...
def target_action_set(
    v: float, *, max_speed: float, max_accel: float, max_turn_rate: float
) -> _F64: ...
def turn_rate_std(nu: _F64, params: dict[str, float]) -> _F64: ...
def sample_target(
    speeds: _F64,
    params: dict[str, float],
    *,
    period: float,
    seed: int,
    threads: int | None = None,
) -> dict[str, _F64]: ...
def quantize(
    zeta: _F64, axes: Sequence[tuple[float, float, int, bool]]
) -> tuple[NDArray[np.int64], NDArray[np.bool_]]: ...

@final
class RollLibrary:
    @staticmethod
    def generate(
        commands: Sequence[float],
        *,
        delta: float,
        period: float,
        natural_frequency: tuple[float, float],
        damping: tuple[float, float],
        dead_time: tuple[float, float],
        noise_std: float,
        noise_tau: float,
        library_size: int,
        dt: float,
        seed: int,
    ) -> RollLibrary: ...
    @staticmethod
    def from_csv(
        path: str | PathLike[str],
        commands: Sequence[float],
        *,
        delta: float,
        period: float,
        dt: float,
    ) -> RollLibrary: ...
    @property
    def commands(self) -> list[float]: ...
    @property
    def dt(self) -> float: ...
    @property
    def steps(self) -> int: ...
    def trajectories(self, roll_index: int, command_index: int) -> _F64: ...
    def sample(
        self,
        roll_index: int,
        command_index: int,
        n: int,
        *,
        airspeed_mean: float,
        airspeed_std: float,
        gravity: float,
        seed: int,
        threads: int | None = None,
    ) -> dict[str, _F64]: ...

# -- solvers --------------------------------------------------------------------------------

@final
class StageTables:
    """The rest of a game stage's equilibrium (M mixed states)."""

    @property
    def target_pure(self) -> _U8:
        """(N,) the target's slot in D(v) where its strategy is pure, MIXED where mixed."""
    @property
    def mixed_states(self) -> _U32:
        """(M,) increasing flat indices of the mixed states."""
    @property
    def uav_mixed(self) -> NDArray[np.float32]:
        """(M, |C|) γ over C at each mixed state."""
    @property
    def target_mixed(self) -> NDArray[np.float32]:
        """(M, MAX_TARGET_ACTIONS) κ over the slots of D(v) at each mixed state."""

@final
class StageResult:
    """What both solvers' ``stage`` return."""

    @property
    def values(self) -> _F32:
        """(N,) V_k."""
    @property
    def actions(self) -> _U8:
        """(N,) the UAV's command index, MIXED where γ* is mixed."""
    @property
    def simd(self) -> str:
        """The kernel path that ran."""
    @property
    def lookups(self) -> int:
        """μ*: state-samples looked up; γ*: 0."""
    @property
    def items(self) -> int:
        """μ*: (slice, command) items; γ*: states solved."""
    @property
    def max_gap(self) -> float:
        """γ*: the largest value gap of the mixed games; μ*: 0.0."""
    @property
    def tables(self) -> StageTables | None:
        """γ*: the rest of the equilibrium; μ*: None."""

class _ItemSamples(TypedDict):
    """The ordered samples of one (slice, command) item of the stochastic stage."""

    next_slice: _U32
    """The next slice (trilinear: of the heading point at or below ζ3')."""
    next_hi: _U32
    """Trilinear: the next heading point's slice (mod n3); else ``next_slice``."""
    f3: NDArray[np.float32]
    """Trilinear: ζ3''s fraction of a heading step past ``next_slice``'s; else 0."""
    warp: NDArray[np.int32]
    """(n, 6): a11, a12, b1, a21, a22, b2 in fixed point (WARP_FRAC_BITS)."""
    uav_dx: _F64
    uav_dy: _F64
    uav_dpsi: _F64
    uav_roll_end: _F64
    target_dx: _F64
    target_dy: _F64
    target_dpsi: _F64
    target_v_next: _F64

def simd_paths() -> list[str]: ...

@final
class StochasticSolver:
    def __new__(
        cls,
        axes: Sequence[tuple[float, float, int, bool]],
        *,
        cost: dict[str, float],
        uav: dict[str, float],
        target: dict[str, float],
        library: RollLibrary,
        roll_step: float,
        period: float,
        samples: int,
        seed: int,
        sampling: str = "mc",
        successor: str = "nearest",
        wind: tuple[float, int] = ...,  # (0.0, 1): no wind
    ) -> StochasticSolver: ...
    @property
    def n_states(self) -> int: ...
    def costs(self, threads: int | None) -> _F32: ...
    def actions(self, roll_index: int) -> list[int]: ...
    def stage(
        self,
        stage: int,
        costs: _F32,
        v_next: _F32,
        *,
        simd: str = "auto",
        threads: int | None = None,
    ) -> StageResult: ...
    def item_samples(
        self, stage: int, i3: int, i4: int, i5: int, command: int, i6: int = 0
    ) -> _ItemSamples: ...

@final
class GameSolver:
    def __new__(
        cls,
        axes: Sequence[tuple[float, float, int, bool]],
        *,
        cost: dict[str, float],
        uav: dict[str, float],
        target: dict[str, float],
        roll_step: float,
        period: float,
    ) -> GameSolver: ...
    def costs(self, threads: int | None) -> _F32: ...
    def stage(
        self,
        stage: int,
        costs: _F32,
        v_next: _F32,
        *,
        simd: str = "auto",
        threads: int | None = None,
    ) -> StageResult:
        """``stage`` is accepted for the signature both solvers share; the game stage does not
        depend on it."""

def matrix_games(
    games: _F64,
) -> tuple[_F64, _F64, _F64, _F64, NDArray[np.bool_]]: ...

# -- policy binary --------------------------------------------------------------------------

class _EncodeStage(TypedDict):
    """One stage of ``encode_policy``'s ``stages``."""

    stage: int
    actions: _U8
    """(N,) command index per state, MIXED where mixed."""
    mixed_states: _U32
    """(M,) increasing flat indices: exactly the states whose action is MIXED."""
    mixed_probs: _F32
    """(M, |C|) distributions over C."""
    values: NotRequired[_F32 | None]
    """(N,) V_k, or None (or absent) to store no values."""

class _SizeReport(TypedDict):
    bytes: int
    n_states: int
    n_stages: int
    bits_per_state: float
    ratio: float
    checkpoint_rows: int
    length_k: int

def encode_policy(
    axes: Sequence[tuple[float, float, int, bool]],
    commands: Sequence[float],
    stages: Sequence[_EncodeStage],
    *,
    checkpoint_rows: int | None = None,
    length_k: int | None = None,
    config_digest: str | None = None,
) -> tuple[bytes, _SizeReport]: ...
def encode_library(
    members: Sequence[tuple[float, tuple[float, float, int, bool], Sequence[bytes]]],
    *,
    digest: str | None = None,
) -> bytes:
    """A wind library: per member (speed m/s, ζ6 axis, one policy binary per direction)."""

@final
class LibraryBinary:
    """A wind library opened with the no_std reader; raises PolicyFormatError for bytes it
    refuses (and for lookups it cannot answer)."""

    def __new__(cls, data: bytes) -> LibraryBinary: ...
    @property
    def speeds(self) -> list[float]: ...
    @property
    def directions(self) -> list[tuple[float, float, int, bool]]:
        """Per member its ζ6 axis: (start, step, count, periodic)."""
    @property
    def file_size(self) -> int: ...
    @property
    def digest(self) -> str | None:
        """64 hex digits (the SHA-256 of the members' config digests), or None."""
    @property
    def format_version(self) -> int: ...
    def select(self, wind_speed: _F64, zeta6: _F64) -> tuple[_U32, _U32]:
        """(member, direction) per estimate, as the reader picks them."""
    def slice(self, member: int, direction: int) -> PolicyBinary: ...
    def lookup(self, wind_speed: _F64, zeta: _F64, slot: int = 0) -> tuple[_U8, _F32]: ...
    def validate(self) -> None:
        """Decodes every body of every slice once."""

@final
class PolicyBinary:
    """Raises ``uavtrack.exceptions.PolicyFormatError`` for bytes the reader refuses (and for
    lookups it cannot answer)."""

    def __new__(cls, data: bytes) -> PolicyBinary: ...
    @property
    def n_states(self) -> int: ...
    @property
    def stages(self) -> list[int]: ...
    @property
    def commands(self) -> list[float]: ...
    @property
    def has_mixed(self) -> bool: ...
    @property
    def config_digest(self) -> str | None:
        """64 hex digits (``Config.digest()``), or None when the file records none."""
    @property
    def format_version(self) -> int: ...
    @property
    def axes(self) -> list[tuple[float, float, int, bool]]:
        """(start, step, count, periodic) per axis, as stored (``Config.axes_si()`` order)."""
    @property
    def flags(self) -> int:
        """Header flags: bit 0 MIXED, bit 1 VALUES."""
    @property
    def checkpoint_rows(self) -> int: ...
    @property
    def length_k(self) -> int: ...
    @property
    def stage_info(self) -> list[_StageInfo]:
        """Per slot: number, n_mixed, has_values, value_offset, value_scale."""
    def validate(self) -> None:
        """Decodes every body once; raises PolicyFormatError if a lookup could fail."""
    def lookup_flat(self, flat: _U32, slot: int = 0) -> tuple[_U8, _F32]: ...
    def lookup(self, zeta: _F64, slot: int = 0) -> tuple[_U8, _F32]: ...
    def values(self, flat: _U32, slot: int = 0) -> _F32: ...
    def flat_index(self, zeta: _F64) -> _U32: ...

# -- the camera's compiled frame step (src/vision/) ------------------------------------------

class _VisionRecord(TypedDict):
    estimate: _F64
    estimate_sd: _F64
    nees: _F64
    track_status: _I64
    detections: _I64
    false_detections: _I64
    pan: _F64
    tilt: _F64
    in_fov: NDArray[np.bool_]

@final
class VisionObserver:
    """The camera and the tracker of N runs, the whole state kept across frames: the
    ``[sensor] engine = "rust"`` of ``uavtrack.sim.vision.CameraObserver``, which builds it
    (``params``: the constants of its ``Camera`` and ``Tracker``, SI units; the errors of
    ``sensor.draw_errors``)."""

    def __new__(
        cls,
        params: dict[str, float],
        n: int,
        cue_xy: _F64,
        cue_velocity: _F64,
        heading: _F64,
        *,
        detect: _F64,
        pixel: _F64,
        turn: _F64,
        gimbal: _F64,
        position: _F64,
        false_count: _I64,
        false_pixel: _F64,
    ) -> VisionObserver: ...
    @property
    def runs(self) -> int: ...
    def frames(
        self,
        i0: int,
        uav: _F64,
        attitude: _F64 | None,
        altitude: _F64 | None,
        track: _F64,
    ) -> None:
        """Samples ``i0``.. of one recorded chunk: ``uav`` (N, m, 4), ``attitude`` (N, m, 3)
        and ``altitude`` (N, m) (both or neither), the true targets ``track`` (N, n, 4)."""
    def estimate(self, i: int) -> _F64:
        """The target states (N, 4) the controller sees at sample ``i``."""
    def record(self) -> _VisionRecord: ...
