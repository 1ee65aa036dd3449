"""The fuzzy adaptive step's inference system (paper section 4.4, eq. 25, Table 1).

A two-input, one-output Mamdani controller maps the surroundings of ``X_nearest`` to the
adaptive step coefficient mu; the step strategy then sets
``X_new = X_nearest + mu * (X_guided - X_nearest)`` and clamps the step to its minimum and
maximum length (that is the strategy's job, not this module's).

Variables (section 4.4.2: "after normalizing ObsDensity and PointDist, and mu, their ranges of
values are [0,5] and [0,10], and [0,1]"), seven terms each (eq. 25: NB, NM, NS, O, PS, PM, PB;
the paper's zero term "O" is spelled ``ZO`` here):

* ObsDensity on [0, 5]: ``gaussmf`` terms centred at 0, 5/6, ..., 5.
* PointDist on [0, 10]: ``gaussmf`` terms centred at 0, 10/6, ..., 10.
* mu on [0, 1]: ``trimf`` terms ``[c - 1/6, c, c + 1/6]`` centred at 0, 1/6, ..., 1.

The paper says only that it uses "the gaussmf and trimf membership functions" (4.4.2); which
shape goes on which variable and where the terms sit is in Fig. 17, which is an image the text
does not carry. Our choice: Gaussian terms on the inputs (a smooth fuzzification, hence the
smooth surface of Fig. 18) and triangles on the output; all terms evenly spaced over their
universe, each Gaussian's sigma = spacing / (2 sqrt(2 ln 2)) so that neighbouring terms cross
at membership 0.5, each triangle's feet on its neighbours' peaks. Those are MATLAB's default
placements for evenly spaced gaussmf/trimf terms, and the paper's simulations are in MATLAB.
A consequence of centroid defuzzification with these edge terms: mu stays within about
[0.077, 0.923], never reaching 0 or 1; the strategy's min/max step clamp handles the ends.

Rules: the 49 rules of Table 1 exactly (``RULE_TABLE``), "if ObsDensity is A and PointDist is
B then mu is C" (4.4.3), min for AND, clipped (min) implication, max aggregation and centroid
("centre of gravity") defuzzification -- scikit-fuzzy's Mamdani defaults.

Speed. scikit-fuzzy's ``ControlSystemSimulation`` costs about 25 ms a call, far too slow per
sample. ``build_fuzzy_step_table`` therefore evaluates the inference once, vectorised, on a
grid (``mamdani_mu``) and ``FuzzyStepTable`` interpolates it bilinearly; ``mu_scalar`` is the
per-sample path in plain Python arithmetic. The planner does not even build the table: it loads
the copy shipped with the package (``uavplan.planning.fuzzy_table``, rebuilt from scikit-fuzzy
by ``python -m uavplan.planning.fuzzy_table`` and held equal to a fresh build by a test), so
planning never imports scikit-fuzzy. ``build_control_system`` builds the very same
system with ``skfuzzy.control``; it is kept for validation (the tests hold the table against
it), because importing ``skfuzzy.control`` alone takes several hundred milliseconds.

Inputs the step strategy feeds in (the paper names them but does not define them; these are
our definitions). Let ``R`` be the sensing radius around ``X_nearest`` (we propose the
strategy's maximum step length: no obstacle farther away can touch this extension), ``gap_i``
the distance from ``X_nearest`` to obstacle i's margin-inflated surface (0 inside it):

* ObsDensity = ``normalise_density(sum_i proximity_weight(gap_i, R))`` =
  ``clip(sum_i clip(1 - gap_i / R, 0, 1), 0, 5)``: the number of obstacles within ``R``, each
  weighted by how close it is (1 touching, 0 at ``R`` or beyond), saturating at 5.
* PointDist = ``normalise_distance(|X_nearest - X_target|, |X_root - X_target|)`` =
  ``10 * clip(|X_nearest - X_target| / |X_root - X_target|, 0, 1)``. The paper defines it as
  "the distance from the node X_nearest to the target point X_goal" (4.4, 4.4.3) -- not to an
  obstacle -- and Table 1 reads that way: few obstacles and far from the target give a large
  mu ("only a few times of sampling are needed to reach the target point", 4.4.1). The target
  of a tree is the root of the opposite tree of its pair; dividing by the root-to-target
  distance makes the input scale-free (10 at the tree's root, 0 at its target).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # pragma: no cover - typing only; skfuzzy.control is slow to import
    from skfuzzy.control import ControlSystem

#: Linguistic terms of every variable, in order (eq. 25; the paper writes the zero term "O").
TERMS: tuple[str, ...] = ("NB", "NM", "NS", "ZO", "PS", "PM", "PB")

#: Universes after normalisation (section 4.4.2).
DENSITY_RANGE: tuple[float, float] = (0.0, 5.0)
DISTANCE_RANGE: tuple[float, float] = (0.0, 10.0)
MU_RANGE: tuple[float, float] = (0.0, 1.0)

#: Labels of the variables in the scikit-fuzzy control system.
DENSITY_LABEL = "ObsDensity"
DISTANCE_LABEL = "PointDist"
MU_LABEL = "mu"

# Table 1 ("Fuzzy rule table"), transcribed verbatim: row = ObsDensity term, column =
# PointDist term, both in TERMS order NB..PB; entry = the term of mu. The paper's "O" is ZO.
RULE_TABLE: tuple[tuple[str, ...], ...] = (
    #  PointDist: NB    NM    NS    ZO    PS    PM    PB
    ("ZO", "PS", "PS", "PM", "PM", "PB", "PB"),  # ObsDensity NB
    ("NS", "ZO", "PS", "PS", "PM", "PM", "PB"),  # ObsDensity NM
    ("NS", "NS", "ZO", "PS", "PS", "PM", "PM"),  # ObsDensity NS
    ("NM", "NS", "NS", "ZO", "PS", "PS", "PM"),  # ObsDensity ZO
    ("NM", "NM", "NS", "NS", "ZO", "PS", "PS"),  # ObsDensity PS
    ("NB", "NM", "NM", "NS", "NS", "ZO", "PS"),  # ObsDensity PM
    ("NB", "NB", "NM", "NM", "NS", "NS", "ZO"),  # ObsDensity PB
)

# A Gaussian's sigma for which evenly spaced neighbours cross at 0.5: sigma = spacing * this.
_HALF_CROSSING_SIGMA = 1.0 / (2.0 * math.sqrt(2.0 * math.log(2.0)))


def rule_consequents() -> NDArray[np.intp]:
    """Table 1 as term indices: ``out[i, j]`` is the mu term of (ObsDensity i, PointDist j).

    Shape (7, 7); a fresh array each call.
    """
    return np.array([[TERMS.index(term) for term in row] for row in RULE_TABLE], dtype=np.intp)


@dataclass(frozen=True, eq=False)
class FuzzyTerms:
    """Sampled membership functions of the three variables (section 4.4.2, Fig. 17).

    Attributes:
        density_universe: (Nd,) samples of ObsDensity's universe [0, 5].
        density_mf: (7, Nd) gaussmf of each term, in TERMS order.
        distance_universe: (Nr,) samples of PointDist's universe [0, 10].
        distance_mf: (7, Nr) gaussmf of each term.
        mu_universe: (Nm,) samples of mu's universe [0, 1]; every term's vertices are samples.
        mu_mf: (7, Nm) trimf of each term.
        mu_centers: (7,) evenly spaced peaks of the mu triangles; each triangle's feet are its
            neighbours' peaks (``mamdani_mu`` relies on this to integrate exactly).
    """

    density_universe: NDArray[np.float64]
    density_mf: NDArray[np.float64]
    distance_universe: NDArray[np.float64]
    distance_mf: NDArray[np.float64]
    mu_universe: NDArray[np.float64]
    mu_mf: NDArray[np.float64]
    mu_centers: NDArray[np.float64]

    def __post_init__(self) -> None:
        for name in (
            "density_universe",
            "density_mf",
            "distance_universe",
            "distance_mf",
            "mu_universe",
            "mu_mf",
            "mu_centers",
        ):
            array = np.array(getattr(self, name), dtype=np.float64)
            array.setflags(write=False)
            object.__setattr__(self, name, array)


def _gauss_terms(
    low: float, high: float, samples: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Seven evenly spaced gaussmf terms on [low, high]: universe (samples,), mfs (7, samples)."""
    import skfuzzy.membership as fuzz_mf  # imported where used: see build_fuzzy_terms

    universe = np.linspace(low, high, samples)
    centers = np.linspace(low, high, len(TERMS))
    sigma = (centers[1] - centers[0]) * _HALF_CROSSING_SIGMA
    mfs = np.stack([fuzz_mf.gaussmf(universe, float(c), float(sigma)) for c in centers])
    return universe, mfs


