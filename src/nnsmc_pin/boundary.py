"""The boundary between the two engines: kernel records, and the copier that moves them by name.

A built-in part that the compiled kernel implements declares what the kernel needs as one small
frozen dataclass (or NamedTuple), its *kernel record*, whose class name and field names are those
of a C++ struct of ``src/cpp/nnsmc/`` and of that struct's one field list (``NNSMC_FIELDS``,
``fields.hpp``). The part returns it from its own ``kernel_spec()`` method, so a field is written
once on each side of the physics:

* :func:`kernel_spec_of` asks a part for its record. A part whose class does not define
  ``kernel_spec`` itself, a subclass of a built-in or a user's class, is Python code the kernel
  cannot know: it raises :class:`KernelUnsupported`, and the default engine runs the Python loop.
  A class that defines ``kernel_spec`` itself declares that the kernel's law computes what it
  does: a subclass that changes ``torque`` must not.
* :func:`to_kernel` moves a record into the kernel's struct of the same name, field by field, and
  raises :class:`KernelUnsupported`, naming the field, where the record and the struct disagree on
  a field: a key that the Python engine reads and the kernel does not know is refused, never
  silently ignored.
* :func:`from_kernel` reads a kernel struct back into its record (the adapted states after a run).

A closed set of kinds is a ``std::variant`` in the kernel and, in a record, a field annotated as
the union of the alternatives' records (one small record class per alternative, named as its
struct): the copier moves whichever alternative the field holds. A closed set of plain names is an
:class:`enum.Enum` named as the kernel's enum, whose members cross by name.

This module knows no part and no field; it imports nothing from the engines.
"""

from __future__ import annotations

import dataclasses
import enum
import types
from collections.abc import Callable
from typing import Any, TypeVar, Union, get_args, get_origin, get_type_hints

import numpy as np

from nnsmc_pin.exceptions import KernelUnsupported

R = TypeVar("R")


def is_record(value: object) -> bool:
    """Whether ``value`` is a kernel record: a dataclass instance or a NamedTuple."""
    return (dataclasses.is_dataclass(value) and not isinstance(value, type)) or (
        isinstance(value, tuple) and hasattr(value, "_fields")
    )


def record_fields(record: object) -> tuple[str, ...]:
    """The field names of a record, in declaration order."""
    return _type_fields(type(record))


def kernel_spec_of(part: object, what: str, *args: Any, builtin: str | None = None) -> Any:
    """The kernel record of ``part``, from the ``kernel_spec`` its own class defines.

    Args:
        part: A built-in part (controller, reference, plant, integrator, ...).
        what: How a message names what ``part`` is, e.g. ``"controller"`` or ``"the plant's"``;
            the message reads ``f"{what} {type(part).__name__} is not ..."``.
        *args: Passed to ``kernel_spec`` (e.g. the control period and the number of periods).
        builtin: How the message names the built-in kind, e.g. ``"a built-in controller"``; by
            default "the built-in" and the class it derives from, or "built in".

    Raises:
        KernelUnsupported: ``type(part)`` inherits ``kernel_spec`` (a subclass whose Python code
            may change what the kernel would compute) or has none.
    """
    kind = type(part)
    own = kind.__dict__.get("kernel_spec")
    if own is None:
        parent = next((c for c in kind.__mro__[1:] if "kernel_spec" in c.__dict__), None)
        if parent is not None:
            raise KernelUnsupported(
                f"{what} {kind.__name__} is not {builtin or 'the built-in ' + parent.__name__}: "
                f"it subclasses {parent.__name__}, and its Python code may change what the kernel "
                "computes (compose the built-in class instead of subclassing it, or define its own "
                "kernel_spec if it computes exactly what the built-in does)"
            )
        raise KernelUnsupported(
            f"{what} {kind.__name__} is not {builtin or 'built in'}: it has no kernel twin"
        )
    return own(part, *args)


def to_kernel(record: Any, core: Any, convert: Callable[[Any], Any] | None = None) -> Any:
    """The kernel struct of ``record``, its fields copied by name, nested records included.

    Args:
        record: A kernel record; its class, or the first of its bases that ``core`` has, names
            the struct.
        core: The compiled module (``nnsmc_pin._core``).
        convert: Turns a non-record value that is not a plain number or array into what the
            kernel takes (e.g. a robot model into the kernel's parsed copy), or returns it as is.

    A field whose value is None keeps the struct's default (an empty array, no optional part, or
    a value the kernel does not read for this kind); the record must declare such a field
    optional (``X | None``), so a missing value of any other field is refused, not defaulted.

    Raises:
        KernelUnsupported: No kernel struct of that name, or a field on one side only (named).
    """
    struct = _matching_struct(record, core)
    native = struct()
    optional = _optional_fields(type(record))
    for name in struct.fields:
        value = getattr(record, name)
        if value is None:
            if name not in optional:
                raise KernelUnsupported(
                    f"{type(record).__name__}.{name} is None, but it is not an optional field of "
                    f"the record (declare it 'X | None' if the kernel may keep its default)"
                )
            continue
        value = _value(value, core, convert, f"{type(record).__name__}.{name}")
        if isinstance(value, np.ndarray) and isinstance(getattr(native, name), list):
            value = value.tolist()  # a std::vector field
        setattr(native, name, value)
    return native


