"""Reference trajectories: eq. (44)-(45) in closed form, derivatives by finite differences, tables,
splines and files."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import SplineReference, load_reference_table, load_scenario
from nnsmc_pin.exceptions import ConfigurationError, ReferenceDataError, ReferenceFileNotFoundError
from nnsmc_pin.trajectory import ReferenceSample, reference_table

# Eq. (45) as the paper prints it [deg, s]: q1 = 30 sin(2 pi t/5), q2 = 20 + 20 sin(2 pi t/5 + pi/2),
# q3 = 40 + 20 sin(2 pi t/5); written out here, not read from the scenario file.
EQ45_OFFSET = np.array([0.0, 20.0, 40.0])
EQ45_AMPLITUDE = np.array([30.0, 20.0, 20.0])
EQ45_PHASE = np.array([0.0, np.pi / 2, 0.0])
EQ45_OMEGA = 2 * np.pi / 5.0


@pytest.mark.parametrize("name", ["paper-sim", "paper-exp"])
def test_velocity_and_acceleration_are_derivatives(name):
    reference = load_scenario(name).reference
    h = 1e-5
    times = np.linspace(0.0, 40.0, 17)
    q_minus, v_minus, _ = reference.table(times - h)
    q_plus, v_plus, _ = reference.table(times + h)
    _, v, a = reference.table(times)
    # Central differences: truncation h^2/6 |q'''| ~ 2e-11 (|q'''| = A omega^3 <= 1.1 rad/s^3 for
    # eq. 44-45) plus rounding eps |q| / h ~ 4e-11; 1e-8 leaves a margin and still catches a wrong
    # factor in a derivative (an error of order A omega ~ 0.1-0.7 rad/s).
    np.testing.assert_allclose(
        v, (q_plus - q_minus) / (2 * h), atol=1e-8, err_msg=f"{name}: q_d' against dq_d/dt"
    )
    np.testing.assert_allclose(
        a, (v_plus - v_minus) / (2 * h), atol=1e-8, err_msg=f"{name}: q_d'' against dq_d'/dt"
    )


def test_paper_exp_reference_is_eq_45_in_closed_form():
    reference = load_scenario("paper-exp").reference
    times = np.linspace(0.0, 12.0, 49)
    angle = EQ45_OMEGA * times[:, None] + EQ45_PHASE
    expected = (
        np.deg2rad(EQ45_OFFSET + EQ45_AMPLITUDE * np.sin(angle)),
        np.deg2rad(EQ45_AMPLITUDE * EQ45_OMEGA * np.cos(angle)),
        np.deg2rad(-EQ45_AMPLITUDE * EQ45_OMEGA**2 * np.sin(angle)),
    )
    table = reference.table(times)
    for field, computed, value in zip(ReferenceSample._fields, table, expected, strict=True):
        # Both sides evaluate sin/cos of the same angles: rounding ~1e-15 rad.
        np.testing.assert_allclose(
            computed, value, rtol=0.0, atol=1e-13, err_msg=f"paper-exp {field} against eq. (45)"
        )
    for k in (0, 7, 48):
        sample = reference(times[k])
        for field, computed, value in zip(ReferenceSample._fields, sample, expected, strict=True):
            np.testing.assert_allclose(
                computed,
                value[k],
                rtol=0.0,
                atol=1e-13,
                err_msg=f"paper-exp {field} at t = {times[k]} s against eq. (45)",
            )


def test_paper_exp_reference_at_a_quarter_period():
    # t = 5/4 s: 2 pi t / 5 = pi/2, so q = (30, 20 + 20 sin(pi), 40 + 20) deg; velocity at t = 0 is
    # amplitude * 2 pi / 5 deg/s on joints 1 and 3 and zero on joint 2 (its cosine starts at 0).
    reference = load_scenario("paper-exp").reference
    np.testing.assert_allclose(
        np.rad2deg(reference(1.25).q),
        [30.0, 20.0, 60.0],
        atol=1e-12,
        err_msg="eq. (45) q_d(5/4 s) [deg]",
    )
    np.testing.assert_allclose(
        np.rad2deg(reference(0.0).v),
        [12.0 * np.pi, 0.0, 8.0 * np.pi],
        atol=1e-12,
        err_msg="eq. (45) q_d'(0) [deg/s]",
    )


def test_paper_sim_reference_is_eq_44_in_degrees():
    # Eq. (44) at t = 0 (sin(-pi/2) = -1) and at half the 10 s period (sin(pi/2) = 1).
    reference = load_scenario("paper-sim").reference
    np.testing.assert_allclose(
        np.rad2deg(reference(0.0).q), [0.0, 0.0, 3.0], atol=1e-12, err_msg="eq. (44) q_d(0) [deg]"
    )
    np.testing.assert_allclose(
        np.rad2deg(reference(5.0).q), [55.0, 85.0, 97.0], atol=1e-12, err_msg="eq. (44) q_d(5 s) [deg]"
    )


# ---------------------------------------------------------------------------------------------
# SplineReference: waypoints, samples and tables.

EPS = np.finfo(float).eps
ROUNDING = 1e4 * EPS
"""Relative rounding of an interpolant's coefficients and their sums. The quintic's are the worst:
``PPoly.from_bernstein_basis`` sums up to 2^5 = 32 Bernstein terms with binomial weights up to 10
into each power coefficient (about 300 eps of the largest term), and the second derivative scales
them by up to 5 * 4 = 20, so 1e4 eps of the derivative's magnitude. The cubic splines' tridiagonal
solves lose far less (measured 1e-15 against bounds of order 1e-11)."""
WAYPOINT_TIMES = [0.0, 0.7, 1.5, 2.2, 3.0]
WAYPOINTS_DEG = [
    [0.0, 30.0, 60.0],
    [40.0, 55.0, 40.0],
    [-20.0, 35.0, 85.0],
    [30.0, 60.0, 50.0],
    [10.0, 40.0, 70.0],
]


def waypoint_reference() -> SplineReference:
    return SplineReference.from_waypoints_deg(WAYPOINT_TIMES, WAYPOINTS_DEG)


def smooth_samples(times):
    """An analytic motion with its exact derivatives: q = sin(w t + phi) per joint. Each (T, 3)."""
    w, phi = np.array([2.0, 3.0, 1.5]), np.array([0.1, 0.5, -0.3])
    angle = np.outer(times, w) + phi
    return np.sin(angle), w * np.cos(angle), -(w**2) * np.sin(angle)


def sample_reference(kind: str) -> SplineReference:
    t = np.linspace(0.0, 3.0, 16)
    q, v, a = smooth_samples(t)
    if kind == "quintic":
        return SplineReference.from_samples(t, q, v, a)
    if kind == "hermite":
        return SplineReference.from_samples(t, q, v)
    return SplineReference.from_samples(t, q)


REFERENCES = {
    "waypoints": waypoint_reference,
    "quintic": lambda: sample_reference("quintic"),
    "hermite": lambda: sample_reference("hermite"),
    "not-a-knot": lambda: sample_reference("not-a-knot"),
}


def derivative_bound(reference: SplineReference, order: int) -> float:
    """max |d^order q_d / dt^order| over all pieces and joints, bounded by sum_j |c_j| width^p."""
    c = reference.coefficients
    for _ in range(order):
        degree = c.shape[1] - 1
        if degree == 0:
            return 0.0
        c = c[:, :-1] * np.arange(degree, 0, -1)[None, :, None]
    widths = np.diff(reference.breaks)
    powers = np.arange(c.shape[1] - 1, -1, -1)
    return float(np.max(np.sum(np.abs(c) * widths[:, None, None] ** powers[None, :, None], axis=1)))


def away_from_breaks(reference: SplineReference, rng, h: float, count: int = 200):
    """Seeded random times inside the span at least 2 h from every break.

    Within a piece the polynomial is smooth, so the central-difference error is the Taylor term;
    across a break of a C2 spline q''' jumps and the difference of v there is only O(h).
    """
    times = rng.uniform(reference.start, reference.end, 4 * count)
    distance = np.min(np.abs(times[:, None] - reference.breaks[None, :]), axis=1)
    return times[distance > 2 * h][:count]


@pytest.mark.parametrize("kind", list(REFERENCES))
def test_spline_velocity_and_acceleration_are_derivatives(kind, rng):
    reference = REFERENCES[kind]()
    h = 1e-5
    scale_q = derivative_bound(reference, 0)
    scale_v = derivative_bound(reference, 1)
    for t in away_from_breaks(reference, rng, h):
        before, now, after = reference(t - h), reference(t), reference(t + h)
        # Central difference: truncation h^2/6 max|f'''|, rounding about 2 eps max|f| / (2 h);
        # a factor 4 on each covers the evaluation's own rounding.
        tol_v = 4 * (h**2 / 6 * derivative_bound(reference, 3) + EPS * scale_q / h)
        tol_a = 4 * (h**2 / 6 * derivative_bound(reference, 4) + EPS * scale_v / h)
        np.testing.assert_allclose(
            now.v, (after.q - before.q) / (2 * h), rtol=0, atol=tol_v, err_msg=f"{kind}: v at t={t}"
        )
        np.testing.assert_allclose(
            now.a, (after.v - before.v) / (2 * h), rtol=0, atol=tol_a, err_msg=f"{kind}: a at t={t}"
        )


