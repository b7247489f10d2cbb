"""Type stubs of the extension module `nhpid._nhpid` (re-exported by `nhpid`)."""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._report import Report

__version__: str

ArrayLike = Union[npt.ArrayLike, Sequence[float]]
Vector = npt.NDArray[np.float64]
Matrix = npt.NDArray[np.float64]
Range = Tuple[float, float]

class Error(Exception): ...

class SpecError(Error):
    line: Optional[int]
    column: Optional[int]
    code: Optional[str]

class ControlError(Error): ...
class SimulationError(Error): ...

def load(
    path_or_text: Union[str, "os.PathLike[str]"],
    *,
    set: Optional[Mapping[str, Union[float, str]]] = None,
    route: Optional[str] = None,
) -> System: ...
def generate(
    spec: str, *, controller: bool = False, float: str = "f64", fixed_params: bool = False
) -> str: ...
def _cli_defaults(command: str) -> List[Tuple[str, Optional[str]]]: ...

class System:
    name: str
    label: str
    source: str
    q_names: List[str]
    v_names: List[str]
    v_frames: List[str]
    input_names: List[str]
    params: Dict[str, float]
    gains: Dict[str, float]
    def initial_state(self) -> Tuple[Vector, Vector, Vector]: ...
    def rhs(self, q: ArrayLike, v: ArrayLike, z: ArrayLike, t: float = 0.0) -> Tuple[Vector, Vector]: ...
    def q_dot(self, q: ArrayLike, v: ArrayLike) -> Vector: ...
    def plant(self, q: ArrayLike, v: ArrayLike, u: ArrayLike) -> Vector: ...
    def morse(self, q: ArrayLike, t: float = 0.0) -> float: ...
    def control(self, q: ArrayLike, v: ArrayLike, z: ArrayLike, t: float = 0.0) -> Vector: ...
    def actuators(self, q: ArrayLike, v: ArrayLike, z: ArrayLike, t: float = 0.0) -> Vector: ...
    def simulate(
        self,
        *,
        t_end: float = 30.0,
        at: Optional[Sequence[Union[float, str]]] = None,
        method: Optional[str] = None,
        dt: float = 0.001,
        rtol: float = 1e-10,
        atol: float = 1e-12,
        sample_rate: Optional[float] = None,
        limit: Optional[Mapping[str, float]] = None,
        no_anti_windup: bool = False,
        open_loop: bool = False,
        inputs: Optional[Mapping[str, float]] = None,
        disturbance: Optional[Mapping[str, float]] = None,
        no_integral: bool = False,
        lyapunov: Optional[Sequence[float]] = None,
        project_initial: bool = False,
    ) -> Trajectory: ...
    def certify(
        self,
        *,
        box: Optional[Mapping[str, Range]] = None,
        samples: int = 300,
        refine: int = 4,
        seed: int = 0,
        lyapunov: Optional[Sequence[float]] = None,
        compare: Optional[Sequence[float]] = None,
        direct_samples: int = 200,
        radius: float = 1.0,
        critical_starts: int = 32,
        starts: int = 8,
        search: bool = False,
        decay: str = "n",
        search_samples: int = 200,
        search_rounds: int = 8,
        verify_samples: int = 1000,
        runs: int = 3,
        t_end: float = 10.0,
    ) -> Report: ...
    def critical(
        self,
        *,
        box: Optional[Mapping[str, Range]] = None,
        starts: int = 64,
        seed: int = 0,
        tol: float = 1e-10,
    ) -> Report: ...
    def sweep(
        self,
        samples: int = 100,
        *,
        box: Optional[Mapping[str, Range]] = None,
        gain_box: Optional[Mapping[str, Range]] = None,
        t_end: float = 20.0,
        seed: int = 0,
        shard: Optional[str] = None,
        tol: float = 0.01,
        method: Optional[str] = None,
        dt: float = 0.01,
        rtol: float = 1e-6,
        atol: float = 1e-9,
        lyapunov: Optional[Sequence[float]] = None,
        threads: Optional[int] = None,
    ) -> Report: ...
    def controller(self, *, z_limit: Optional[float] = None) -> Controller: ...

class Trajectory:
    system: str
    t: Vector
    q: Matrix
    v: Matrix
    z: Matrix
    V: Vector
    W: Optional[Vector]
    control: Matrix
    control_norm: Vector
    inputs: Matrix
    constraint_residual: Vector
    integral_residual: Vector
    kinetic_energy: Vector
    potential_energy: Vector
    total_energy: Vector
    orthogonality_error: Vector
    reference: Optional[Matrix]
    rest: Optional[Dict[str, Any]]
    stats: Dict[str, int]
    q_names: List[str]
    v_names: List[str]
    input_names: List[str]
    def to_json(self) -> str: ...
    def __len__(self) -> int: ...

class Controller:
    z: Vector
    z_limit: Optional[float]
    params: Dict[str, float]
    def update(self, q: ArrayLike, v: ArrayLike, dt: float) -> Tuple[Vector, Vector]: ...
    def reset(self) -> None: ...
    def set_param(self, name: str, value: float) -> None: ...