def build_fuzzy_terms(
    density_samples: int = 501, distance_samples: int = 1001, mu_samples: int = 601
) -> FuzzyTerms:
    """Sample the membership functions with ``skfuzzy.membership`` (gaussmf, trimf).

    The default sample counts give a 0.01 step on both inputs and 1/600 on mu.
    ``mu_samples - 1`` must be a multiple of 6 so the triangles' vertices are samples and the
    sampled trimf arrays are the triangles exactly.
    """
    if min(density_samples, distance_samples) < 2:
        raise ValueError("each input universe needs at least 2 samples")
    if mu_samples < 7 or (mu_samples - 1) % (len(TERMS) - 1):
        raise ValueError(f"mu_samples - 1 must be a positive multiple of 6, got {mu_samples}")
    import skfuzzy.membership as fuzz_mf  # slow to import (scipy, networkx): only when building

    density_universe, density_mf = _gauss_terms(*DENSITY_RANGE, density_samples)
    distance_universe, distance_mf = _gauss_terms(*DISTANCE_RANGE, distance_samples)
    mu_universe = np.linspace(*MU_RANGE, mu_samples)
    mu_centers = np.linspace(*MU_RANGE, len(TERMS))
    half = float(mu_centers[1] - mu_centers[0])
    mu_mf = np.stack(
        [
            fuzz_mf.trimf(mu_universe, [float(c) - half, float(c), float(c) + half])
            for c in mu_centers
        ]
    )
    return FuzzyTerms(
        density_universe=density_universe,
        density_mf=density_mf,
        distance_universe=distance_universe,
        distance_mf=distance_mf,
        mu_universe=mu_universe,
        mu_mf=mu_mf,
        mu_centers=mu_centers,
    )