def piece_value(reference: SplineReference, piece: int, s: float, order: int):
    """The order-th derivative of piece ``piece`` at local time ``s``, evaluated on its own."""
    c = (
        reference.coefficients,
        reference.velocity_coefficients,
        reference.acceleration_coefficients,
    )[order][piece]
    powers = np.arange(c.shape[0] - 1, -1, -1)
    return np.sum(c * s ** powers[:, None], axis=0)


@pytest.mark.parametrize("kind", ["waypoints", "quintic", "not-a-knot"])
def test_spline_is_c2_at_interior_breaks(kind):
    reference = REFERENCES[kind]()
    widths = np.diff(reference.breaks)
    for order in range(3):
        # The two pieces agree up to the rounding of the interpolant (ROUNDING).
        tol = ROUNDING * max(1.0, derivative_bound(reference, order))
        for i in range(1, reference.pieces):
            np.testing.assert_allclose(
                piece_value(reference, i - 1, widths[i - 1], order),
                piece_value(reference, i, 0.0, order),
                rtol=0,
                atol=tol,
                err_msg=f"{kind}: derivative {order} at break {i} (t={reference.breaks[i]})",
            )


def test_cubic_hermite_acceleration_jumps_at_the_samples():
    # The docstring's warning: with velocities alone the acceleration is only piecewise continuous.
    reference = REFERENCES["hermite"]()
    widths = np.diff(reference.breaks)
    jumps = [
        piece_value(reference, i - 1, widths[i - 1], 2) - piece_value(reference, i, 0.0, 2)
        for i in range(1, reference.pieces)
    ]
    assert np.max(np.abs(jumps)) > 1e-4


