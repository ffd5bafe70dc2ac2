"""The compiled core: the simulator's hot loop and the jump law in C++ on Pinocchio (``cpp/``, nanobind).

``pip install .`` builds the extension ``jumpbot_pin.compiled._core`` (scikit-build-core, CMake, a C++17
compiler, the ``pin`` wheel's C++ package). Without a compiler the package installs without it and runs on
the Python path, saying so once. The Python implementation is the reference: the compiled one runs the same
algorithms on the same Pinocchio models — Pinocchio's C++ library, and for the ABA of the robot's planar
chains Pinocchio's own ``aba`` code-generated through CasADi (``cpp/planar_aba.hpp``) — and agrees to 1e-9
and below on jumps, drops and perturbed runs (tested).

Engines (``simulate(..., engine=)``, ``run_jump(..., engine=)``, ``jumpbot jump --engine``):

    "auto"      compiled when available, else Python (default; ``JUMPBOT_ENGINE`` overrides it)
    "compiled"  compiled, or :class:`~jumpbot_pin.errors.CompiledCoreUnavailableError`
    "python"    the reference implementation only
"""

from __future__ import annotations

import importlib
import os
import warnings
import zlib

import pinocchio as pin  # (loads libpinocchio_default.so before the extension needs it)

from ..errors import CompiledCoreUnavailableError, InvalidArgumentError

__all__ = ["ENGINES", "available", "core", "model_bytes", "resolve_engine", "unavailable_reason"]

#: the engine names ``engine=`` accepts
ENGINES = ("auto", "compiled", "python")

_reason: str | None = None
try:
    _core = importlib.import_module("._core", __name__)
except ImportError as exc:
    _core = None  # not built (no compiler at install time) or not loadable
    _reason = f"the extension is not built or not loadable ({exc})"
else:
    if _core.PINOCCHIO_VERSION != pin.__version__:
        _reason = (
            f"built against Pinocchio {_core.PINOCCHIO_VERSION}, running with {pin.__version__} "
            "(reinstall jumpbot-pin)"
        )
        _core = None

_told = False


def available() -> bool:
    """Whether the compiled core is built and matches the Pinocchio in use."""
    return _core is not None


def unavailable_reason() -> str | None:
    """Why the compiled core is not available (None when it is)."""
    return _reason


def core():
    """The extension module ``_core``.

    Raises:
        CompiledCoreUnavailableError: it is not built or does not match the Pinocchio in use.
    """
    if _core is None:
        raise CompiledCoreUnavailableError(_reason or "unknown")
    return _core


def model_bytes(model: pin.Model) -> bytes:
    """``model`` in Pinocchio's binary serialisation, as the core's constructors take it.

    The archive ends in a trailer, ``b"JBPM"`` and its CRC-32 (little-endian): the constructors parse only
    archives that arrive as written (Boost's loader can crash on a corrupted one), then check the model's
    structure and joints (else ValueError).

    Raises:
        InvalidArgumentError: ``model`` is not a ``pinocchio.Model``.
    """
    if not isinstance(model, pin.Model):
        raise InvalidArgumentError("model", "expected a pinocchio.Model", model)
    buffer = pin.serialization.StreamBuffer()
    model.saveToBinary(buffer)
    archive = bytes(buffer.tobytes())
    return archive + b"JBPM" + zlib.crc32(archive).to_bytes(4, "little")


def resolve_engine(engine: str | None) -> str:
    """"compiled" or "python" for ``engine`` (None: ``$JUMPBOT_ENGINE`` or "auto").

    "auto" without the compiled core warns once (a ``RuntimeWarning``) and gives "python".

    Raises:
        InvalidArgumentError: not one of :data:`ENGINES` (``argument`` "JUMPBOT_ENGINE" when read there).
        CompiledCoreUnavailableError: "compiled" asked for and not available.
    """
    global _told
    if engine is None:
        engine = os.environ.get("JUMPBOT_ENGINE", "auto") or "auto"
        if engine not in ENGINES:
            raise InvalidArgumentError("JUMPBOT_ENGINE", f"(environment) expected one of {ENGINES}", engine)
    if engine not in ENGINES:
        raise InvalidArgumentError("engine", f"expected one of {ENGINES}", engine)
    if engine == "python":
        return "python"
    if _core is not None:
        return "compiled"
    if engine == "compiled":
        raise CompiledCoreUnavailableError(_reason or "unknown")
    if not _told:
        _told = True
        warnings.warn(f"jumpbot_pin runs on its Python path: {_reason}", RuntimeWarning, stacklevel=3)
    return "python"
