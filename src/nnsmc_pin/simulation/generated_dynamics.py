"""Generated dynamics: Pinocchio's algorithms written as C for one model, compiled once, cached.

The native engine evaluates the rigid-body terms of a run (the plant's ``aba``, the controllers'
two-``rnea`` computed torque, ``M``, ``M^-1``, the Coriolis matrix, gravity and the regressor) either
by Pinocchio's generic algorithms or by code generated from those same algorithms for the loaded
model: the generator (``src/cpp/codegen.cpp``, module ``nnsmc_pin._codegen``) runs them once on
``casadi::SX`` and CasADi writes the recorded operations as plain C, which this module compiles with
the C compiler that built the package. The generated code is Pinocchio's algorithm unrolled for one
model, equal to it to rounding (``tests/test_generated_dynamics.py``: 1e-12 relative).

The bodies' inertial parameters are inputs of the generated functions (10 per body), so payloads,
ramps and ``[nominal]`` mass scales share one library; joint types and placements, gravity and
armature are constants of the code, so a ``[nominal]`` length scale is another structure.

The generator instantiates Pinocchio's algorithms for the 1-DoF revolute and prismatic joints only
(:func:`joint_kinds`; ``src/cpp/codegen/joint_collection.hpp``), which keeps the package's build
within a laptop's memory; a model with another joint (a helical one, say) gets a
:class:`~nnsmc_pin.exceptions.GeneratedDynamicsError` that names it, and its runs call Pinocchio's
generic algorithms.

Libraries are cached in :func:`cache_folder` under a key of the model's structure, the generator's
format, CasADi, Pinocchio and the compiler. A library is written under a temporary name and renamed
into place, so processes that generate at once do not collide. Beside each library a record
(``<key>.json``) holds its key, size and SHA-256, checked before the library is loaded
(:func:`check_library`): one that does not match it, does not load or does not carry its key is
rebuilt with one warning, never loaded; an unwritable cache folder is bypassed (the library is built in a
temporary folder for this process) with one warning.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import tempfile
from enum import Enum
from pathlib import Path
from typing import Any

import pinocchio as pin

from nnsmc_pin.exceptions import GeneratedDynamicsError
from nnsmc_pin.simulation.hints import PINOCCHIO_DYNAMICS
from nnsmc_pin.user_warnings import warn_user


class RigidBodyTerms(Enum):
    """The closed set of a run's rigid-body terms, named as the kernel's ``RigidBodyTerms``.

    Each member's value is its name in :func:`simulate`'s ``dynamics``: Pinocchio's algorithms
    generated for the model, or its generic algorithms.
    """

    GENERATED = "generated"
    PINOCCHIO = "pinocchio"


DYNAMICS = tuple(member.value for member in RigidBodyTerms)
"""Names of the rigid-body evaluations: generated code, or Pinocchio's generic algorithms."""

FORMAT = 1
"""Version of the generated functions (codegen.cpp): part of every key, raised when they change."""

_KEY_FUNCTION = 'const char* nnsmc_generated_key(void) {{ return "{key}"; }}\n'
_WARNED: set[str] = set()
_LOADED: dict[str, Any] = {}  # structure key -> the library loaded in this process

try:
    from nnsmc_pin import _codegen  # type: ignore[attr-defined]
except ImportError as e:  # pragma: no cover - a build without the generator
    _codegen = None
    _IMPORT_ERROR: str | None = f"the generator nnsmc_pin._codegen does not import ({e})"
else:
    _IMPORT_ERROR = None


def cache_folder() -> Path:
    """Where compiled libraries are kept: ``$NNSMC_PIN_CACHE``, else the user's cache folder.

    The user's cache folder is ``$XDG_CACHE_HOME/nnsmc-pin/generated``, by default
    ``~/.cache/nnsmc-pin/generated``.
    """
    explicit = os.environ.get("NNSMC_PIN_CACHE")
    if explicit:
        return Path(explicit).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "nnsmc-pin" / "generated"