def from_kernel(native: Any, record_type: type[R]) -> R:
    """The record of type ``record_type`` holding the kernel struct ``native``'s fields.

    Arrays are copied out of the kernel's memory.

    Raises:
        KernelUnsupported: The two disagree on a field (named).
    """
    mine = _type_fields(record_type)
    theirs = tuple(type(native).fields)
    if set(mine) != set(theirs):
        raise KernelUnsupported(
            f"the kernel's {type(native).__name__} has the fields {theirs}, but "
            f"{record_type.__name__} has {mine}: rebuild the kernel (pip install .)"
        )
    values = {name: getattr(native, name) for name in mine}
    return record_type(**{k: np.array(v) if isinstance(v, np.ndarray) else v for k, v in values.items()})


def _type_fields(kind: type) -> tuple[str, ...]:
    """The field names of a record type, a dataclass or a NamedTuple."""
    if issubclass(kind, tuple):
        return tuple(kind._fields)  # type: ignore[attr-defined]
    return tuple(f.name for f in dataclasses.fields(kind))  # type: ignore[arg-type]


_OPTIONAL: dict[type, frozenset[str]] = {}
"""The optional fields of each record type, read once (every run converts its records)."""


def _optional_fields(kind: type) -> frozenset[str]:
    """The fields whose annotation admits None (``X | None``)."""
    if kind not in _OPTIONAL:
        _OPTIONAL[kind] = frozenset(
            name
            for name, hint in get_type_hints(kind).items()
            if get_origin(hint) in (Union, types.UnionType) and type(None) in get_args(hint)
        )
    return _OPTIONAL[kind]


def _matching_struct(record: Any, core: Any) -> Any:
    """The kernel struct of ``record``'s name, once its fields are known to be the record's."""
    struct = _struct_of(type(record), core)
    mine, theirs = record_fields(record), tuple(struct.fields)
    extra = [name for name in mine if name not in theirs]
    missing = [name for name in theirs if name not in mine]
    if extra or missing:
        name = type(record).__name__
        what = "; ".join(
            part
            for part in (
                extra and f"field {', '.join(extra)} of {name} is not in the kernel's {struct.__name__}",
                missing
                and f"the kernel's field {', '.join(missing)} of {struct.__name__} is not in {name}",
            )
            if part
        )
        raise KernelUnsupported(
            f"{what} (the kernel does not implement this part as declared; to run it natively, "
            "declare the field on both sides, see CONTRIBUTING.md)"
        )
    return struct


def _enum_member(value: enum.Enum, core: Any, where: str) -> Any:
    """The member of the kernel's enum of ``value``'s class name that has ``value``'s name."""
    kind = type(value).__name__
    native = getattr(core, kind, None)
    members = getattr(native, "__members__", None)
    if members is None:
        raise KernelUnsupported(f"{where} is a {kind}, which has no enum of that name in the kernel")
    if value.name not in members:
        raise KernelUnsupported(
            f"{where} is {kind}.{value.name}, which the kernel's {kind} does not have "
            f"(it has {', '.join(members)})"
        )
    return members[value.name]


def _struct_of(kind: type, core: Any) -> Any:
    for base in kind.__mro__:
        struct = getattr(core, base.__name__, None)
        if struct is not None and hasattr(struct, "fields"):
            return struct
    raise KernelUnsupported(f"{kind.__name__} has no struct of that name in the kernel")


def _value(value: Any, core: Any, convert: Callable[[Any], Any] | None, where: str) -> Any:
    if is_record(value):
        return to_kernel(value, core, convert)
    if isinstance(value, enum.Enum):
        return _enum_member(value, core, where)
    if isinstance(value, (bool, int, float, str, np.ndarray, np.generic)):
        return value
    if isinstance(value, (list, tuple)):
        return [_value(item, core, convert, where) for item in value]
    if convert is not None:
        return convert(value)
    raise KernelUnsupported(f"{where} holds a {type(value).__name__}, which the kernel cannot take")
