"""The fuzzy adaptive step's inference (paper section 4.4, Table 1) against scikit-fuzzy itself."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from uavplan.planning import fuzzy

# scikit-fuzzy 0.5 calls np.maximum with three positional arguments inside its simulation.
pytestmark = pytest.mark.filterwarnings(
    "ignore:Passing more than 2 positional arguments:DeprecationWarning"
)

# Random points for the scikit-fuzzy comparison (each ControlSystemSimulation call ~25 ms).
N_SKFUZZY_POINTS = 48

# Our vectorised inference integrates the aggregate exactly; scikit-fuzzy integrates it sampled
# on the 601-point mu universe (it inserts the cut points but not the crossings of neighbouring
# clipped terms). Measured difference: ~5e-6.
INFERENCE_TOL = 1e-4

# The table is bilinear on a 0.1 x 0.1 grid over a surface with kinks (min/max in the
# inference), so the interpolation error is first order at kinks: measured max 0.0056 over
# 200 000 random points (mean 0.00035). 0.01 leaves headroom and is still 1% of mu's range.
TABLE_TOL = 0.01


@pytest.fixture(scope="module")
def terms() -> fuzzy.FuzzyTerms:
    return fuzzy.build_fuzzy_terms()


@pytest.fixture(scope="module")
def table() -> fuzzy.FuzzyStepTable:
    return fuzzy.build_fuzzy_step_table()


@pytest.fixture(scope="module")
def skfuzzy_answers(terms: fuzzy.FuzzyTerms) -> tuple[np.ndarray, np.ndarray]:
    """(points (N, 2) of [ObsDensity, PointDist], scikit-fuzzy's mu (N,))."""
    from skfuzzy import control as ctrl

    simulation = ctrl.ControlSystemSimulation(fuzzy.build_control_system(terms))
    rng = np.random.default_rng(20240611)
    points = np.column_stack(
        [
            rng.uniform(*fuzzy.DENSITY_RANGE, N_SKFUZZY_POINTS),
            rng.uniform(*fuzzy.DISTANCE_RANGE, N_SKFUZZY_POINTS),
        ]
    )
    # Include the four corners and the centre, where edge effects would show.
    points[:5] = [[0, 0], [0, 10], [5, 0], [5, 10], [2.5, 5]]
    answers = []
    for density, distance in points:
        simulation.input[fuzzy.DENSITY_LABEL] = density
        simulation.input[fuzzy.DISTANCE_LABEL] = distance
        simulation.compute()
        answers.append(simulation.output[fuzzy.MU_LABEL])
    return points, np.array(answers)


# --- Table 1 itself -----------------------------------------------------------------------


def test_rule_table_has_49_rules_in_the_seven_terms() -> None:
    assert len(fuzzy.TERMS) == 7
    assert len(fuzzy.RULE_TABLE) == 7
    assert all(len(row) == 7 for row in fuzzy.RULE_TABLE)
    entries = [term for row in fuzzy.RULE_TABLE for term in row]
    assert len(entries) == 49
    assert set(entries) <= set(fuzzy.TERMS)
    assert fuzzy.rule_consequents().shape == (7, 7)


def test_rule_table_spot_checks_against_the_paper() -> None:
    # Table 1, row by row as printed: first and last row, and the corners.
    assert fuzzy.RULE_TABLE[0] == ("ZO", "PS", "PS", "PM", "PM", "PB", "PB")
    assert fuzzy.RULE_TABLE[3] == ("NM", "NS", "NS", "ZO", "PS", "PS", "PM")
    assert fuzzy.RULE_TABLE[6] == ("NB", "NB", "NM", "NM", "NS", "NS", "ZO")


def test_rule_table_direction() -> None:
    """What Table 1 says: sparser and farther from the target -> larger mu (weakly)."""
    c = fuzzy.rule_consequents()
    assert np.all(np.diff(c, axis=1) >= 0)  # along a row: PointDist up -> mu term up
    assert np.all(np.diff(c, axis=0) <= 0)  # down a column: ObsDensity up -> mu term down
    assert c[0, 6] == fuzzy.TERMS.index("PB")  # sparse and far: biggest step
    assert c[6, 0] == fuzzy.TERMS.index("NB")  # dense and near: smallest step
    assert np.all(np.diag(c) == fuzzy.TERMS.index("ZO"))
    # It is also antisymmetric: swapping the inputs' terms mirrors mu's term.
    assert np.all(c + c.T == len(fuzzy.TERMS) - 1)


# --- the inference against scikit-fuzzy -----------------------------------------------------


def test_vectorised_inference_matches_skfuzzy(
    terms: fuzzy.FuzzyTerms, skfuzzy_answers: tuple[np.ndarray, np.ndarray]
) -> None:
    points, expected = skfuzzy_answers
    got = fuzzy.mamdani_mu(terms, points[:, 0], points[:, 1])
    np.testing.assert_allclose(got, expected, rtol=0, atol=INFERENCE_TOL)


def test_table_matches_skfuzzy(
    table: fuzzy.FuzzyStepTable, skfuzzy_answers: tuple[np.ndarray, np.ndarray]
) -> None:
    points, expected = skfuzzy_answers
    np.testing.assert_allclose(table.mu(points[:, 0], points[:, 1]), expected, atol=TABLE_TOL)
    scalar = [table.mu_scalar(d, r) for d, r in points]
    np.testing.assert_allclose(scalar, expected, rtol=0, atol=TABLE_TOL)


def test_table_nodes_are_the_inference(
    terms: fuzzy.FuzzyTerms, table: fuzzy.FuzzyStepTable
) -> None:
    assert table.table.shape == (51, 101)
    exact = fuzzy.mamdani_mu(terms, table.density_axis[:, None], table.distance_axis[None, :])
    np.testing.assert_allclose(table.table, exact, rtol=0, atol=1e-12)
    d, r = np.meshgrid(table.density_axis, table.distance_axis, indexing="ij")
    np.testing.assert_allclose(table.mu(d, r), table.table, rtol=0, atol=1e-12)


def test_inference_is_antisymmetric_like_table_1(terms: fuzzy.FuzzyTerms) -> None:
    # Table 1 is antisymmetric and the term shapes are the same on both normalised inputs,
    # so mu(x, y) + mu(y, x) = 1 in normalised coordinates (up to the input sampling).
    rng = np.random.default_rng(7)
    x, y = rng.uniform(0, 1, (2, 500))
    total = fuzzy.mamdani_mu(terms, 5 * x, 10 * y) + fuzzy.mamdani_mu(terms, 5 * y, 10 * x)
    np.testing.assert_allclose(total, 1.0, atol=INFERENCE_TOL)


# --- the surface's direction --------------------------------------------------------------


def test_surface_at_term_centres_is_monotone(terms: fuzzy.FuzzyTerms) -> None:
    centres = fuzzy.mamdani_mu(terms, np.linspace(0, 5, 7)[:, None], np.linspace(0, 10, 7)[None, :])
    assert np.all(np.diff(centres, axis=0) <= 1e-12)
    assert np.all(np.diff(centres, axis=1) >= -1e-12)
    assert centres[0, 6] == centres.max()  # sparse, far from the target
    assert centres[6, 0] == centres.min()  # dense, at the target
    assert centres[0, 6] > 0.9 and centres[6, 0] < 0.1
    np.testing.assert_allclose(np.diag(centres), 0.5, atol=1e-6)  # 5/6 is not a sample


def test_surface_trend_over_a_term_spacing(table: fuzzy.FuzzyStepTable) -> None:
    """Mamdani centroids are not exactly monotone even with a monotone rule table.

    Between grid nodes 0.1 apart the surface can move the "wrong" way by up to ~0.007 (where
    two neighbouring rules share a consequent; scikit-fuzzy shows the same ripple). Over one
    term spacing or more (1.0 in ObsDensity, 2.0 in PointDist; spacings 5/6 and 10/6) it is
    strictly monotone. Test both facts.
    """
    t = table.table
    assert np.diff(t, axis=0).max() < 0.01
    assert np.diff(t, axis=1).min() > -0.01
    assert np.all(t[10:, :] < t[:-10, :])  # ObsDensity +1.0 -> mu down
    assert np.all(t[:, 20:] > t[:, :-20])  # PointDist +2.0 -> mu up
    assert t[0, -1] == t.max() and t[-1, 0] == t.min()


# --- range, clamping, scalar path ---------------------------------------------------------


def test_mu_stays_in_unit_interval(table: fuzzy.FuzzyStepTable) -> None:
    assert table.table.min() >= 0.0 and table.table.max() <= 1.0
    rng = np.random.default_rng(3)
    d = rng.uniform(-10, 15, 2000)
    r = rng.uniform(-10, 25, 2000)
    mu = table.mu(d, r)
    assert mu.min() >= 0.0 and mu.max() <= 1.0


def test_inputs_outside_the_universes_are_clamped(table: fuzzy.FuzzyStepTable) -> None:
    cases = [
        ((-3.0, 20.0), (0.0, 10.0)),
        ((9.0, -1.0), (5.0, 0.0)),
        ((np.inf, -np.inf), (5.0, 0.0)),
        ((-0.5, 4.2), (0.0, 4.2)),
        ((2.2, 1e9), (2.2, 10.0)),
    ]
    for (d, r), (dc, rc) in cases:
        assert table.mu(d, r) == table.mu(dc, rc)
        assert table.mu_scalar(d, r) == table.mu_scalar(dc, rc)
    assert table.mu_scalar(0.0, 10.0) == table.table[0, -1]
    assert table.mu_scalar(5.0, 0.0) == table.table[-1, 0]


def test_scalar_path_equals_vectorised_path(table: fuzzy.FuzzyStepTable) -> None:
    rng = np.random.default_rng(11)
    d = rng.uniform(-1, 6, 500)
    r = rng.uniform(-1, 11, 500)
    d[:3] = [0.0, 5.0, 2.5]  # nodes and the upper edge
    r[:3] = [0.0, 10.0, 5.0]
    vector = table.mu(d, r)
    scalar = np.array([table.mu_scalar(a, b) for a, b in zip(d, r, strict=True)])
    # Same operations in the same order on IEEE doubles: identical results.
    np.testing.assert_array_equal(scalar, vector)
    assert isinstance(table.mu_scalar(np.float64(1.0), 2), float)


def test_mu_broadcasts_and_keeps_shape(table: fuzzy.FuzzyStepTable) -> None:
    assert table.mu(1.0, 2.0).shape == ()
    assert table.mu(np.zeros((3, 1)), np.zeros(4)).shape == (3, 4)
    assert fuzzy.mamdani_mu(fuzzy.build_fuzzy_terms(), np.zeros((2, 1)), np.ones(5)).shape == (
        2,
        5,
    )


def test_nan_is_refused(table: fuzzy.FuzzyStepTable) -> None:
    with pytest.raises(ValueError):
        table.mu(np.array([1.0, np.nan]), 2.0)
    with pytest.raises(ValueError):
        table.mu_scalar(1.0, float("nan"))


# --- construction -------------------------------------------------------------------------


def test_table_is_immutable(table: fuzzy.FuzzyStepTable) -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        table.table = np.zeros((2, 2))  # type: ignore[misc]
    with pytest.raises(ValueError):
        table.table[0, 0] = 1.0


def test_custom_grid_and_bad_arguments() -> None:
    small = fuzzy.build_fuzzy_step_table(grid=(6, 11))
    assert small.table.shape == (6, 11)
    assert small.density_axis[-1] == 5.0 and small.distance_axis[-1] == 10.0
    with pytest.raises(ValueError):
        fuzzy.build_fuzzy_step_table(grid=(1, 10))
    with pytest.raises(ValueError):
        fuzzy.build_fuzzy_terms(mu_samples=600)
    with pytest.raises(ValueError):
        fuzzy.FuzzyStepTable(np.array([0.0, 1.0, 3.0]), np.linspace(0, 10, 3), np.zeros((3, 3)))
    with pytest.raises(ValueError):
        fuzzy.FuzzyStepTable(np.linspace(0, 5, 3), np.linspace(0, 10, 3), np.zeros((3, 4)))


def test_membership_functions_are_the_described_ones(terms: fuzzy.FuzzyTerms) -> None:
    # gaussmf on the inputs, peaks evenly spaced, neighbours crossing at 0.5 (section 4.4.2).
    for universe, mfs, high in (
        (terms.density_universe, terms.density_mf, 5.0),
        (terms.distance_universe, terms.distance_mf, 10.0),
    ):
        assert mfs.shape == (7, universe.size)
        peaks = universe[mfs.argmax(axis=1)]  # nearest 0.01 sample to k * spacing
        np.testing.assert_allclose(peaks, np.linspace(0, high, 7), atol=0.006)
        spacing = high / 6
        halfway = np.interp(spacing / 2, universe, mfs[0])
        assert halfway == pytest.approx(0.5, abs=1e-3)
    # trimf on mu: peak 1 at its centre, feet at the neighbours' centres.
    np.testing.assert_allclose(terms.mu_centers, np.linspace(0, 1, 7))
    for k, centre in enumerate(terms.mu_centers):
        assert np.interp(centre, terms.mu_universe, terms.mu_mf[k]) == pytest.approx(1.0)
        for other in (k - 1, k + 1):
            if 0 <= other < 7:
                foot = terms.mu_centers[other]
                assert np.interp(foot, terms.mu_universe, terms.mu_mf[k]) == pytest.approx(0.0)


# --- normalisation helpers ----------------------------------------------------------------


def test_normalisation_helpers() -> None:
    np.testing.assert_allclose(
        fuzzy.proximity_weight([-1.0, 0.0, 0.5, 1.0, 3.0], 1.0), [1, 1, 0.5, 0, 0]
    )
    np.testing.assert_allclose(fuzzy.normalise_density([0.0, 2.5, 7.0]), [0.0, 2.5, 5.0])
    np.testing.assert_allclose(fuzzy.normalise_density(1.5, saturation=3.0), 2.5)
    np.testing.assert_allclose(
        fuzzy.normalise_distance([0.0, 50.0, 100.0, 250.0], 100.0), [0.0, 5.0, 10.0, 10.0]
    )
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError):
            fuzzy.proximity_weight(1.0, bad)
        with pytest.raises(ValueError):
            fuzzy.normalise_density(1.0, bad)
        with pytest.raises(ValueError):
            fuzzy.normalise_distance(1.0, bad)