def test_waypoint_spline_passes_through_the_waypoints_at_rest_at_both_ends():
    reference = waypoint_reference()
    q, v, _ = reference.table(WAYPOINT_TIMES)
    # At a break s = 0 and Horner returns the constant coefficient: only the spline's own rounding
    # (its values there equal the data to a few ulp) and, at the end, a sum over s^p.
    np.testing.assert_allclose(
        q, np.deg2rad(WAYPOINTS_DEG), rtol=0, atol=1e3 * EPS, err_msg="through the waypoints"
    )
    np.testing.assert_allclose(
        v[[0, -1]], 0.0, rtol=0, atol=1e3 * EPS * derivative_bound(reference, 1), err_msg="clamped"
    )
    assert reference.start == 0.0 and reference.end == 3.0 and reference.dof == 3
    assert reference.degree == 3 and reference.pieces == 4
    # scipy stores each piece's value at its left break as given: exact there.
    np.testing.assert_array_equal(
        reference(0.7).q, np.deg2rad(WAYPOINTS_DEG[1]), err_msg="passes through waypoint 1"
    )


@pytest.mark.parametrize("kind", ["quintic", "hermite", "not-a-knot"])
def test_from_samples_reproduces_the_given_samples(kind):
    t = np.linspace(0.0, 3.0, 16)
    expected = smooth_samples(t)
    given = {"quintic": 3, "hermite": 2, "not-a-knot": 1}[kind]
    table = REFERENCES[kind]().table(t)
    for order in range(given):
        # Up to the rounding of the interpolant (ROUNDING), at the last sample Horner's sum over
        # the whole piece.
        tol = ROUNDING * max(1.0, derivative_bound(REFERENCES[kind](), order))
        np.testing.assert_allclose(
            table[order], expected[order], rtol=0, atol=tol, err_msg=f"{kind}: derivative {order}"
        )