def build_control_system(terms: FuzzyTerms) -> ControlSystem:
    """The same controller built with ``skfuzzy.control``, for validation only.

    Antecedents ``ObsDensity`` and ``PointDist``, consequent ``mu`` (centroid), the 49 rules of
    Table 1. Run it with ``skfuzzy.control.ControlSystemSimulation`` (about 25 ms a call, and
    importing ``skfuzzy.control`` costs several hundred ms, hence the import here and not at
    the top of the module).
    """
    from skfuzzy import control as ctrl

    density = ctrl.Antecedent(terms.density_universe.copy(), DENSITY_LABEL)
    distance = ctrl.Antecedent(terms.distance_universe.copy(), DISTANCE_LABEL)
    mu = ctrl.Consequent(terms.mu_universe.copy(), MU_LABEL, defuzzify_method="centroid")
    for k, term in enumerate(TERMS):
        density[term] = terms.density_mf[k].copy()
        distance[term] = terms.distance_mf[k].copy()
        mu[term] = terms.mu_mf[k].copy()
    rules = [
        ctrl.Rule(density[TERMS[i]] & distance[TERMS[j]], mu[RULE_TABLE[i][j]])
        for i in range(len(TERMS))
        for j in range(len(TERMS))
    ]
    return ctrl.ControlSystem(rules)


