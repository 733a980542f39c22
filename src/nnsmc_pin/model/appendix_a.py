"""The paper's Appendix A: M, C and G as printed, corrected, and the errata between them.

Entries are functions of ``(params, q, v)`` in the paper's notation ``s_i = sin q_i``,
``c_ij = cos(q_i + q_j)``; ``theta_i`` in the print means ``q_i``. The *corrected* entries are the
Christoffel-form factorization (``C_kj = sum_i Gamma_ijk qdot_i``), the one Pinocchio's
``computeCoriolisMatrix`` returns, so they equal Pinocchio's M, C and G for the bundled URDF. The
*printed* entries evaluate the text as legible in our copy; where a reading had to be chosen it is
stated in :data:`ERRATA`.

What the printed C is. Its row 1 and row 3 off-diagonal entries (C12, C13, C31, after the fixes below)
and C21 are Christoffel entries, with ``C13 = -C31`` and ``C12 = -C21``. Row 2 prints no C22 and
``C23 = -m3 l2 l3 s3 qdot3``: with the missing entry taken as ``C22 = -2 m3 l2 l3 s3 qdot3`` that row
is the other common factorization (all of ``-m3 l2 l3 s3 (2 qdot2 qdot3 + qdot3^2)`` assigned by
``qdot3``), which is a valid ``C qdot`` but makes ``Mdot - 2C`` non-skew. Printed C11 is no valid
entry of any factorization: it multiplies ``qdot1`` and so puts a ``qdot1^2`` term into joint 1's
equation, which has none. The printed C, as a whole, neither gives the right ``C(q, qdot) qdot``
nor satisfies the skew-symmetry property used in eq. (10)-(12).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ModelStructureError
from nnsmc_pin.model.params import ManipulatorParams
from nnsmc_pin.validation import finite_array

EntryFn = Callable[[ManipulatorParams, NDArray[np.float64], NDArray[np.float64]], float]
ErratumKind = Literal[
    "wrong expression",
    "undefined symbol",
    "omitted entry",
    "non-Christoffel entry",
    "sign",
    "label",
]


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


@dataclass(frozen=True)
class Erratum:
    """One error in the printed paper.

    Attributes:
        entry: What is wrong, e.g. ``"m22"`` or ``"J_a3, eq. (4)"``.
        as_printed: The printed text.
        corrected: The correct text.
        kind: The kind of error.
        evidence: Why the print is wrong, checked by the test suite against a symbolic derivation.
    """

    entry: str
    as_printed: str
    corrected: str
    kind: ErratumKind
    evidence: str


def _erratum(name: str, kind: ErratumKind, evidence: str) -> Erratum:
    entry = _BY_NAME[name]
    return Erratum(name, entry.printed, entry.corrected, kind, evidence)


ERRATA: tuple[Erratum, ...] = (
    _erratum(
        "m11",
        "undefined symbol",
        "s25 names a q5 that does not exist; with s2 it is sum m r^2 of the two point masses about "
        "the vertical axis, and equals the Lagrangian's M11.",
    ),
    _erratum(
        "m22",
        "wrong expression",
        "s23 must be c3: M22 is m2 |dp2/dq2|^2 + m3 |dp3/dq2|^2 = (m2+m3) l2^2 + m3 l3^2 + "
        "2 m3 l2 l3 cos q3, and cannot depend on q2 (joint 2 is the first joint of the planar "
        "sub-chain). The printed entry even exceeds the true one by 2 m3 l2 l3 at q2 + q3 = 90 deg, "
        "q3 = 90 deg.",
    ),
    _erratum(
        "g3 (first line)",
        "wrong expression",
        "g3 is printed twice; the first line repeats g2. The second line, -m3 g l3 s23, is dV/dq3.",
    ),
    _erratum(
        "C11",
        "wrong expression",
        "Two faults: m3 l3^2 s23 c23 multiplies qdot1 instead of (qdot2 + qdot3), which puts a "
        "qdot1^2 term in joint 1's equation although dM/dq1 = 0; and the m3 l2 l3 bracket swaps "
        "s2 c23 with c2 s23. The Christoffel C11 is (1/2) dm11/dt.",
    ),
    _erratum(
        "C12",
        "wrong expression",
        "s22 by the paper's own notation is sin(2 q2); it must be s2. Christoffel C12 = "
        "(1/2) dm11/dq2 qdot1. The last factor is printed illegibly ('c2823'); we read it as "
        "s223 = sin(2 q2 + q3), the value that is correct.",
    ),
    _erratum(
        "C13",
        "wrong expression",
        "The last term l2 s2 c2 must be l2 s2 c23; then the bracket is 2 l3 s23 c23 + 2 l2 s2 c23 "
        "and C13 = (1/2) dm11/dq3 qdot1.",
    ),
    _erratum(
        "C22",
        "omitted entry",
        "C22 is not printed. Christoffel C22 = (1/2) dm22/dq3 qdot3 = -m3 l2 l3 s3 qdot3. Taken as "
        "zero, row 2 of C qdot lacks -2 m3 l2 l3 s3 qdot2 qdot3.",
    ),
    _erratum(
        "C23",
        "non-Christoffel entry",
        "Printed C23 belongs to the factorization C22 = -2 m3 l2 l3 s3 qdot3, C23 = -m3 l2 l3 s3 "
        "qdot3, which gives the right C qdot but breaks the skew-symmetry of Mdot - 2C that "
        "eq. (10)-(12) rely on. The Christoffel entry is -m3 l2 l3 s3 (qdot2 + qdot3).",
    ),
    _erratum(
        "C31",
        "wrong expression",
        "Same fault as C13: the last term l2 s22 c2 must be l2 s2 c23. C31 = -C13.",
    ),
    _erratum(
        "C32",
        "wrong expression",
        "A factor l2 is missing: the printed entry has units [kg m /s], not [kg m^2 /s]. "
        "Christoffel C32 = -(1/2) dm22/dq3 qdot2 = m3 l2 l3 s3 qdot2.",
    ),
    Erratum(
        "gravity vector label",
        "C^(q) = (g1 g2 g3)^T",
        "G^(q) = (g1 g2 g3)^T",
        "label",
        "The gravity vector is labelled with the Coriolis matrix's symbol C^; eq. (2) calls it G^.",
    ),
    Erratum(
        "J_a3, eq. (4)",
        "J_a3 = d1 d2 sin(pi - q3) / sqrt(d1^2 + d2^2 - 2 d1 d2 cos(pi - q3))",
        "J_a3 = -d1 d2 sin(pi - q3) / sqrt(d1^2 + d2^2 - 2 d1 d2 cos(pi - q3))",
        "sign",
        "d/dq3 of eq. (3) carries a minus sign: d/dq3 cos(pi - q3) = sin(pi - q3). On the stroke "
        "the printed J_a3 is the magnitude |dd3/dq3|; the piston retracts as q3 grows.",
    ),
)
"""The errata of Appendix A and eq. (4), as data."""


def entry(name: str) -> AppendixEntry:
    """Look up an Appendix A entry by name, e.g. ``"C23"``."""
    return _BY_NAME[name]


def _assemble(
    names: tuple[str, ...],
    shape: tuple[int, ...],
    p: ManipulatorParams,
    q: ArrayLike,
    v: ArrayLike,
    printed: bool,
) -> NDArray[np.float64]:
    q = finite_array(q, "q", (3,))
    v = finite_array(v, "v", (3,))
    values = []
    for name in names:
        item = _BY_NAME[name]
        fn = item.corrected_value
        if printed:
            if item.printed_value is None and name != "C22":
                raise ModelStructureError(
                    f"Appendix A entry {name} cannot be evaluated as printed (it prints an "
                    "undefined symbol); use the corrected entry."
                )
            fn = item.printed_value or _zero  # the omitted C22 counts as zero
        values.append(fn(p, q, v))
    return np.array(values, dtype=float).reshape(shape)


_M_NAMES = ("m11", "m12", "m13", "m21", "m22", "m23", "m31", "m32", "m33")
_C_NAMES = ("C11", "C12", "C13", "C21", "C22", "C23", "C31", "C32", "C33")
_G_NAMES = ("g1", "g2", "g3")


def mass_matrix(params: ManipulatorParams, q: ArrayLike) -> NDArray[np.float64]:
    """Corrected Appendix A inertia matrix M(q) [kg m^2]. Shape (3, 3)."""
    return _assemble(_M_NAMES, (3, 3), params, q, np.zeros(3), printed=False)


def coriolis_matrix(params: ManipulatorParams, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
    """Corrected Appendix A Coriolis matrix C(q, qdot), Christoffel form. Shape (3, 3)."""
    return _assemble(_C_NAMES, (3, 3), params, q, v, printed=False)


def gravity(params: ManipulatorParams, q: ArrayLike) -> NDArray[np.float64]:
    """Corrected Appendix A gravity vector G(q) [N m]. Shape (3,)."""
    return _assemble(_G_NAMES, (3,), params, q, np.zeros(3), printed=False)


def printed_coriolis_matrix(
    params: ManipulatorParams, q: ArrayLike, v: ArrayLike
) -> NDArray[np.float64]:
    """Appendix A's C(q, qdot) as printed, with the omitted C22 taken as zero. Shape (3, 3)."""
    return _assemble(_C_NAMES, (3, 3), params, q, v, printed=True)
