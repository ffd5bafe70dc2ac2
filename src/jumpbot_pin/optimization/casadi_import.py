"""The one import of CasADi (an optional dependency, ``pip install jumpbot-pin[optimize]``), version-guarded.

CasADi's wheel carries IPOPT 3.14.19 and MUMPS: the solver's iterates, and so the plans, depend on them, so
the version is pinned exactly (``CASADI_VERSION``) and checked here and by the tests.
"""

from __future__ import annotations

from ..errors import OptimizerUnavailableError

__all__ = ["CASADI_VERSION", "ca"]

#: The CasADi release the optimiser is built and tested with (IPOPT 3.14.19 + MUMPS inside its wheel).
CASADI_VERSION = "3.8.2"

try:
    import casadi as ca
except ImportError as exc:  # pragma: no cover - depends on the installation
    raise OptimizerUnavailableError(
        f"the optimiser needs casadi=={CASADI_VERSION}: pip install 'jumpbot-pin[optimize]' ({exc})"
    ) from exc

if ca.__version__ != CASADI_VERSION:  # pragma: no cover - depends on the installation
    raise OptimizerUnavailableError(
        f"the optimiser is pinned to casadi=={CASADI_VERSION}, found {ca.__version__}: "
        "pip install 'jumpbot-pin[optimize]'"
    )

ca.GlobalOptions.setNumpyMode(-1)  # numpy functions on CasADi values: the legacy, silent behaviour