def compiler() -> str:
    """The C compiler for the generated code: the package's own, else ``cc`` on the PATH.

    Raises:
        GeneratedDynamicsError: The generator is missing, or no C compiler is found.
    """
    _require_generator()
    recorded = _codegen.c_compiler()
    if recorded and Path(recorded).is_file():
        return str(recorded)
    found = shutil.which("cc") or shutil.which("gcc")
    if found is None:
        raise GeneratedDynamicsError(
            f"No C compiler for the generated dynamics: {recorded!r}, which built the package, "
            f"is gone and there is no cc on the PATH. Install one, or use {PINOCCHIO_DYNAMICS}."
        )
    return found


def joint_kinds() -> tuple[str, ...]:
    """The joint types the generator covers, by Pinocchio's short names (``JointModelRZ``, ...).

    Raises:
        GeneratedDynamicsError: The generator is missing.
    """
    _require_generator()
    return tuple(_codegen.joint_kinds())


def structure(model: pin.Model) -> dict[str, list[Any]]:
    """What the generated code holds of ``model`` as constants, as the generator takes it.

    Per joint its parent, type, axis (read by the unaligned types only) and placement in its
    parent (rotation row by row, translation); the armature; the gravity, linear then angular.

    Raises:
        GeneratedDynamicsError: A joint's type is not one of :func:`joint_kinds`.
    """
    covered = joint_kinds()
    out: dict[str, list[Any]] = {
        key: [] for key in ("parents", "kinds", "axes", "rotations", "translations")
    }
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kind = joint.shortname()
        if kind not in covered:
            raise GeneratedDynamicsError(
                f"Model {model.name!r}: joint {model.names[j]!r} is of type {kind}, which the generated "
                f"dynamics do not cover (only {', '.join(covered)}); use {PINOCCHIO_DYNAMICS} for it."
            )
        axis = getattr(joint.extract(), "axis", None)
        placement = model.jointPlacements[j]
        out["parents"].append(int(model.parents[j]))
        out["kinds"].append(kind)
        out["axes"].extend([0.0, 0.0, 0.0] if axis is None else [float(x) for x in axis])
        out["rotations"].extend(float(x) for x in placement.rotation.reshape(-1))
        out["translations"].extend(float(x) for x in placement.translation)
    out["armature"] = [float(x) for x in model.armature]
    out["gravity"] = [float(x) for x in (*model.gravity.linear, *model.gravity.angular)]
    return out


def structure_key(model: pin.Model) -> str:
    """The key of everything in ``model`` that the generated code holds as constants.

    That is the model without its bodies' inertias (the code's inputs), with the generator's
    format and the versions of CasADi, Pinocchio and the compiler.
    """
    _require_generator()
    bare = pin.Model(model)
    for joint in range(bare.njoints):
        bare.inertias[joint] = pin.Inertia.Zero()
    text = "\n".join(
        [
            str(FORMAT),
            _codegen.casadi_version(),
            pin.__version__,
            _codegen.c_compiler(),
            bare.saveToString(),
        ]
    )
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def load(native: Any, model: pin.Model) -> None:
    """Make the kernel's model ``native`` (of ``model``) evaluate by its generated library.

    Generates and compiles the library on the first use of a structure, and reuses it after: from
    the cache folder in a new process, from memory in this one.

    Raises:
        GeneratedDynamicsError: The library cannot be generated, compiled or loaded.
    """
    key = structure_key(model)
    structure(model)  # a joint the generator does not cover is refused before the cache is read
    library = _LOADED.get(key)
    if library is None:
        library = _LOADED[key] = _library(model, key)
    native.use_generated(library)


def _library(model: pin.Model, key: str) -> Any:
    """The loaded library of ``model``'s structure: from the cache, else built into it."""
    folder = cache_folder()
    cached = folder / f"{key}.so"
    if cached.is_file():
        try:
            check_library(cached, key)
            return _open(cached, key)
        except GeneratedDynamicsError as e:
            _warn_once("stale", f"Rebuilding the generated dynamics {cached}: {e}")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        return _open(_build(model, key, folder), key)
    except OSError as e:
        _warn_once(
            "cache",
            f"The cache folder {folder} is not writable ({e.strerror}): the generated dynamics are "
            "built anew in a temporary folder by each process. Set NNSMC_PIN_CACHE to a writable "
            "folder.",
        )
    with tempfile.TemporaryDirectory(prefix="nnsmc-pin-generated-") as scratch:
        return _open(_build(model, key, Path(scratch)), key)  # a loaded library outlives its file