def test_spline_table_equals_samples_and_extends_the_end_pieces():
    reference = waypoint_reference()
    times = np.array([-0.1, 0.0, 0.35, 0.7, 1.5, 2.999, 3.0, 3.05])
    table = reference.table(times)
    for k, t in enumerate(times):
        sample = reference(t)
        for i in range(3):
            # Both paths do the same float operations: equal, not merely close.
            np.testing.assert_array_equal(table[i][k], sample[i], err_msg=f"t={t}, field {i}")
    np.testing.assert_array_equal(
        reference_table(reference, times)[0], table[0], err_msg="reference_table == table"
    )
    column = reference.sampler()(times[:, None])
    np.testing.assert_array_equal(column.q, table[0], err_msg="sampler on a column == table")
    # Beyond the end the last piece extrapolates, continuously.
    last = piece_value(reference, reference.pieces - 1, 3.05 - 2.2, 0)
    np.testing.assert_allclose(table[0][-1], last, rtol=0, atol=1e3 * EPS, err_msg="extrapolation")


def test_check_covers_names_the_span():
    reference = waypoint_reference()
    reference.check_covers(0.0, 3.0)
    with pytest.raises(ConfigurationError, match=r"covers \[0, 3\] s but the run needs \[0, 40\] s"):
        reference.check_covers(0.0, 40.0)


def test_spline_reference_is_immutable_and_compares_by_value():
    reference = waypoint_reference()
    assert reference == waypoint_reference() and hash(reference) == hash(waypoint_reference())
    assert reference != sample_reference("quintic")
    with pytest.raises(ValueError, match="read-only"):
        reference.coefficients[0, 0, 0] = 1.0
    assert "pieces=4" in repr(reference)


