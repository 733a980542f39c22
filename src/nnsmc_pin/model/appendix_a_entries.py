"""Appendix A's entries of M, C and G: each as printed and corrected, as text and as a function.

Entries are functions of ``(params, q, v)`` in the paper's notation ``s_i = sin q_i``,
``c_ij = cos(q_i + q_j)``; ``theta_i`` in the print means ``q_i``. Why the corrected entries are the
ones they are, and what the printed C is, is :mod:`nnsmc_pin.model.appendix_a`'s docstring.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.model.params import ManipulatorParams

EntryFn = Callable[[ManipulatorParams, NDArray[np.float64], NDArray[np.float64]], float]


@dataclass(frozen=True)
class Terms:
    """Trigonometric shorthands of Appendix A at one configuration."""

    s2: float
    c2: float
    s3: float
    c3: float
    s23: float
    c23: float

    @classmethod
    def at(cls, q: NDArray[np.float64]) -> Terms:
        """Evaluate the shorthands at configuration ``q`` [rad]."""
        return cls(
            np.sin(q[1]),
            np.cos(q[1]),
            np.sin(q[2]),
            np.cos(q[2]),
            np.sin(q[1] + q[2]),
            np.cos(q[1] + q[2]),
        )


def _coefficients(p: ManipulatorParams) -> tuple[float, float, float]:
    """``a = m3 l3^2``, ``b = m3 l2 l3``, ``c = (m2 + m3) l2^2`` [kg m^2]."""
    return p.m3 * p.l3**2, p.m3 * p.l2 * p.l3, (p.m2 + p.m3) * p.l2**2


# Corrected entries (Christoffel form). ``v`` is qdot.
def _m11(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    a, b, c = _coefficients(p)
    t = Terms.at(q)
    return a * t.s23**2 + 2 * b * t.s2 * t.s23 + c * t.s2**2


def _m22(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    a, b, c = _coefficients(p)
    return c + 2 * b * np.cos(q[2]) + a


def _m23(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    a, b, _ = _coefficients(p)
    return a + b * np.cos(q[2])


def _m33(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    return p.m3 * p.l3**2


def _g2(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    t = Terms.at(q)
    return -p.m3 * p.gravity * p.l3 * t.s23 - (p.m2 + p.m3) * p.gravity * p.l2 * t.s2


def _g3(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    return -p.m3 * p.gravity * p.l3 * np.sin(q[1] + q[2])


def _c11(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    a, b, c = _coefficients(p)
    t = Terms.at(q)
    return (
        a * t.s23 * t.c23 * (v[1] + v[2])
        + c * t.s2 * t.c2 * v[1]
        + b * (t.c2 * t.s23 * v[1] + t.s2 * t.c23 * (v[1] + v[2]))
    )


def _c12(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    a, b, c = _coefficients(p)
    t = Terms.at(q)
    return (a * t.s23 * t.c23 + c * t.s2 * t.c2 + b * np.sin(2 * q[1] + q[2])) * v[0]


def _c13(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    t = Terms.at(q)
    return (
        p.m3
        * p.l3
        * v[0]
        * (2 * p.l3 * t.s23 * t.c23 - p.l2 * t.s3 + p.l2 * t.s23 * t.c2 + p.l2 * t.s2 * t.c23)
        / 2
    )


def _c21(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    a, b, c = _coefficients(p)
    t = Terms.at(q)
    return (
        -a * t.s23 * t.c23 * v[0]
        - b * t.s2 * t.c23 * v[0]
        - c * t.s2 * t.c2 * v[0]
        - b * t.c2 * t.s23 * v[0]
    )


def _c22(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    _, b, _ = _coefficients(p)
    return -b * np.sin(q[2]) * v[2]


def _c23(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    _, b, _ = _coefficients(p)
    return -b * np.sin(q[2]) * (v[1] + v[2])


def _c31(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    return -_c13(p, q, v)


def _c32(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    _, b, _ = _coefficients(p)
    return b * np.sin(q[2]) * v[1]


def _zero(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    return 0.0


# Printed entries that differ from the corrected ones, evaluated as legible.
def _printed_m22(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    a, b, c = _coefficients(p)
    return c + 2 * b * np.sin(q[1] + q[2]) + a


def _printed_g3_first(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    return _g2(p, q, v)


def _printed_c11(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    a, b, c = _coefficients(p)
    t = Terms.at(q)
    return (
        a * t.s23 * t.c23 * v[0]
        + c * t.s2 * t.c2 * v[1]
        + b * (t.s2 * t.c23 * v[1] + t.c2 * t.s23 * (v[1] + v[2]))
    )


def _printed_c12(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    a, b, c = _coefficients(p)
    t = Terms.at(q)
    s22 = np.sin(2 * q[1])  # the paper's own notation: s_ij = sin(q_i + q_j)
    return (a * t.s23 * t.c23 + c * s22 * t.c2 + b * np.sin(2 * q[1] + q[2])) * v[0]


def _printed_c13(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    t = Terms.at(q)
    return (
        p.m3
        * p.l3
        * v[0]
        * (2 * p.l3 * t.s23 * t.c23 - p.l2 * t.s3 + p.l2 * t.s23 * t.c2 + p.l2 * t.s2 * t.c2)
        / 2
    )


def _printed_c23(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    _, b, _ = _coefficients(p)
    return -b * np.sin(q[2]) * v[2]


def _printed_c31(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    t = Terms.at(q)
    s22 = np.sin(2 * q[1])
    return (
        -p.m3
        * p.l3
        * v[0]
        * (2 * p.l3 * t.s23 * t.c23 - p.l2 * t.s3 + p.l2 * t.s23 * t.c2 + p.l2 * s22 * t.c2)
        / 2
    )


def _printed_c32(p: ManipulatorParams, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    return p.m3 * p.l3 * np.sin(q[2]) * v[1]


@dataclass(frozen=True)
class AppendixEntry:
    """One entry of Appendix A.

    Attributes:
        name: Entry name, e.g. ``"C23"``.
        printed: The printed expression, as legible in our copy.
        corrected: The corrected expression.
        corrected_value: The corrected entry as a function of ``(params, q, v)``.
        printed_value: The printed entry as a function of ``(params, q, v)``, or None where the print
            cannot be evaluated (an undefined symbol, an omitted entry).
    """

    name: str
    printed: str
    corrected: str
    corrected_value: EntryFn
    printed_value: EntryFn | None

    @property
    def correct_as_printed(self) -> bool:
        """Whether the printed text is the corrected one."""
        return self.printed == self.corrected


def _same(name: str, text: str, fn: EntryFn) -> AppendixEntry:
    return AppendixEntry(name, text, text, fn, fn)


_C13_TEXT = "m3 l3 qdot1 (2 l3 s23 c23 - l2 s3 + l2 s23 c2 + l2 s2 c23)/2"
_C21_TEXT = (
    "-m3 l3^2 s23 c23 qdot1 - m3 l2 l3 s2 c23 qdot1 - (m2+m3) l2^2 s2 c2 qdot1 - m3 l2 l3 c2 s23 qdot1"
)

ENTRIES: tuple[AppendixEntry, ...] = (
    AppendixEntry(
        "m11",
        "m3 l3^2 s23^2 + 2 m3 l2 l3 s25 s23 + (m2+m3) l2^2 s2^2",
        "m3 l3^2 s23^2 + 2 m3 l2 l3 s2 s23 + (m2+m3) l2^2 s2^2",
        _m11,
        None,
    ),
    _same("m12", "0", _zero),
    _same("m13", "0", _zero),
    _same("m21", "0", _zero),
    AppendixEntry(
        "m22",
        "(m2+m3) l2^2 + 2 m3 l2 l3 s23 + m3 l3^2",
        "(m2+m3) l2^2 + 2 m3 l2 l3 c3 + m3 l3^2",
        _m22,
        _printed_m22,
    ),
    _same("m23", "m3 l3^2 + m3 l2 l3 c3", _m23),
    _same("m31", "0", _zero),
    _same("m32", "m3 l3^2 + m3 l2 l3 c3", _m23),
    _same("m33", "m3 l3^2", _m33),
    _same("g1", "0", _zero),
    _same("g2", "-m3 g l3 s23 - (m2+m3) g l2 s2", _g2),
    AppendixEntry(
        "g3 (first line)",
        "-m3 g l3 s23 - (m2+m3) g l2 s2",
        "-m3 g l3 s23",
        _g3,
        _printed_g3_first,
    ),
    _same("g3", "-m3 g l3 s23", _g3),
    AppendixEntry(
        "C11",
        "m3 l3^2 s23 c23 qdot1 + (m2+m3) l2^2 s2 c2 qdot2 "
        "+ m3 l2 l3 [s2 c23 qdot2 + c2 s23 (qdot2 + qdot3)]",
        "m3 l3^2 s23 c23 (qdot2 + qdot3) + (m2+m3) l2^2 s2 c2 qdot2 "
        "+ m3 l2 l3 [c2 s23 qdot2 + s2 c23 (qdot2 + qdot3)]",
        _c11,
        _printed_c11,
    ),
    AppendixEntry(
        "C12",
        "m3 l3^2 s23 c23 qdot1 + (m2+m3) l2^2 s22 c2 qdot1 + m3 l2 l3 s223 qdot1",
        "m3 l3^2 s23 c23 qdot1 + (m2+m3) l2^2 s2 c2 qdot1 + m3 l2 l3 s223 qdot1",
        _c12,
        _printed_c12,
    ),
    AppendixEntry(
        "C13",
        "m3 l3 qdot1 (2 l3 s23 c23 - l2 s3 + l2 s23 c2 + l2 s2 c2)/2",
        _C13_TEXT,
        _c13,
        _printed_c13,
    ),
    _same("C21", _C21_TEXT, _c21),
    AppendixEntry("C22", "(not printed)", "-m3 l2 l3 s3 qdot3", _c22, None),
    AppendixEntry("C23", "-m3 l2 l3 s3 qdot3", "-m3 l2 l3 s3 (qdot2 + qdot3)", _c23, _printed_c23),
    AppendixEntry(
        "C31",
        "-m3 l3 qdot1 (2 l3 s23 c23 - l2 s3 + l2 s23 c2 + l2 s22 c2)/2",
        "-" + _C13_TEXT,
        _c31,
        _printed_c31,
    ),
    AppendixEntry("C32", "m3 l3 s3 qdot2", "m3 l2 l3 s3 qdot2", _c32, _printed_c32),
    _same("C33", "0", _zero),
)
"""Every entry of M, G and C in Appendix A, in print order."""

_BY_NAME = {entry.name: entry for entry in ENTRIES}


def entry(name: str) -> AppendixEntry:
    """Look up an Appendix A entry by name, e.g. ``"C23"``."""
    return _BY_NAME[name]
