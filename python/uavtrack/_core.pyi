"""Type stub of the compiled extension ``uavtrack._core`` (kept by hand; see src/python.rs)."""

from os import PathLike

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]

__version__: str

def relative_state(uav: F64, target: F64) -> F64: ...
def apparent_target(psi: F64, v: F64, wind: tuple[float, float]) -> tuple[F64, F64]: ...
def line_of_sight(zeta: F64, altitude: float) -> tuple[F64, F64, F64]: ...
def cost_terms(zeta: F64, cost: dict[str, float]) -> F64: ...
def azimuth_penalty(
    azimuth: F64, azimuth_lo: float, azimuth_hi: float, lambda1: float
) -> F64: ...
def uav_step(
    states: F64,
    commands: F64,
    *,
    airspeed: float,
    gravity: float,
    roll_rate: float,
    period: float,
) -> F64: ...
def uav_action_set(roll: float, commands: list[float], delta: float) -> list[float]: ...
def target_step(
    states: F64, omega: F64, accel: F64, *, period: float, max_speed: float
) -> F64: ...
def target_action_set(
    v: float, *, max_speed: float, max_accel: float, max_turn_rate: float
) -> F64: ...
def turn_rate_std(nu: F64, params: dict[str, float]) -> F64: ...
def sample_target(
    speeds: F64,
    params: dict[str, float],
    *,
    period: float,
    seed: int,
    threads: int | None = None,
) -> dict[str, F64]: ...
def quantize(
    zeta: F64, axes: list[tuple[float, float, int, bool]]
) -> tuple[NDArray[np.int64], NDArray[np.bool_]]: ...

class RollLibrary:
    @staticmethod
    def generate(
        commands: list[float],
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
        path: str | PathLike[str], commands: list[float], *, delta: float, period: float,
        dt: float
    ) -> RollLibrary: ...
    @property
    def commands(self) -> list[float]: ...
    @property
    def dt(self) -> float: ...
    @property
    def steps(self) -> int: ...
    def trajectories(self, roll_index: int, command_index: int) -> F64: ...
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
    ) -> dict[str, F64]: ...

SAMPLE_BLOCK: int
WARP_FRAC_BITS: int

def simd_paths() -> list[str]: ...

class StochasticSolver:
    def __init__(
        self,
        axes: list[tuple[float, float, int, bool]],
        *,
        cost: dict[str, float],
        uav: dict[str, float],
        target: dict[str, float],
        library: RollLibrary,
        roll_step: float,
        period: float,
        samples: int,
        seed: int,
    ) -> None: ...
    @property
    def n_states(self) -> int: ...
    def costs(self, threads: int | None) -> NDArray[np.float32]: ...
    def actions(self, roll_index: int) -> list[int]: ...
    def stage(
        self,
        stage: int,
        costs: NDArray[np.float32],
        v_next: NDArray[np.float32],
        *,
        simd: str = "auto",
        threads: int | None = None,
    ) -> tuple[NDArray[np.float32], NDArray[np.uint8], dict[str, int | str]]: ...
    def item_samples(
        self, stage: int, i3: int, i4: int, i5: int, command: int
    ) -> dict[str, NDArray[np.generic]]: ...

class GameSolver:
    def __init__(
        self,
        axes: list[tuple[float, float, int, bool]],
        *,
        cost: dict[str, float],
        uav: dict[str, float],
        target: dict[str, float],
        roll_step: float,
        period: float,
    ) -> None: ...
    def costs(self, threads: int | None) -> NDArray[np.float32]: ...
    def stage(
        self,
        costs: NDArray[np.float32],
        v_next: NDArray[np.float32],
        *,
        simd: str = "auto",
        threads: int | None = None,
    ) -> dict[str, NDArray[np.generic] | float | str]: ...

def matrix_games(
    games: NDArray[np.float64],
) -> tuple[F64, F64, F64, F64, NDArray[np.bool_]]: ...
