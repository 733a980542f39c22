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
            does not adapt), or one of its fields has another shape than the law's, or is not
            finite.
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
