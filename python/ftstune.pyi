# Type stubs of the ftstune extension module (python/ftstune_module.cpp): names and types for
# editors; the docstrings (help(ftstune.simulate)) say what each returns.
from typing import Any, Callable, Dict, List, Mapping, Optional, Union

import numpy as np
import numpy.typing as npt

__version__: str

Value = Union[bool, int, float, str, List[Any], Dict[str, Any], npt.NDArray[np.float64]]
F64 = npt.NDArray[np.float64]

class SolverError(RuntimeError): ...

class ControllerError(RuntimeError):
    status: str  # 'state', 'order', 'horizon', 'law', 'not_finite', 'reference'

class Controller:
    def __init__(self, problem: Union["Problem", str], scheme: str = "discrete") -> None: ...
    def step(self, k: int, b: npt.ArrayLike, v: npt.ArrayLike, R: npt.ArrayLike,
             Omega: npt.ArrayLike) -> "tuple[float, F64]": ...
    def step_reference(self, k: int, b: npt.ArrayLike, v: npt.ArrayLike, R: npt.ArrayLike, Omega: npt.ArrayLike,
                       bd: npt.ArrayLike, vd: npt.ArrayLike, ad: npt.ArrayLike,
                       heading: Optional[npt.ArrayLike] = None) -> "tuple[float, F64]": ...
    @property
    def diagnostics(self) -> Optional[Dict[str, Any]]: ...
    @property
    def steps(self) -> int: ...
    @property
    def dt(self) -> float: ...
    def reset(self) -> None: ...

class Problem:
    def set(self, key: str, value: Value) -> None: ...
    def get(self, key: str) -> Any: ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def copy(self) -> "Problem": ...
    @property
    def source(self) -> str: ...
    @property
    def overrides(self) -> List[str]: ...
    @property
    def steps(self) -> int: ...

class Trajectory:
    k: npt.NDArray[np.int64]          # (rows,)
    t: F64                            # (rows,)
    b: F64                            # (rows, 3)
    v: F64                            # (rows, 3)
    b_d: F64                          # (rows, 3)
    v_d: F64                          # (rows, 3)
    R: F64                            # (rows, 3, 3)
    R_d: F64                          # (rows, 3, 3)
    Omega: F64                        # (rows, 3)
    Omega_d: F64                      # (rows, 3)
    omega: F64                        # (rows, 3)
    psi: F64                          # (rows, 3)
    l: F64                            # (rows, 3)
    phi: F64                          # (rows, 3)
    f: F64                            # (rows,)
    tau: F64                          # (rows, 3)
    f_applied: F64                    # (rows,)
    tau_applied: F64                  # (rows, 3)
    clipped: npt.NDArray[np.bool_]    # (rows,)
    V: F64                            # (rows,)
    V_pos: F64                        # (rows,)
    V_att: F64                        # (rows,)
    V_l: F64                          # (rows,)
    V_psi: F64                        # (rows,)
    V_morse: F64                      # (rows,)
    V_ct: F64                         # (rows,)
    Phi: F64                          # (rows,)
    att_err: F64                      # (rows,)
    @property
    def summary(self) -> Dict[str, Any]: ...
    @property
    def arrays(self) -> Dict[str, np.ndarray]: ...
    @property
    def engine(self) -> str: ...  # which rollout ran it (batched SIMD or scalar)
    def __len__(self) -> int: ...

class Batch:
    # the Trajectory arrays with a leading M axis: t (M, N+1), b (M, N+1, 3), R (M, N+1, 3, 3), ...
    k: npt.NDArray[np.int64]
    t: F64
    b: F64
    v: F64
    b_d: F64
    v_d: F64
    R: F64
    R_d: F64
    Omega: F64
    Omega_d: F64
    omega: F64
    psi: F64
    l: F64
    phi: F64
    f: F64
    tau: F64
    f_applied: F64
    tau_applied: F64
    clipped: npt.NDArray[np.bool_]
    V: F64
    V_pos: F64
    V_att: F64
    V_l: F64
    V_psi: F64
    V_morse: F64
    V_ct: F64
    Phi: F64
    att_err: F64
    @property
    def summaries(self) -> List[Dict[str, Any]]: ...
    @property
    def rows(self) -> npt.NDArray[np.int64]: ...
    @property
    def arrays(self) -> Dict[str, np.ndarray]: ...
    def __len__(self) -> int: ...

def load(path: Optional[str] = None, set: Optional[Mapping[str, Value]] = None,
         dt: Optional[float] = None, tf: Optional[float] = None) -> Problem: ...
def loads(toml_text: str, set: Optional[Mapping[str, Value]] = None, name: str = "<string>",
          dt: Optional[float] = None, tf: Optional[float] = None) -> Problem: ...
# reference: a callable t -> (x, y, z) or (x, y, z, yaw), or a tuple (t, b_d) or (t, b_d, yaw) of arrays
Reference = Union[Callable[[float], Any], tuple]
def simulate(problem: Problem, scheme: str = "discrete", plant: str = "lgvi",
             mode: Optional[str] = None, reference: Optional[Reference] = None) -> Trajectory: ...
def simulate_batch(problem: Problem, b0: Optional[npt.ArrayLike] = None, R0: Optional[npt.ArrayLike] = None,
                   Omega0: Optional[npt.ArrayLike] = None, v0: Optional[npt.ArrayLike] = None,
                   scheme: str = "discrete", threads: int = 0, simd: bool = True) -> Batch: ...
def reproduce(problem: Problem, quiet: bool = True) -> Dict[str, Any]: ...
def verify(problem: Problem, cvode: bool = True, quiet: bool = True, attitudes: int = 64, seed: int = 1,
           s_max: float = 0.1, psi_max: float = 0.5, threads: int = 0) -> Dict[str, Any]: ...
def tune(problem: Problem, optimizer: Optional[str] = None, max_evals: int = 2000, time_limit: float = 300.0,
         seed: int = 1, threads: int = 0, multistart: int = 1, local: Optional[str] = None,
         out: Optional[str] = None,
         progress: Optional[Callable[[int, float, float], Any]] = None) -> Dict[str, Any]: ...
def max_threads() -> int: ...
def tolerance(problem: Problem, s_max: float, psi_max: float, random_runs: int = 16, initial_conditions: int = 4,
              strict_S: bool = False, seed: int = 1, threads: int = 0) -> Dict[str, Any]: ...
def gap(problem: Problem) -> Dict[str, Any]: ...
def certify(problem: Problem, threads: int = 0) -> Dict[str, Any]: ...
def campaign(problem: Problem, samples: Optional[int] = None, seed: Optional[int] = None, threads: int = 0,
             out: Optional[str] = None, shard: str = "0/1", resume: bool = False, no_fsync: bool = False,
             manifest_interval: float = 1.0,
             progress: Optional[Callable[[int, int], Any]] = None, simd: bool = True) -> Dict[str, Any]: ...
def falsify(problem: Problem, scheme: str = "discrete", objective: str = "dV_max",
            optimizer: str = "nlopt:GN_CRS2_LM", budget: int = 400, seed: int = 1,
            rotation_center: Optional[List[float]] = None, rotation_max: float = 3.141592653589793,
            omega_max: float = 1.0, position_max: float = 1.0, velocity_max: float = 0.5,
            torque_max: float = 0.0, out: Optional[str] = None) -> Dict[str, Any]: ...
