"""Appendix A against an independent sympy Lagrangian of the point-mass model, and Pinocchio.

The symbolic model is built from the geometry only (point-mass positions), not from any expression of
the paper: T = 1/2 sum m |p_dot|^2, V = sum m g z, M = d^2 T / d qdot^2, C from Christoffel symbols,
G = dV/dq, and the Euler-Lagrange equations close the loop.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from nnsmc_pin.model import appendix_a
from nnsmc_pin.model.consistency import mass_matrix_rate

sp = pytest.importorskip("sympy")

N_STATES = 500
TOL = 1e-9


@pytest.fixture(scope="module")
def symbolic(params):
    q = sp.symbols("q1:4", real=True)
    qd = sp.symbols("qd1:4", real=True)
    qdd = sp.symbols("qdd1:4", real=True)
    m1, m2, m3, l1, l2, l3, g = (
        params.m1,
        params.m2,
        params.m3,
        params.l1,
        params.l2,
        params.l3,
        params.gravity,
    )
    reach2 = l2 * sp.sin(q[1])
    reach3 = reach2 + l3 * sp.sin(q[1] + q[2])
    p1 = sp.Matrix([0, 0, l1 / 2])
    p2 = sp.Matrix([reach2 * sp.cos(q[0]), reach2 * sp.sin(q[0]), l1 + l2 * sp.cos(q[1])])
    p3 = sp.Matrix(
        [
            reach3 * sp.cos(q[0]),
            reach3 * sp.sin(q[0]),
            l1 + l2 * sp.cos(q[1]) + l3 * sp.cos(q[1] + q[2]),
        ]
    )
    qv, qdv = sp.Matrix(q), sp.Matrix(qd)
    kinetic = (
        sum(
            (
                m * (p.jacobian(qv) * qdv).dot(p.jacobian(qv) * qdv)
                for m, p in ((m1, p1), (m2, p2), (m3, p3))
            ),
            sp.Integer(0),
        )
        / 2
    )
    potential = g * (m1 * p1[2] + m2 * p2[2] + m3 * p3[2])
    M = sp.simplify(sp.hessian(kinetic, qd))
    C = sp.zeros(3, 3)
    for k in range(3):
        for j in range(3):
            C[k, j] = sum(
                sp.Rational(1, 2)
                * (sp.diff(M[k, j], q[i]) + sp.diff(M[k, i], q[j]) - sp.diff(M[i, j], q[k]))
                * qd[i]
                for i in range(3)
            )
    G = sp.Matrix([sp.diff(potential, qi) for qi in q])
    # Euler-Lagrange: d/dt dL/dqdot - dL/dq, with d/dt along (qd, qdd).
    lagrangian = kinetic - potential
    euler_lagrange = sp.Matrix(
        [
            sum(
                sp.diff(sp.diff(lagrangian, qd[k]), q[i]) * qd[i]
                + sp.diff(sp.diff(lagrangian, qd[k]), qd[i]) * qdd[i]
                for i in range(3)
            )
            - sp.diff(lagrangian, q[k])
            for k in range(3)
        ]
    )
    args = (q, qd)
    return {
        "M": sp.lambdify(args, M, "numpy"),
        "C": sp.lambdify(args, C, "numpy"),
        "G": sp.lambdify(args, G, "numpy"),
        "EL": sp.lambdify((q, qd, qdd), euler_lagrange, "numpy"),
    }


@pytest.fixture(scope="module")
def states():
    rng = np.random.default_rng(44)
    return (
        rng.uniform(-np.pi, np.pi, (N_STATES, 3)),
        rng.normal(0, 2, (N_STATES, 3)),
        rng.normal(0, 5, (N_STATES, 3)),
    )


def test_symbolic_christoffel_form_matches_euler_lagrange(symbolic, states):
    for q, v, a in zip(*states, strict=True):
        lhs = np.ravel(symbolic["EL"](q, v, a))
        rhs = symbolic["M"](q, v) @ a + symbolic["C"](q, v) @ v + np.ravel(symbolic["G"](q, v))
        np.testing.assert_allclose(lhs, rhs, rtol=0, atol=TOL, err_msg=f"q={q}, v={v}")


def test_corrected_appendix_sympy_and_pinocchio_agree(symbolic, states, robot, params):
    for q, v, _ in zip(*states, strict=True):
        M_sym, C_sym = symbolic["M"](q, v), symbolic["C"](q, v)
        G_sym = np.ravel(symbolic["G"](q, v))
        M_app = appendix_a.mass_matrix(params, q)
        C_app = appendix_a.coriolis_matrix(params, q, v)
        G_app = appendix_a.gravity(params, q)
        C_pin = robot.coriolis_matrix(q, v)
        for name, ours, truth in (
            ("M appendix", M_app, M_sym),
            ("M pinocchio", robot.mass_matrix(q), M_sym),
            ("C appendix", C_app, C_sym),
            ("C pinocchio", C_pin, C_sym),
            ("G appendix", G_app, G_sym),
            ("G pinocchio", robot.gravity(q), G_sym),
            ("Cv appendix", C_app @ v, C_sym @ v),
            ("Cv pinocchio", C_pin @ v, C_sym @ v),
        ):
            np.testing.assert_allclose(ours, truth, rtol=0, atol=TOL, err_msg=f"{name}, q={q}, v={v}")


def _truth(symbolic, name, q, v):
    """The sympy value of an Appendix A entry named like 'm22', 'g3' or 'C31'."""
    row, col = int(name[1]) - 1, (int(name[2]) - 1 if len(name) > 2 and name[2].isdigit() else 0)
    kind = name[0].upper()
    value = symbolic[kind](q, v)
    return float(np.ravel(value)[row] if kind == "G" else value[row, col])


def _base(name: str) -> str:
    return name.split(" ")[0]


def test_entries_called_correct_match_the_derivation(symbolic, states, params):
    correct = [e for e in appendix_a.ENTRIES if e.correct_as_printed]
    assert len(correct) >= 10
    for entry in correct:
        for q, v, _ in list(zip(*states, strict=True))[:50]:
            np.testing.assert_allclose(
                entry.printed_value(params, q, v),
                _truth(symbolic, _base(entry.name), q, v),
                rtol=0,
                atol=TOL,
                err_msg=f"{entry.name} is listed as correct as printed",
            )


def test_every_corrected_entry_matches_the_derivation(symbolic, states, params):
    for entry in appendix_a.ENTRIES:
        for q, v, _ in list(zip(*states, strict=True))[:50]:
            np.testing.assert_allclose(
                entry.corrected_value(params, q, v),
                _truth(symbolic, _base(entry.name), q, v),
                rtol=0,
                atol=TOL,
                err_msg=f"corrected {entry.name}",
            )


_APPENDIX_ERRATA = [e for e in appendix_a.ERRATA if e.kind not in ("label", "sign")]


@pytest.mark.parametrize("erratum", _APPENDIX_ERRATA, ids=lambda e: e.entry)
def test_every_erratum_really_differs_from_the_truth(erratum, symbolic, states, params):
    entry = appendix_a.entry(erratum.entry)
    assert not entry.correct_as_printed
    if erratum.kind == "undefined symbol":
        digits = {int(d) for index in re.findall(r"[sc](\d+)", entry.printed) for d in index}
        assert digits - {1, 2, 3}, f"{entry.printed!r} has no undefined joint index"
        return
    if erratum.kind == "omitted entry":
        assert entry.printed_value is None
        assert any(abs(_truth(symbolic, entry.name, q, v)) > 1e-3 for q, v, _ in zip(*states))
        return
    deviation = max(
        abs(entry.printed_value(params, q, v) - _truth(symbolic, _base(entry.name), q, v))
        for q, v, _ in zip(*states, strict=True)
    )
    assert deviation > 1e-2, f"{entry.name} as printed deviates only {deviation:.2e}"


def test_erratum_kinds_and_entries_are_consistent():
    names = {e.name for e in appendix_a.ENTRIES}
    for erratum in _APPENDIX_ERRATA:
        assert erratum.entry in names
    wrong = {e.name for e in appendix_a.ENTRIES if not e.correct_as_printed}
    assert wrong == {e.entry for e in _APPENDIX_ERRATA}, "each wrong entry has exactly one erratum"


def test_printed_c_is_a_wrong_factorization(symbolic, states, params, robot):
    """As printed (C22 omitted, read as zero) C qdot is wrong, and Mdot - 2C is not skew."""
    worst_product = worst_skew = 0.0
    for q, v, _ in list(zip(*states, strict=True))[:100]:
        printed = appendix_a.printed_coriolis_matrix(params, q, v)
        truth = symbolic["C"](q, v)
        worst_product = max(worst_product, np.abs(printed @ v - truth @ v).max())
        n = mass_matrix_rate(robot, q, v) - 2 * printed
        worst_skew = max(worst_skew, np.abs(n + n.T).max())
    assert worst_product > 0.1
    assert worst_skew > 0.1


def test_printed_row_two_is_the_non_christoffel_factorization(symbolic, states, params, robot):
    """Printed C21, C23 with C22 = -2 m3 l2 l3 s3 qdot3 give the right row-2 product, not skew."""
    b = params.m3 * params.l2 * params.l3
    for q, v, _ in list(zip(*states, strict=True))[:100]:
        printed = appendix_a.printed_coriolis_matrix(params, q, v)
        printed[1, 1] = -2 * b * np.sin(q[2]) * v[2]
        np.testing.assert_allclose(
            printed[1] @ v,
            symbolic["C"](q, v)[1] @ v,
            atol=TOL,
            err_msg=f"printed C row 2 (C22 = -2 m3 l2 l3 s3 qdot3) @ qdot against sympy's, q={q}",
        )
        n = mass_matrix_rate(robot, q, v) - 2 * printed
        # sym(Mdot - 2C)[1, 1] = 2 (dm22/dq3 qdot3 - 2 C22) / 2 = 2 m3 l2 l3 s3 qdot3 != 0
        np.testing.assert_allclose(
            n[1, 1],
            2 * b * np.sin(q[2]) * v[2],
            atol=1e-7,
            err_msg=f"sym(Mdot - 2C)[1, 1] of the printed C against 2 m3 l2 l3 s3 qdot3, q={q}",
        )


def test_mdot_minus_2c_is_skew_for_pinocchio(robot, states):
    for q, v, _ in list(zip(*states, strict=True))[:200]:
        n = mass_matrix_rate(robot, q, v) - 2 * robot.coriolis_matrix(q, v)
        # Central differences with h = 1e-6 on entries of size ~1: truncation ~1e-12, round-off ~1e-10.
        np.testing.assert_allclose(n + n.T, 0, atol=1e-7, err_msg=f"q={q}, v={v}")


def test_mass_matrix_symbolic_rate_matches_finite_difference(symbolic, robot, states):
    """The finite-difference Mdot used above, against the exact Mdot = C + C^T of sympy's C."""
    for q, v, _ in list(zip(*states, strict=True))[:100]:
        c = symbolic["C"](q, v)
        np.testing.assert_allclose(
            mass_matrix_rate(robot, q, v),
            c + c.T,
            atol=1e-7,
            err_msg=f"finite-difference Mdot against sympy's C + C^T, q={q}",
        )
