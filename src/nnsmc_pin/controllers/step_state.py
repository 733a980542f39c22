"""A controller's adapted state as one record, the kernel's ``ControllerState``, and its warm start.

An adapting law declares its state record as the annotation of its ``restore_state(self, state)``
(CONTRIBUTING.md); the values are those of its kernel record (``kernel_spec()``), found by field
name in it and its nested records, which is the state the kernel starts from. A field the law's
kind does not hold (the gradient law's mean square, the model sensitivity's history) is zero, as
the kernel reports it.
"""

from __future__ import annotations

import dataclasses
from typing import Any, get_type_hints

import numpy as np

from nnsmc_pin.boundary import is_record
from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.exceptions import ConfigurationError


def state_record(controller: Controller | type) -> type | None:
    """The state record type of a law (an object or its class); None for one that does not adapt."""
    kind = controller if isinstance(controller, type) else type(controller)
    restore = getattr(kind, "restore_state", None)
    return None if restore is None else get_type_hints(restore).get("state")


def controller_state(controller: Controller) -> Any:
    """The adapted state of ``controller`` as its state record (None for a fixed-gain law)."""
    record = state_record(controller)
    if record is None:
        return None
    found: dict[str, Any] = {}
    _collect(controller.kernel_spec(), found)  # type: ignore[attr-defined]
    nv = controller.robot.nv
    values: dict[str, Any] = {}
    for field in dataclasses.fields(record):
        value = found.get(field.name)
        if field.name == "observed":
            values[field.name] = int(value or 0)
            continue
        shape = (5, nv) if field.name in ("weights", "mean_square") else None
        array = None if value is None else np.array(value, dtype=float)
        if array is None or array.size == 0:
            array = np.zeros(shape or (nv,))
        values[field.name] = array
    return record(**values)


def restore_controller(controller: Controller, state: Any) -> None:
    """Give ``controller`` the adapted ``state`` (a warm start), refused if it does not fit.

    Raises:
        ConfigurationError: ``state`` is not the law's state record (or not None for a law that
            does not adapt), or one of its fields has another shape than the law's, is not
            finite, or is outside the law's bounds (:func:`check_within_bounds`).
    """
    record = state_record(controller)
    name = type(controller).__name__
    if record is None or not isinstance(state, record):
        given = "None" if state is None else type(state).__name__
        expected = "None" if record is None else record.__name__
        if state is None and record is None:
            return
        raise ConfigurationError(
            f"cannot restore a {given} into {name}, whose adapted state is {expected}: restore the "
            "state of the same law (ControllerStep.state() or a run's final state)."
        )
    check_restorable(controller_state(controller), state)
    check_within_bounds(controller, state)
    controller.restore_state(state)  # type: ignore[attr-defined]


def check_restorable(current: Any, state: Any) -> None:
    """Refuse ``state`` unless each field has the shape of ``current``'s (the same law's) and is finite.

    Raises:
        ConfigurationError: The field, its shape and the expected one, or that it is not finite.
    """
    record = type(current)
    for field in dataclasses.fields(record):
        mine, theirs = getattr(current, field.name), getattr(state, field.name)
        if field.name == "observed":
            if theirs not in (0, 1, 2):
                raise ConfigurationError(
                    f"{record.__name__}.observed is {theirs!r}, expected 0, 1 or 2 (samples seen)."
                )
            continue
        array = np.asarray(theirs, dtype=float)
        if array.shape != np.shape(mine):
            raise ConfigurationError(
                f"{record.__name__}.{field.name} has shape {array.shape}, expected "
                f"{np.shape(mine)}: restore a state of this law on this model."
            )
        if not np.isfinite(array).all():
            raise ConfigurationError(
                f"{record.__name__}.{field.name} is not finite: restore a state saved before a fault."
            )


def check_within_bounds(controller: Controller, state: Any) -> None:
    """Refuse a well-shaped ``state`` whose values ``controller`` cannot hold, as the kernel does.

    The NNSMC's weights within the weight box with ``lambda2 > 0`` (``lambda_eqv = lambda1 /
    lambda2``) and a mean square >= 0 (its square root divides the step); the finite-difference
    estimate in ``[0, bound]``; the adaptive SMC's ``alpha`` in ``[min, max]``; each Slotine-Li
    body's mass (every tenth parameter) >= ``min_mass``. The bounds are the law's kernel record's.

    Raises:
        ConfigurationError: The field, the entry, its value and the bound.
    """
    found: dict[str, Any] = {}
    _collect(controller.kernel_spec(), found)  # type: ignore[attr-defined]
    names = {f.name for f in dataclasses.fields(state)}
    rules: list[tuple[str, Any, Any, bool, slice]] = []  # field, low, high, open at low, entries
    every = slice(None)
    if "weights" in names and "lower" in found:
        rules.append(("weights", found["lower"], found["upper"], False, every))
        rules.append(("weights", 0.0, np.inf, True, slice(1, 2)))  # lambda2 > 0
        rules.append(("mean_square", 0.0, np.inf, False, every))
    if "estimate" in names and "bound" in found:
        rules.append(("estimate", 0.0, found["bound"], False, every))
    if "switching_gain" in names and "min_switching_gain" in found:
        alpha = (found["min_switching_gain"], found["max_switching_gain"])
        rules.append(("switching_gain", *alpha, False, every))
    if "parameters" in names and "min_mass" in found:
        rules.append(("parameters", found["min_mass"], np.inf, False, slice(None, None, 10)))
    for field, low, high, open_low, entries in rules:
        whole = np.asarray(getattr(state, field), dtype=float)
        value = whole[entries]
        low, high = (
            np.broadcast_to(np.asarray(b, dtype=float)[entries] if np.ndim(b) else b, value.shape)
            for b in (low, high)
        )
        inside = (value > low if open_low else value >= low) & (value <= high)
        if inside.all():
            continue
        at = tuple(np.argwhere(~inside)[0])
        flat = np.arange(whole.size).reshape(whole.shape)[entries][at]  # the entry in the whole field
        index = tuple(np.unravel_index(int(flat), whole.shape)) + (0,) * (2 - whole.ndim)  # (row, col)
        raise ConfigurationError(
            f"{type(state).__name__}.{field} is {float(value[at])} at {tuple(int(i) for i in index)}, "
            f"outside the law's bounds {'(' if open_low else '['}{float(low[at])}, {float(high[at])}]: "
            "restore a state of this law with these bounds."
        )


def _collect(record: Any, found: dict[str, Any]) -> None:
    """Every field of ``record`` and its nested records by name, the outermost first."""
    nested = []
    for name in _names(record):
        value = getattr(record, name)
        if is_record(value):
            nested.append(value)
        else:
            found.setdefault(name, value)
    for value in nested:
        _collect(value, found)


def _names(record: Any) -> tuple[str, ...]:
    if isinstance(record, tuple) and hasattr(record, "_fields"):
        return tuple(record._fields)
    return tuple(f.name for f in dataclasses.fields(record))
