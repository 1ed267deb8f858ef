"""mpc3_c — MPC³ (model predictive control via Chebyshev collocation) from Python.

A thin, checked layer over the C API of libmpc3_c (``mpc3.h``) through cffi's ABI mode. numpy in and
out; every array reaching C is a contiguous float64 buffer checked for shape and finiteness here.

Invalid arguments raise ``TypeError`` or ``ValueError`` naming the argument; solver failures
(infeasible, iteration limit, stalled, numerical) are reported in the result's ``status`` and
leave the object usable.

>>> import mpc3_c
>>> ctl = mpc3_c.Controller(3, 1, horizon=2.0, u_min=-0.3, u_max=0.3)   # doctest: +SKIP
>>> ctl.step([1.0], [0.0], [0.0]).control                              # doctest: +SKIP
"""

from ._core import (
    Controller,
    DiscreteMpc,
    DiscreteStepResult,
    QpData,
    QpResult,
    QpSolver,
    StepResult,
    max_qp_rows,
    max_qp_variables,
    operators,
    supported_discrete_sizes,
    supported_sizes,
)
from ._ffi import LibraryNotFoundError, header_path, library_path
from ._keepout import Polytope, ScaleFactorResult, scale_factor
from ._options import Options, Status

__version__ = "0.1.0"

__all__ = [
    "Controller",
    "DiscreteMpc",
    "DiscreteStepResult",
    "LibraryNotFoundError",
    "Options",
    "Polytope",
    "QpData",
    "QpResult",
    "QpSolver",
    "ScaleFactorResult",
    "Status",
    "StepResult",
    "header_path",
    "library_path",
    "max_qp_rows",
    "max_qp_variables",
    "operators",
    "scale_factor",
    "supported_discrete_sizes",
    "supported_sizes",
]
