"""The compiled kernel ``nnsmc_pin._core``: whether it imports, and what built it.

The kernel must have been built against the Pinocchio that is installed (the ``pin`` wheel's
libraries carry no version in their names): one that was not is reported as missing, with the
fix, and ``engine="auto"`` then runs the Python engine with one warning.
"""

from __future__ import annotations

import pinocchio as pin
from packaging.version import Version

from nnsmc_pin.user_warnings import warn_user

_IMPORT_ERROR: str | None = None
try:
    from nnsmc_pin import _core  # type: ignore[attr-defined]
except ImportError as e:  # pragma: no cover - a broken build
    _core = None
    _IMPORT_ERROR = f"the compiled kernel nnsmc_pin._core does not import ({e})"
else:
    if Version(_core.pinocchio_version()) != Version(pin.__version__):  # pragma: no cover
        _IMPORT_ERROR = (
            f"the kernel was built against Pinocchio {_core.pinocchio_version()} but pin "
            f"{pin.__version__} is installed; reinstall nnsmc-pin (pip install --force-reinstall .)"
        )
        _core = None
_WARNED = False


def available() -> bool:
    """Whether the compiled kernel imports and matches the installed Pinocchio."""
    return _IMPORT_ERROR is None


def kernel_build() -> tuple[str, str]:
    """The Pinocchio version and the compiler the kernel was built with."""
    return _core.pinocchio_version(), _core.compiler()


def warn_unavailable() -> None:
    """Warn once that ``engine="auto"`` falls back to Python because the kernel is missing."""
    global _WARNED
    if _IMPORT_ERROR is not None and not _WARNED:
        _WARNED = True
        warn_user(
            f"nnsmc-pin runs on the Python engine, about 25x slower: {_IMPORT_ERROR}. Reinstall "
            "with a C++ compiler present (pip install .)."
        )