@pytest.mark.parametrize(
    "call, match",
    [
        (
            lambda: SplineReference.from_waypoints([0.0, 1.0, 1.0], np.zeros((3, 2))),
            r"times\[2\] = 1.0 follows times\[1\] = 1.0",
        ),
        (lambda: SplineReference.from_waypoints([0.0, 2.0, 1.0], np.zeros((3, 2))), "increase strictly"),
        (lambda: SplineReference.from_waypoints([0.0, np.nan], np.zeros((2, 2))), r"times\[1\] = nan"),
        (
            lambda: SplineReference.from_waypoints([0.0, 1.0], [[0.0, np.inf], [0.0, 0.0]]),
            r"positions\[0, 1\] = inf is not finite",
        ),
        (lambda: SplineReference.from_waypoints([0.0, 1.0], np.zeros((3, 2))), r"shape \(2, n\)"),
        (lambda: SplineReference.from_waypoints([0.0, 1.0], np.zeros(2)), "2 dimension"),
        (lambda: SplineReference.from_waypoints([0.0], np.zeros((1, 2))), "at least 2 samples"),
        (lambda: SplineReference.from_waypoints([[0.0, 1.0]], np.zeros((2, 2))), "1 dimension"),
        (lambda: SplineReference.from_waypoints(["a", "b"], np.zeros((2, 2))), "must be numbers"),
        (lambda: SplineReference.from_waypoints_deg([0.0, 1.0], [["x", 1], [2, 3]]), "positions_deg"),
        (
            lambda: SplineReference.from_samples([0.0, 1.0], np.zeros((2, 2)), a=np.zeros((2, 2))),
            "without velocities",
        ),
        (
            lambda: SplineReference.from_samples([0.0, 1.0], np.zeros((2, 2)), np.zeros((2, 3))),
            r"v must have shape \(2, 2\)",
        ),
        (lambda: SplineReference(np.array([0.0, 1.0]), np.zeros((2, 4, 3))), "pieces = len"),
        (lambda: SplineReference(np.array([1.0, 0.0]), np.zeros((1, 4, 3))), "increase strictly"),
    ],
)
def test_bad_samples_raise_configuration_errors_that_say_what(call, match):
    with pytest.raises(ReferenceDataError, match=match) as caught:
        call()
    assert isinstance(caught.value, ConfigurationError)


def table_samples():
    t = np.linspace(0.0, 3.0, 31)
    return (t, *smooth_samples(t))


@pytest.mark.parametrize("signals", ["q", "qv", "qva"])
def test_npz_table_round_trip(tmp_path, signals):
    t, q, v, a = table_samples()
    arrays = {"t": t, "q_d": q, "v_d": v, "a_d": a}
    keys = ["t", "q_d", "v_d", "a_d"][: 1 + len(signals)]
    path = tmp_path / "motion.npz"
    np.savez(path, **{key: arrays[key] for key in keys})
    loaded = load_reference_table(path, dof=3)
    direct = SplineReference.from_samples(t, q, *[arrays[k] for k in keys[2:]])
    assert loaded == direct  # the same floats in, the same interpolant out


@pytest.mark.parametrize("signals", ["q", "qv", "qva"])
def test_csv_table_round_trip(tmp_path, signals):
    t, q, v, a = table_samples()
    blocks = {"q": q, "v": v, "a": a}
    header = ["t"] + [f"{s}{j}" for s in signals for j in (1, 2, 3)]
    data = np.column_stack([t] + [blocks[s] for s in signals])
    path = tmp_path / "motion.csv"
    # repr() of a float round-trips exactly, so the CSV carries the same samples as the arrays.
    lines = ["# logged on the bench", ", ".join(header)] + [
        ",".join(map(repr, row.tolist())) for row in data
    ]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    loaded = load_reference_table(str(path))
    direct = SplineReference.from_samples(t, q, *[blocks[s] for s in signals[1:]])
    assert loaded == direct
    # Columns in another order name the same signals.
    shuffled = tmp_path / "shuffled.csv"
    order = [header.index(name) for name in reversed(header)]
    rows = [",".join(header[i] for i in order)] + [
        ",".join(repr(row.tolist()[i]) for i in order) for row in data
    ]
    shuffled.write_text("\n".join(rows), encoding="utf-8")
    assert load_reference_table(shuffled) == direct


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    "name, text, match",
    [
        ("m.csv", "t,q1,q3\n0,0,0\n1,1,1\n", r"missing column\(s\) \['q2'\]"),
        ("m.csv", "q1,q2\n0,0\n1,1\n", r"missing column\(s\) \['t'\]"),
        ("m.csv", "t,q1,qd2\n0,0,0\n1,1,1\n", r"unknown column\(s\) \['qd2'\]"),
        ("m.csv", "t,q1,q1\n0,0,0\n1,1,1\n", "repeated column"),
        ("m.csv", "t,q1,v2\n0,0,0\n1,1,1\n", "beyond the 1 joint"),
        ("m.csv", "t,q1,q2,v1\n0,0,0,0\n1,1,1,1\n", r"missing column\(s\) \['v2'\]"),
        ("m.csv", "t,q1,a1\n0,0,0\n1,1,1\n", "without velocities"),
        ("m.csv", "t,q1\n0,0\n1\n", "line 3: 1 values for 2 columns"),
        ("m.csv", "t,q1\n0,0\n1,abc\n", r"line 3, column 'q1': 'abc' is not a finite number"),
        ("m.csv", "t,q1\n0,0\n1,nan\n", "'nan' is not a finite number"),
        ("m.csv", "t,q1\n0,0\n0,1\n", r"increase strictly"),
        ("m.csv", "t,q1\n0,0\n", "at least 2 samples"),
        ("m.csv", "# nothing\n\n", "is empty"),
        ("m.csv", "t,q1,q2\n0,0,0\n1,1,1\n", "gives 2 joint"),
        ("m.txt", "t,q1\n0,0\n1,1\n", "extension '.txt'"),
        ("m.npz", "not a zip", "as a .npz archive"),
    ],
)
def test_bad_tables_raise_configuration_errors_that_say_what(tmp_path, name, text, match):
    with pytest.raises(ReferenceDataError, match=match) as caught:
        load_reference_table(write(tmp_path, name, text), dof=None if "gives" not in match else 3)
    assert isinstance(caught.value, ConfigurationError)
    assert "m." in str(caught.value) or "extension" in str(caught.value)