def mamdani_mu(terms: FuzzyTerms, obs_density: ArrayLike, point_dist: ArrayLike) -> NDArray:
    """Mamdani inference of mu, vectorised over points (sections 4.4.2-4.4.3, Table 1).

    Inputs broadcast together (any shape S) and are clamped to their universes, as
    scikit-fuzzy's simulation does. Fuzzification interpolates the sampled membership arrays
    linearly (scikit-fuzzy's ``interp_membership``); rule firing = min (AND); each mu term is
    clipped at the max firing of its rules; the clipped terms are aggregated by max; the result
    is the exact centroid of that piecewise-linear aggregate over [0, 1]. (scikit-fuzzy
    integrates the same aggregate sampled on the mu universe, so the two agree to the
    universe's resolution, ~1e-5.) Returns mu, shape S.
    """
    d = np.asarray(obs_density, dtype=np.float64)
    r = np.asarray(point_dist, dtype=np.float64)
    d, r = np.broadcast_arrays(d, r)
    shape = d.shape
    d = np.clip(d.ravel(), terms.density_universe[0], terms.density_universe[-1])
    r = np.clip(r.ravel(), terms.distance_universe[0], terms.distance_universe[-1])

    # Fuzzification, (7, P) each.
    grade_d = np.stack([np.interp(d, terms.density_universe, m) for m in terms.density_mf])
    grade_r = np.stack([np.interp(r, terms.distance_universe, m) for m in terms.distance_mf])
    # Firing of rule (i, j) "ObsDensity is T_i and PointDist is T_j": (7, 7, P).
    firing = np.minimum(grade_d[:, None, :], grade_r[None, :, :])
    # Cut of each mu term: max firing over the rules that conclude it (Table 1), (7, P).
    consequents = rule_consequents()
    cut = np.stack([firing[consequents == k].max(axis=0, initial=0.0) for k in range(len(TERMS))])

    # Exact centroid. Between neighbouring peaks c_k, c_k+1 (local t in [0, 1]) only terms k
    # and k+1 are non-zero: f(t) = max(min(a, 1 - t), min(b, t)), a, b their cuts. f is linear
    # between the breakpoints {0, 1, 1-a, b, 1/2, a, 1-b}, so trapezoids integrate it exactly.
    a = cut[:-1]  # (6, P)
    b = cut[1:]
    zeros = np.zeros_like(a)
    knots = np.sort(
        np.stack([zeros, zeros + 1.0, 1.0 - a, b, zeros + 0.5, a, 1.0 - b]), axis=0
    )  # (7, 6, P)
    values = np.maximum(np.minimum(a, 1.0 - knots), np.minimum(b, knots))
    t0, t1 = knots[:-1], knots[1:]
    f0, f1 = values[:-1], values[1:]
    dt = t1 - t0
    area = (0.5 * dt * (f0 + f1)).sum(axis=0)  # (6, P), in units of the spacing
    moment = (dt * (t0 * (2.0 * f0 + f1) + t1 * (f0 + 2.0 * f1)) / 6.0).sum(axis=0)
    spacing = terms.mu_centers[1] - terms.mu_centers[0]
    lefts = terms.mu_centers[:-1, None]
    total_area = area.sum(axis=0)
    total_moment = (lefts * area + spacing * moment).sum(axis=0)
    # total_area > 0 always: neighbouring Gaussians cross at 0.5, so some rule fires >= 0.5.
    return (total_moment / total_area).reshape(shape)


