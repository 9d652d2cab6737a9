"""Type stub of the `ratfc` extension module (crates/python/src)."""

import os
from typing import Any, Optional, Sequence, TypedDict, Union, overload

import numpy as np
import numpy.typing as npt

_Floats = Union[npt.ArrayLike, Sequence[float]]
_Path = Union[str, os.PathLike[str]]
_Vector = npt.NDArray[np.float64]
_Matrix = npt.NDArray[np.float64]

class RatfcError(ValueError):
    """Bad input: wrong shape or dtype, NaN, invalid scenario or URDF, unknown controller."""

class RunFailed(RuntimeError):
    """A run that stopped early, or an evaluation that went wrong from valid input."""

class InternalError(RuntimeError):
    """A panic inside the Rust library (a bug), caught at the boundary."""

class Chain:
    """A serial chain: M(q) q̈ + V(q, q̇) q̇ + G(q) = τ (no friction)."""

    @staticmethod
    def from_urdf(
        path: _Path,
        base: Optional[str] = None,
        tip: Optional[str] = None,
        *,
        locked: Optional[dict[str, float]] = None,
        gravity: Optional[_Floats] = None,
        project_inertia: bool = False,
    ) -> Chain: ...
    @staticmethod
    def paper_arm() -> Chain: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> Optional[list[str]]: ...
    def inertia(self, q: _Floats) -> _Matrix:
        """M(q), shape (dof, dof)."""
    def coriolis(self, q: _Floats, qd: _Floats) -> _Matrix:
        """V(q, q̇) (Christoffel convention), shape (dof, dof)."""
    def gravity(self, q: _Floats) -> _Vector:
        """G(q), shape (dof,)."""
    def forward_dynamics(self, q: _Floats, qd: _Floats, tau: _Floats) -> _Vector:
        """q̈ = M⁻¹ (τ − V q̇ − G), shape (dof,)."""
    def inverse_dynamics(self, q: _Floats, qd: _Floats, qdd: _Floats) -> _Vector:
        """τ = M q̈ + V q̇ + G, shape (dof,)."""

class Telemetry(TypedDict):
    alpha: _Vector
    f_hat: Optional[_Vector]
    u_r: Optional[_Vector]
    saturated: bool
    param_norm: Optional[float]

class Controller:
    """A scenario's controller, built exactly as `run` builds it."""

    @staticmethod
    def from_scenario(path: _Path, name: str) -> Controller: ...
    @staticmethod
    def from_config(
        scenario: Optional[_Path] = None,
        kind: Optional[str] = None,
        *,
        name: Optional[str] = None,
        **keys: Any,
    ) -> Controller:
        """The keys of a [[controllers]] table as keywords, checked by sim."""
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def sample_time(self) -> float: ...
    def update(
        self,
        t: float,
        q: _Floats,
        qd: _Floats,
        q_des: _Floats,
        qd_des: _Floats,
        qdd_des: _Floats,
        *,
        period: Optional[float] = None,
        out: Optional[_Vector] = None,
    ) -> _Vector:
        """The torque τ, shape (dof,) (written into `out` when given); `period` defaults to `sample_time`."""
    def reset(self) -> None: ...
    def telemetry(self) -> Telemetry: ...

class Reference:
    """A scenario's reference trajectory q_d(t)."""

    @staticmethod
    def from_scenario(path: _Path) -> Reference: ...
    @property
    def dof(self) -> int: ...
    def sample(self, t: float) -> tuple[_Vector, _Vector, _Vector]:
        """(q_d, q̇_d, q̈_d) at t, each shape (dof,)."""

class Metrics(TypedDict):
    samples: int
    rmse_q: _Vector
    rmse_dq: _Vector
    max_error_after_settling: _Vector
    iae: _Vector
    rms_tau: _Vector
    tau_total_variation: _Vector
    convergence_time: Optional[float]
    final_param_norm: Optional[float]

class RunResult(TypedDict):
    controller: str
    dof: int
    t: _Vector
    q: _Matrix
    dq: _Matrix
    q_des: _Matrix
    dq_des: _Matrix
    e: _Matrix
    alpha: _Matrix
    tau: _Matrix
    f_hat: Optional[_Matrix]
    f_star: Optional[_Matrix]
    l1: _Vector
    param_norm: Optional[_Vector]
    saturated_samples: npt.NDArray[np.uint64]
    metrics: Metrics

@overload
def run(path: _Path, controller: str) -> RunResult: ...
@overload
def run(path: _Path, controller: None = None) -> dict[str, RunResult]: ...
def controller_names(path: _Path) -> list[str]: ...
def write_arm_scenario(
    urdf: _Path,
    out: _Path,
    base: Optional[str] = None,
    tip: Optional[str] = None,
    locked: Optional[dict[str, float]] = None,
    overwrite: bool = False,
) -> str: ...

class SweepSamples(TypedDict):
    rmse: _Vector
    rmse_q: _Matrix
    rms_tau: _Matrix
    ok: npt.NDArray[np.bool_]
    failure: list[Optional[str]]

class SweepStats(TypedDict):
    ok: int
    failures: int
    mean_rmse: Optional[float]
    median_rmse: Optional[float]
    p95_rmse: Optional[float]
    worst_rmse: Optional[float]
    worst_sample: Optional[int]

class SweepSummary(TypedDict):
    controllers: dict[str, SweepStats]
    failure_count: int
    failed: list[tuple[int, str, str]]

class SweepResult(TypedDict):
    seed: int
    samples: int
    params: list[str]
    values: _Matrix
    controllers: dict[str, SweepSamples]
    summary: SweepSummary

def sweep(path: _Path, samples: int, seed: int, threads: int = 1) -> SweepResult:
    """A Monte Carlo sweep of the scenario's [sweep] table from `seed`."""
def _panic_for_tests() -> None: ...
