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

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ModelStructureError
from nnsmc_pin.model.appendix_a_entries import (
    ENTRIES,
    AppendixEntry,
    EntryFn,
    Terms,
    entry,
)
from nnsmc_pin.model.appendix_a_errata import ERRATA, Erratum, ErratumKind
from nnsmc_pin.model.params import ManipulatorParams
from nnsmc_pin.validation import finite_array

__all__ = [
    "ENTRIES",
    "ERRATA",
    "AppendixEntry",
    "EntryFn",
    "Erratum",
    "ErratumKind",
    "Terms",
    "coriolis_matrix",
    "entry",
    "gravity",
    "mass_matrix",
    "printed_coriolis_matrix",
]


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
        item = entry(name)
        fn: EntryFn | None = item.corrected_value
        if printed:
            if item.printed_value is None and name != "C22":
                raise ModelStructureError(
                    f"Appendix A entry {name} cannot be evaluated as printed (it prints an "
                    "undefined symbol); use the corrected entry."
                )
            fn = item.printed_value  # None only for the omitted C22, which counts as zero
        values.append(0.0 if fn is None else fn(p, q, v))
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
