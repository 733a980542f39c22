"""What identifies a sweep's run: stable digests of its parameters and context, and its noise seed.

Every run gets a stable id: a hash of its parameters and of the sweep's context (scenario, duration,
controller gains, measurement options), so a changed spec never reuses a stale result. The noise
seed of a run is derived from the spec's ``seed`` and the run's parameters *except the controller*:
all controllers at one grid point see the same noise realization (common random numbers), which
makes the per-point comparison of controllers fairer. The hydraulic factors enter the id and the
seed only when they differ from 1, so the runs of a torque-source sweep keep the ids (and the saved
results) they had before those axes existed.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from nnsmc_pin.plant.payload import PayloadSchedule
from nnsmc_pin.sweep.axes import HYDRAULIC_AXES
from nnsmc_pin.trajectory import SplineReference


def identity_fields(fields: dict[str, Any]) -> dict[str, Any]:
    """``fields`` without the hydraulic factors at 1: what ids and seeds hash.

    Torque-source runs thereby keep the ids and noise seeds they had before the hydraulic axes.
    """
    return {k: v for k, v in fields.items() if not (k in HYDRAULIC_AXES and v == 1.0)}


def digest(payload: object, length: int = 16) -> str:
    """The first ``length`` hex digits of the SHA-256 of ``payload`` as canonical JSON."""
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=jsonable)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:length]


def reference_fields(reference: object) -> dict[str, object]:
    """What defines a reference, for the digest: a sinusoid's constants, a spline's arrays' hash."""
    if isinstance(reference, SplineReference):
        arrays = reference.breaks.tobytes() + reference.coefficients.tobytes()
        return {"spline": hashlib.sha256(arrays).hexdigest(), "shape": reference.coefficients.shape}
    return {key: getattr(reference, key) for key in ("offset", "amplitude", "period", "phase")}


def payload_fields(payload: PayloadSchedule) -> dict[str, object]:
    """What defines a payload profile, for the digest."""
    return {
        "times": payload.times,
        "masses": payload.masses,
        "interpolation": payload.interpolation,
        "offset": payload.offset,
        "frame": payload.frame,
        "inertia": payload.inertia,
    }


def jsonable(value: object) -> object:
    """``value`` (an array, a NumPy scalar, a path) as a JSON value; for ``json.dumps(default=)``."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serializable: {value!r}")


def derive_seed(master: int, point: dict[str, float], replicate: int, context: str) -> int:
    """The noise seed of a run, from the master seed, its grid point, replicate and context.

    The controller is left out: all controllers at one grid point see the same noise.
    """
    # SHA-256, not hash(): Python's string hashing is salted per process.
    hexdigest = digest(
        {"seed": master, "point": identity_fields(point), "replicate": replicate, "context": context}
    )
    return int(hexdigest[:15], 16)