def test_the_shipped_table_is_a_fresh_build():
    """scikit-fuzzy stays the source of truth: the package data equals a build from it.

    The axes exactly; the table to a few units in the last place: numpy's ``exp`` (inside
    ``gaussmf``) has its own float64 code for AVX-512, whose last bits differ from libm's
    (measured: a build on an AVX2 machine differs from the shipped one in 322 of 5,151 entries, by
    up to 3 ulp, alike with numpy 2.3.5, 2.4.1 and 2.4.6). Every machine
    plans with the shipped table, so results stay bit-identical by seed across machines; any
    change to the rules or terms moves entries by far more than this."""
    from uavplan.planning.fuzzy_table import load_fuzzy_step_table

    shipped = load_fuzzy_step_table()
    fresh = fuzzy.build_fuzzy_step_table()
    for name in ("density_axis", "distance_axis", "table"):
        a, b = getattr(shipped, name), getattr(fresh, name)
        assert a.dtype == b.dtype == np.float64 and a.shape == b.shape
        if name == "table":
            ulp = np.spacing(np.maximum(np.abs(a), np.abs(b)))
            assert np.all(np.abs(a - b) <= 16 * ulp), name
        else:
            assert np.array_equal(a, b), name


def test_the_regeneration_script_writes_the_same_table(tmp_path):
    from uavplan.planning.fuzzy_table import write_fuzzy_step_table

    target = tmp_path / "table.npz"
    built = write_fuzzy_step_table(target)
    with np.load(target) as arrays:
        assert np.array_equal(arrays["table"], built.table)
        assert np.array_equal(arrays["density_axis"], built.density_axis)