@dataclass(frozen=True, eq=False)
class FuzzyStepTable:
    """The inference surface mu(ObsDensity, PointDist) tabulated on a regular grid.

    Attributes:
        density_axis: (Gd,) evenly spaced ObsDensity values, from 0 to 5.
        distance_axis: (Gr,) evenly spaced PointDist values, from 0 to 10.
        table: (Gd, Gr) mu at every grid node.

    ``mu`` (vectorised) and ``mu_scalar`` (per sample) interpolate bilinearly with the same
    arithmetic, clamping inputs to the axes' ranges. Arrays are stored read-only.
    """

    density_axis: NDArray[np.float64]
    distance_axis: NDArray[np.float64]
    table: NDArray[np.float64]
    # Plain-Python copy for mu_scalar: (d0, d1, 1/hd, Gd-2, r0, r1, 1/hr, Gr-2, Gr, flat table).
    _scalar: tuple = field(init=False, repr=False)

    def __post_init__(self) -> None:
        axes = []
        for name in ("density_axis", "distance_axis"):
            axis = np.array(getattr(self, name), dtype=np.float64)
            if axis.ndim != 1 or axis.size < 2 or not np.all(np.isfinite(axis)):
                raise ValueError(f"{name} must be 1-D, finite, with at least 2 nodes")
            step = (axis[-1] - axis[0]) / (axis.size - 1)
            if step <= 0 or not np.allclose(np.diff(axis), step, rtol=1e-9, atol=0.0):
                raise ValueError(f"{name} must be increasing and evenly spaced")
            axis.setflags(write=False)
            object.__setattr__(self, name, axis)
            axes.append(axis)
        table = np.array(self.table, dtype=np.float64)
        if table.shape != (axes[0].size, axes[1].size) or not np.all(np.isfinite(table)):
            raise ValueError(
                f"table must be finite with shape {(axes[0].size, axes[1].size)}, got {table.shape}"
            )
        table.setflags(write=False)
        object.__setattr__(self, "table", table)
        d_axis, r_axis = axes
        scalar = (
            float(d_axis[0]),
            float(d_axis[-1]),
            (d_axis.size - 1) / float(d_axis[-1] - d_axis[0]),
            d_axis.size - 2,
            float(r_axis[0]),
            float(r_axis[-1]),
            (r_axis.size - 1) / float(r_axis[-1] - r_axis[0]),
            r_axis.size - 2,
            r_axis.size,
            tuple(table.ravel().tolist()),
        )
        object.__setattr__(self, "_scalar", scalar)

    def mu(self, obs_density: ArrayLike, point_dist: ArrayLike) -> NDArray[np.float64]:
        """Bilinear mu at broadcast-compatible inputs of any shape S; returns shape S.

        Inputs are clamped to [0, 5] and [0, 10]; NaN raises ValueError.
        """
        d0, d1, inv_hd, last_i, r0, r1, inv_hr, last_j, _, _ = self._scalar
        d = np.asarray(obs_density, dtype=np.float64)
        r = np.asarray(point_dist, dtype=np.float64)
        if np.isnan(d).any() or np.isnan(r).any():
            raise ValueError("ObsDensity and PointDist must not be NaN")
        d, r = np.broadcast_arrays(d, r)
        fd = (np.clip(d, d0, d1) - d0) * inv_hd
        fr = (np.clip(r, r0, r1) - r0) * inv_hr
        i = np.minimum(fd.astype(np.intp), last_i)
        j = np.minimum(fr.astype(np.intp), last_j)
        td = fd - i
        tr = fr - j
        t = self.table
        v00 = t[i, j]
        v01 = t[i, j + 1]
        v10 = t[i + 1, j]
        v11 = t[i + 1, j + 1]
        return (v00 * (1 - tr) + v01 * tr) * (1 - td) + (v10 * (1 - tr) + v11 * tr) * td

    def mu_scalar(self, obs_density: float, point_dist: float) -> float:
        """Bilinear mu at one point in plain Python arithmetic (about a microsecond).

        Same arithmetic as ``mu``: inputs clamped, NaN raises ValueError.
        """
        d0, d1, inv_hd, last_i, r0, r1, inv_hr, last_j, cols, flat = self._scalar
        d = float(obs_density)
        r = float(point_dist)
        if d != d or r != r:
            raise ValueError("ObsDensity and PointDist must not be NaN")
        d = d0 if d < d0 else (d1 if d > d1 else d)
        r = r0 if r < r0 else (r1 if r > r1 else r)
        fd = (d - d0) * inv_hd
        fr = (r - r0) * inv_hr
        i = int(fd)
        if i > last_i:
            i = last_i
        j = int(fr)
        if j > last_j:
            j = last_j
        td = fd - i
        tr = fr - j
        k = i * cols + j
        v00 = flat[k]
        v01 = flat[k + 1]
        v10 = flat[k + cols]
        v11 = flat[k + cols + 1]
        return (v00 * (1 - tr) + v01 * tr) * (1 - td) + (v10 * (1 - tr) + v11 * tr) * td


