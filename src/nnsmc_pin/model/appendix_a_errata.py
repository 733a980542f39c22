"""The errata of Appendix A and eq. (4), as data: what is printed, what is correct, and why."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from nnsmc_pin.model.appendix_a_entries import entry

ErratumKind = Literal[
    "wrong expression",
    "undefined symbol",
    "omitted entry",
    "non-Christoffel entry",
    "sign",
    "label",
]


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
    found = entry(name)
    return Erratum(name, found.printed, found.corrected, kind, evidence)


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
