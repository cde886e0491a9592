"""References: exact derivatives, scalar/array agreement, CSV splines, the singular-margin refusal."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipesim.errors import ReferenceError_
from pipesim.references import (
    DEFAULT_ALPHA_MARGIN, PolynomialReference, SplineReference, eq50_reference, eq61_reference, make_reference,
)

T = np.linspace(0.0, 3.5, 71)


def test_eq50_matches_closed_form():
    r = eq50_reference().sample(T)
    expected = np.stack([0.35 * T**2, 0.7 * T, np.full_like(T, 0.7), 0.1 * T**2, 0.2 * T, np.full_like(T, 0.2)], axis=-1)
    # polynomial arithmetic in double precision: a few ulps of values up to 4.3
    np.testing.assert_allclose(r, expected, rtol=0, atol=1e-13)


def test_eq61_matches_hand_derivatives():
    t = T
    expected = np.stack([
        -0.1 * t**4 + 0.48 * t**3 - 0.25 * t**2 + 0.05 * t - 0.002,
        -0.4 * t**3 + 1.44 * t**2 - 0.5 * t + 0.05,
        -1.2 * t**2 + 2.88 * t - 0.5,
        0.06 * t**2 - 0.01 * t + 0.09,
        0.12 * t - 0.01,
        np.full_like(t, 0.12),
    ], axis=-1)
    # same polynomials, different evaluation order: rounding only (values up to ~10)
    np.testing.assert_allclose(eq61_reference().sample(t), expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("ref", [eq50_reference(), eq61_reference(),
                                 PolynomialReference((0.3, -0.2, 1.0, 0.1), (-0.01, 0.05, 0.0, 0.2))])
def test_polynomial_derivatives_against_finite_differences(ref):
    h = 1e-4
    t = np.linspace(0.1, 3.4, 34)
    s, sp, sm = ref.sample(t), ref.sample(t + h), ref.sample(t - h)
    for k0 in (0, 3):
        d1 = (sp[:, k0] - sm[:, k0]) / (2 * h)
        d2 = (sp[:, k0] - 2 * s[:, k0] + sm[:, k0]) / h**2
        # central differences: truncation h^2/6 |f'''| < 1e-8 * 3; rounding eps*|f|/h^2 ~ 1e-7 for d2
        np.testing.assert_allclose(s[:, k0 + 1], d1, rtol=0, atol=1e-7)
        np.testing.assert_allclose(s[:, k0 + 2], d2, rtol=0, atol=2e-5)


def test_scalar_path_equals_array_path():
    for ref in (eq50_reference(), eq61_reference()):
        for t in (0.0, 0.37, 1.9, 3.5):
            np.testing.assert_allclose(ref.sample_scalar(t), ref.sample(t), rtol=1e-14, atol=1e-15)


def _write_csv(path, t, phi, alpha):
    rows = "\n".join(f"{float(a)!r},{float(b)!r},{float(c)!r}" for a, b, c in zip(t, phi, alpha))
    path.write_text("t,phi,alpha\n" + rows + "\n", encoding="utf-8")


def test_spline_reproduces_a_cubic_exactly(tmp_path):
    # not-a-knot cubic splines reproduce cubic polynomials: values and derivatives exact up to
    # the rounding of the spline's linear solve (~1e-12 on values of order 10)
    t = np.linspace(0.0, 4.0, 9)
    cp, ca = (0.2, -0.5, 1.0, 0.1), (-0.01, 0.06, 0.05, 0.09)
    f = tmp_path / "ref.csv"
    _write_csv(f, t, np.polyval(cp, t), np.polyval(ca, t))
    spl = make_reference(str(f))
    assert isinstance(spl, SplineReference)
    exact = PolynomialReference(cp, ca)
    tt = np.linspace(0.0, 4.0, 157)
    np.testing.assert_allclose(spl.sample(tt), exact.sample(tt), rtol=0, atol=1e-11)


def test_spline_derivatives_are_the_splines_own(tmp_path):
    t = np.linspace(0.0, 3.0, 31)
    f = tmp_path / "ref.csv"
    _write_csv(f, t, np.sin(t), 0.3 * np.cos(2 * t))
    spl = SplineReference.from_csv(f)
    h = 1e-5
    tt = np.linspace(0.05, 2.95, 50) + 0.0123  # inside pieces, away from knots
    s, sp, sm = spl.sample(tt), spl.sample(tt + h), spl.sample(tt - h)
    for k0 in (0, 3):
        # first derivative: truncation h^2/6 |s'''| ~ 1e-10; second: piecewise-cubic, central
        # difference exact up to rounding eps/h^2 ~ 2e-6
        np.testing.assert_allclose(s[:, k0 + 1], (sp[:, k0] - sm[:, k0]) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(s[:, k0 + 2], (sp[:, k0] - 2 * s[:, k0] + sm[:, k0]) / h**2, atol=1e-4)


def test_eq51_reaching_the_margin_is_refused_with_the_time():
    # alpha_d = 0.1 t^2 = 1.4 at t = sqrt(14) = 3.742 s; = pi/2 at sqrt(5 pi) = 3.963 s
    with pytest.raises(ReferenceError_, match=r"reaches \|alpha\| >= 1.4 rad .* at t = 3\.742 s"):
        eq50_reference().check_horizon(4.0)
    with pytest.raises(ReferenceError_, match=r"at t = 3\.963 s"):
        eq50_reference().check_horizon(4.0, margin=math.pi / 2)
    eq50_reference().check_horizon(3.7)  # clear of the margin: accepted
    assert DEFAULT_ALPHA_MARGIN == 1.4


def test_exact_and_scanned_crossings_agree():
    ref = eq50_reference()
    exact = ref.first_crossing(10.0, 1.4)
    scanned = SplineReference.first_crossing(ref, 10.0, 1.4)  # the generic scan + bisection
    assert exact == pytest.approx(math.sqrt(14.0), abs=1e-12)
    assert scanned == pytest.approx(exact, abs=1e-8)  # bisection stops at 1e-9 s
    neg = PolynomialReference((0.0,), (-0.2, 0.0))  # alpha = -0.2 t reaches -1.4 at t = 7
    with pytest.raises(ReferenceError_, match=r"at t = 7\.000 s"):
        neg.check_horizon(8.0)


def test_eq61_clear_over_its_4_s_horizon():
    eq61_reference().check_horizon(4.0)
    assert eq61_reference().alpha(4.0) == pytest.approx(1.01, abs=1e-12)


def test_bad_references_are_refused(tmp_path):
    with pytest.raises(ReferenceError_, match="must be one of eq50, eq61 or a CSV file, got 'eq99'"):
        make_reference("eq99")
    bad = tmp_path / "bad.csv"
    bad.write_text("t,phi\n0,0\n1,1\n", encoding="utf-8")
    with pytest.raises(ReferenceError_, match="must have columns t,phi,alpha; missing alpha"):
        make_reference(str(bad))
    f = tmp_path / "back.csv"
    _write_csv(f, [0.0, 1.0, 0.5, 2.0], [0, 0, 0, 0], [0, 0, 0, 0])
    with pytest.raises(ReferenceError_, match="strictly increasing"):
        make_reference(str(f))
    f2 = tmp_path / "short.csv"
    _write_csv(f2, [0.0, 1.0, 2.0, 3.0], [0, 0, 0, 0], [0, 0, 0, 0])
    with pytest.raises(ReferenceError_, match=r"covers t in \[0, 3\] s, which does not contain the horizon \[0, 4\] s"):
        make_reference(str(f2)).check_horizon(4.0)
    f3 = tmp_path / "text.csv"
    f3.write_text("t,phi,alpha\n0,0,0\n1,x,0\n", encoding="utf-8")
    with pytest.raises(ReferenceError_, match="line 3: expected numbers"):
        make_reference(str(f3))
    with pytest.raises(ReferenceError_, match="coefficients must be finite"):
        PolynomialReference((1.0, float("nan")), (0.0,))