def build_fuzzy_step_table(
    grid: tuple[int, int] = (51, 101), terms: FuzzyTerms | None = None
) -> FuzzyStepTable:
    """Tabulate the inference surface once: ``grid`` = (Gd, Gr) nodes over [0, 5] x [0, 10].

    The default grid has a 0.1 step on both inputs. ``terms`` defaults to
    ``build_fuzzy_terms()``. The caller builds the table once and holds it.
    """
    rows, cols = grid
    if rows < 2 or cols < 2:
        raise ValueError(f"grid needs at least 2 x 2 nodes, got {grid}")
    if terms is None:
        terms = build_fuzzy_terms()
    density_axis = np.linspace(*DENSITY_RANGE, rows)
    distance_axis = np.linspace(*DISTANCE_RANGE, cols)
    table = mamdani_mu(terms, density_axis[:, None], distance_axis[None, :])
    return FuzzyStepTable(density_axis=density_axis, distance_axis=distance_axis, table=table)


def proximity_weight(gap: ArrayLike, sensing_radius: float) -> NDArray[np.float64]:
    """One obstacle's contribution to ObsDensity: ``clip(1 - gap / R, 0, 1)``.

    ``gap`` (any shape) is the distance from X_nearest to the obstacle's margin-inflated
    surface (<= 0 when inside), ``R`` = ``sensing_radius`` > 0. 1 when touching, falling
    linearly to 0 at R and beyond. Returns the shape of ``gap``.
    """
    if not sensing_radius > 0:
        raise ValueError(f"sensing_radius must be > 0, got {sensing_radius}")
    # minimum/maximum rather than np.clip: the same values at a third of the call overhead.
    return np.minimum(
        np.maximum(1.0 - np.asarray(gap, dtype=np.float64) / sensing_radius, 0.0), 1.0
    )


def normalise_density(weight_sum: ArrayLike, saturation: float = 5.0) -> NDArray[np.float64]:
    """ObsDensity on [0, 5] from an obstacle count or a sum of ``proximity_weight``.

    ``5 * clip(weight_sum / saturation, 0, 1)``: with the default saturation 5 this is the
    weighted count itself, clipped to [0, 5]. A smaller ``saturation`` reaches "dense" with
    fewer obstacles. Returns the shape of ``weight_sum``.
    """
    if not saturation > 0:
        raise ValueError(f"saturation must be > 0, got {saturation}")
    high = DENSITY_RANGE[1]
    return _clamped_fraction(weight_sum, saturation, high)


def normalise_distance(distance: ArrayLike, reference_length: float) -> NDArray[np.float64]:
    """PointDist on [0, 10]: ``10 * clip(distance / reference_length, 0, 1)``.

    ``distance`` (any shape): from X_nearest to the tree's target (section 4.4);
    ``reference_length`` > 0: the tree's root-to-target distance, so PointDist is 10 at the
    root and 0 at the target, whatever the world's scale. Returns the shape of ``distance``.
    """
    if not reference_length > 0:
        raise ValueError(f"reference_length must be > 0, got {reference_length}")
    high = DISTANCE_RANGE[1]
    return _clamped_fraction(distance, reference_length, high)


def _clamped_fraction(value: ArrayLike, reference: float, high: float):
    """``high * clip(value / reference, 0, 1)``; a Python float stays a float (the per-step
    path, where numpy's scalar overhead would dominate)."""
    if isinstance(value, float):
        return high * min(max(value / reference, 0.0), 1.0)
    return high * np.clip(np.asarray(value, dtype=np.float64) / reference, 0.0, 1.0)