def test_bad_npz_archives_raise_configuration_errors(tmp_path):
    t, q, v, _ = table_samples()
    cases = [
        ({"t": t, "qd": q}, r"missing array\(s\) \['q_d'\]"),
        ({"t": t, "q_d": q, "speed": v}, r"unknown array\(s\) \['speed'\]"),
        ({"t": t, "q_d": q[:, :2]}, "gives 2 joint"),
        ({"t": t[::-1], "q_d": q}, "increase strictly"),
        ({"t": t, "q_d": q, "v_d": v[:-1]}, r"v must have shape \(31, 3\)"),
        ({"t": t, "q_d": np.array(["a"] * 31)}, "must be numbers"),
    ]
    for i, (arrays, match) in enumerate(cases):
        path = tmp_path / f"case{i}.npz"
        np.savez(path, **arrays)
        with pytest.raises(ReferenceDataError, match=match):
            load_reference_table(path, dof=3)
    single = tmp_path / "single.npz"
    np.save(single.with_suffix(".npy"), t)
    single.write_bytes(single.with_suffix(".npy").read_bytes())
    with pytest.raises(ReferenceDataError, match="single array"):
        load_reference_table(single)


def test_a_missing_table_is_a_file_not_found_configuration_error(tmp_path):
    with pytest.raises(ReferenceFileNotFoundError, match="does not exist") as caught:
        load_reference_table(tmp_path / "absent.csv")
    assert isinstance(caught.value, FileNotFoundError) and isinstance(caught.value, ConfigurationError)


def test_reference_table_samples_any_callable_reference():
    # A reference that is not a SinusoidalReference goes through the one-time-at-a-time path.
    def ramp(t: float) -> ReferenceSample:
        return ReferenceSample(np.array([t, 2 * t]), np.array([1.0, 2.0]), np.zeros(2))

    times = np.linspace(0.0, 1.0, 5)
    q, v, a = reference_table(ramp, times)
    np.testing.assert_array_equal(q, np.column_stack([times, 2 * times]), err_msg="ramp q table")
    np.testing.assert_array_equal(v, np.tile([1.0, 2.0], (5, 1)), err_msg="ramp v table")
    np.testing.assert_array_equal(a, np.zeros((5, 2)), err_msg="ramp a table")
