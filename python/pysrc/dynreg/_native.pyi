from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, "PathLike[str]"]
_Array = npt.ArrayLike

class ModelError(ValueError):
    """A model that cannot be loaded, or code that cannot be generated for it."""

class Model:
    """A robot model (URDF or DH table), its parameters and dynamics."""

    def __init__(
        self,
        path: _Path,
        lock: Optional[Dict[str, float]] = None,
        mimic: str = "fold",
        gravity: Optional[Sequence[float]] = None,
        tool: Optional[str] = None,
        separate: Optional[List[str]] = None,
        drive: bool = False,
    ) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def param_names(self) -> List[str]: ...
    @property
    def warnings(self) -> List[str]: ...
    @property
    def theta10(self) -> npt.NDArray[np.float64]: ...
    @property
    def theta16(self) -> npt.NDArray[np.float64]: ...
    def regressor(
        self, q: _Array, qd: _Array, qdd: _Array, sixteen: bool = False
    ) -> npt.NDArray[np.float64]:
        """`Y(q, q̇, q̈)`, shape (n, p) or (S, n, p)."""
    def inverse_dynamics(
        self, q: _Array, qd: _Array, qdd: _Array, theta: Optional[_Array] = None
    ) -> npt.NDArray[np.float64]:
        """τ, shape (n,) or (S, n): Newton–Euler (nominal) or Y θ."""
    def mass_matrix(self, q: _Array, theta: Optional[_Array] = None) -> npt.NDArray[np.float64]:
        """H(q), shape (n, n) or (S, n, n)."""
    def coriolis_matrix(self, q: _Array, qd: _Array, theta: Optional[_Array] = None) -> npt.NDArray[np.float64]:
        """C(q, q̇) with Ḣ − 2C skew (Christoffel-consistent), shape (n, n) or (S, n, n)."""
    def gravity(self, q: _Array, theta: Optional[_Array] = None) -> npt.NDArray[np.float64]:
        """g(q), shape (n,) or (S, n)."""
    def tool_pose(self, q: _Array) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Tool position (3,) and rotation (3, 3), or batched (S, 3), (S, 3, 3)."""
    def tool_jacobian(self, q: _Array) -> npt.NDArray[np.float64]:
        """Geometric Jacobian, rows [v; ω] in base axes: (6, n) or (S, 6, n)."""
    def tool_bias_acceleration(self, q: _Array, qd: _Array) -> npt.NDArray[np.float64]:
        """J̇ q̇ = [a; α] at q̈ = 0: (6,) or (S, 6)."""
    def base_parameters(self) -> Dict[str, Any]:
        """names, independent, zero, exact (per base parameter), regrouping (θ_b = K θ)."""

def identify(
    model: Model,
    t: Sequence[float],
    q: _Array,
    qd: _Array,
    qdd: _Array,
    tau: _Array,
    params: str = "base",
    weighted: bool = True,
    physical: bool = False,
) -> Dict[str, Any]:
    """Least-squares identification, the fields of `dynreg identify --json`."""

def generate(
    model: Model,
    out: _Path,
    lang: str = "rust",
    name: Optional[str] = None,
    scalar: str = "f64",
    form: str = "recursive",
) -> List[str]:
    """Writes the generated Rust module (file) or C header and source (directory)."""