def _build(model: pin.Model, key: str, folder: Path) -> Path:
    """Generate and compile the library of ``model`` as ``folder/<key>.so``; return its path.

    Raises:
        OSError: ``folder`` is not writable.
        GeneratedDynamicsError: Generation or compilation failed.
    """
    cc = compiler()
    build = Path(tempfile.mkdtemp(prefix=".build-", dir=folder))
    try:
        try:
            _codegen.generate(**structure(model), folder=str(build), name="dynamics.c")
        except (RuntimeError, ValueError) as e:
            raise GeneratedDynamicsError(
                f"Generating the dynamics of model {model.name!r} failed ({e}); use "
                f"{PINOCCHIO_DYNAMICS} for it."
            ) from e
        source = build / "dynamics.c"
        with source.open("a", encoding="ascii") as out:
            out.write(_KEY_FUNCTION.format(key=key))
        built = build / "dynamics.so"
        command = [cc, "-O2", "-fPIC", "-shared", "-ffp-contract=off", str(source), "-o", str(built)]
        done = subprocess.run(command, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise GeneratedDynamicsError(
                f"Compiling the generated dynamics of {model.name!r} failed ({' '.join(command)}): "
                f"{done.stderr.strip()[-400:]}. Use {PINOCCHIO_DYNAMICS}."
            )
        library = folder / f"{key}.so"
        record = build / "dynamics.json"
        record.write_text(json.dumps(_fingerprint(built, key)), encoding="ascii")
        # Each whole or not at all, whoever renames last; a library read between the two renames
        # does not match its record and is rebuilt, never loaded.
        os.replace(built, library)
        os.replace(record, _record_path(library))
        return library
    finally:
        shutil.rmtree(build, ignore_errors=True)


def check_library(path: Path, key: str) -> None:
    """Check a cached library against the record written beside it when it was built.

    Its size and SHA-256 and the structure key must be the record's: a truncated or overwritten
    file would otherwise be mapped by the loader, and a truncated one kills the process with a bus
    error at its first call.

    Raises:
        GeneratedDynamicsError: The record is missing or unreadable, or the file is not the one
            it describes.
    """
    record_path = _record_path(path)
    try:
        record = json.loads(record_path.read_text(encoding="ascii"))
        expected = {name: record[name] for name in ("key", "size", "sha256")}
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise GeneratedDynamicsError(
            f"its record {record_path.name} is missing or unreadable ({e})"
        ) from e
    try:
        actual = _fingerprint(path, key)
    except OSError as e:
        raise GeneratedDynamicsError(f"it cannot be read ({e.strerror})") from e
    for name in ("key", "size", "sha256"):
        if actual[name] != expected[name]:
            raise GeneratedDynamicsError(
                f"its {name} is {actual[name]!r}, its record {record_path.name} says "
                f"{expected[name]!r} (a truncated or overwritten file)"
            )


def _record_path(library: Path) -> Path:
    return library.with_suffix(".json")


def _fingerprint(path: Path, key: str) -> dict[str, Any]:
    content = path.read_bytes()
    return {"key": key, "size": len(content), "sha256": hashlib.sha256(content).hexdigest()}


def _open(path: Path, key: str) -> Any:
    from nnsmc_pin import _core  # type: ignore[attr-defined]

    try:
        return _core.GeneratedLibrary(str(path), key)
    except RuntimeError as e:
        raise GeneratedDynamicsError(str(e)) from e


def _require_generator() -> None:
    if _IMPORT_ERROR is not None:
        raise GeneratedDynamicsError(
            f"No generated dynamics: {_IMPORT_ERROR}. Use {PINOCCHIO_DYNAMICS}."
        )


def _warn_once(kind: str, message: str) -> None:
    if kind not in _WARNED:
        _WARNED.add(kind)
        warn_user(message)
