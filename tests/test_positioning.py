"""Position estimators on exact synthetic measurements, degenerate inputs and CRLBs."""

import dataclasses

import numpy as np
import pytest

from vvlp_sumo.errors import VvlpError
from vvlp_sumo.positioning import METHODS, Estimator, Fix, PairMeasurements, get_methods, register_method
from vvlp_sumo.positioning.jacobians import bearing_gradient, fisher_crlb, range_gradient
from vvlp_sumo.reasons import Reason

L = 1.6


def exact_measurements(tx1_xy, tx2_xy, prev_tx1_xy=None, std=1e-3):
    """Exact bearings/ranges of TX 1, TX 2 at RX 1 (0, 0) and RX 2 (L, 0); (n, 2, 2) [rx, tx]."""
    tx = np.stack([tx1_xy, tx2_xy], axis=1)  # (n, tx, 2)
    rx = np.array([[0.0, 0.0], [L, 0.0]])
    rel = tx[:, None, :, :] - rx[None, :, None, :]  # (n, rx, tx, 2)
    bearing = np.arctan2(rel[..., 0], rel[..., 1])
    rng = np.hypot(rel[..., 0], rel[..., 1])
    n = tx.shape[0]
    if prev_tx1_xy is None:
        prev_b = prev_r = np.full_like(bearing, np.nan)
        disp = np.full((n, 2), np.nan)
    else:
        prev = exact_measurements(prev_tx1_xy, tx2_xy)
        prev_b, prev_r = prev.bearing_rad, prev.range_m
        disp = tx1_xy - prev_tx1_xy
    return PairMeasurements(
        bearing,
        np.full_like(bearing, std),
        rng,
        np.full_like(rng, std),
        np.full(n, L),
        prev_b,
        prev_r,
        np.hypot(disp[:, 0], disp[:, 1]),
        np.arctan2(disp[:, 1], disp[:, 0]),
    )


TX1 = np.array([[-1.0, 5.0], [0.3, 8.0], [2.5, 12.0], [-3.0, 10.0]])


@pytest.mark.parametrize(
    "name", ["direct_bearing", "direct_range", "hybrid", "differential_bearing", "differential_range"]
)
def test_classical_methods_are_exact_on_exact_parallel_measurements(name):
    m = exact_measurements(TX1, TX1 + [L, 0.0])  # parallel, TX separation = L
    fix = METHODS[name].estimate(m)
    assert np.all(fix.reason == Reason.OK)
    np.testing.assert_allclose(np.column_stack([fix.x_m, fix.y_m]), TX1, atol=1e-9)


@pytest.mark.parametrize("name", ["running_bearing", "running_range"])
def test_running_fixes_are_exact_with_exact_displacement(name):
    prev = TX1 - np.array([[0.05, 0.02], [0.04, 0.0], [-0.03, 0.03], [0.06, -0.01]])
    m = exact_measurements(TX1, TX1 + [1.5, 0.0], prev_tx1_xy=prev)
    fix = METHODS[name].estimate(m)
    assert np.all(fix.reason == Reason.OK)
    np.testing.assert_allclose(np.column_stack([fix.x_m, fix.y_m]), TX1, atol=1e-6)


def test_direct_methods_do_not_need_parallel_vehicles():
    h = np.radians(12.0)
    tx2 = TX1 + 1.5 * np.array([np.cos(h), -np.sin(h)])
    m = exact_measurements(TX1, tx2)
    for name in ("direct_bearing", "direct_range", "hybrid"):
        fix = METHODS[name].estimate(m)
        np.testing.assert_allclose(np.column_stack([fix.x_m, fix.y_m]), TX1, atol=1e-9)
    biased = METHODS["differential_range"].estimate(m)
    assert np.nanmax(np.abs(biased.y_m - TX1[:, 1])) > 0.05  # the parallel assumption bites


def test_missing_and_degenerate_inputs_give_nan_with_reason():
    m = exact_measurements(TX1, TX1 + [L, 0.0])
    b = m.bearing_rad.copy()
    b[0, 1, 0] = np.nan  # RX 2 does not see TX 1
    b[1, 1, 0] = b[1, 0, 0]  # parallel bearings
    r = m.range_m.copy()
    r[2, 1, 0] = r[2, 0, 0] + 2 * L  # no circle intersection
    bad = dataclasses.replace(m, bearing_rad=b, range_m=r)
    fb, fr = METHODS["direct_bearing"].estimate(bad), METHODS["direct_range"].estimate(bad)
    fh = METHODS["hybrid"].estimate(bad)
    assert fb.reason[0] == Reason.NO_SECOND_LINK and np.isnan(fb.x_m[0])
    assert fb.reason[1] == Reason.DEGENERATE_GEOMETRY and np.isnan(fb.y_m[1])
    # circles that do not meet: NO_INTERSECTION, for trilateration and the hybrid built on it
    # (its bearing fix of row 2 exists), the bearings' own reasons kept where they fail
    assert fr.reason[2] == Reason.NO_INTERSECTION and np.isnan(fr.y_m[2])
    assert fh.reason.tolist()[:3] == [Reason.NO_SECOND_LINK, Reason.DEGENERATE_GEOMETRY, Reason.NO_INTERSECTION]
    assert np.all(METHODS["running_bearing"].estimate(m).reason == Reason.NO_SECOND_LINK)


def first_pair(m: PairMeasurements) -> PairMeasurements:
    return PairMeasurements(*(a[:1] if np.ndim(a) else a for a in (getattr(m, f) for f in m.__dataclass_fields__)))


def test_crlb_matches_sampled_spread_of_linearised_estimators():
    """Small Gaussian noise on exact measurements: each classical method's spread meets its bound."""
    rng = np.random.default_rng(3)
    n = 20000
    tx1 = np.tile([0.4, 7.0], (n, 1))
    base = exact_measurements(tx1, tx1 + [L, 0.0], std=2e-4)
    noisy = PairMeasurements(
        base.bearing_rad + 2e-4 * rng.standard_normal(base.bearing_rad.shape),
        base.bearing_std_rad,
        base.range_m + 2e-4 * rng.standard_normal(base.range_m.shape),
        base.range_std_m,
        base.rx_separation_m,
        base.prev_bearing_rad,
        base.prev_range_m,
        base.displacement_m,
        base.displacement_angle_rad,
    )
    tol = 4 * np.sqrt(1 / (2 * n))
    for name in ("direct_bearing", "direct_range", "hybrid", "differential_bearing", "differential_range"):
        est = METHODS[name]
        fix = est.estimate(noisy)
        cx, cy = est.crlb_xy_m2(tx1[:1], first_pair(base))
        assert abs(np.std(fix.x_m) / np.sqrt(cx[0]) - 1) < tol, name
        assert abs(np.std(fix.y_m) / np.sqrt(cy[0]) - 1) < tol, name


def test_running_fix_without_baseline_is_degenerate():
    m = exact_measurements(TX1, TX1 + [1.5, 0.0], prev_tx1_xy=TX1 - [0.05, 0.0])
    still = dataclasses.replace(m, displacement_std_m=0.02)
    assert np.all(METHODS["running_bearing"].estimate(still).reason == Reason.DEGENERATE_GEOMETRY)


def test_registry_and_unknown_names():
    from vvlp_sumo.positioning import BUILTIN_METHODS, SURVEY_METHODS

    # "all" is the built-in set: the survey's seven and our fused estimator, whatever else registers
    assert [e.name for e in get_methods("all")] == list(BUILTIN_METHODS) == [*SURVEY_METHODS, "fused"]
    assert [e.name for e in get_methods("hybrid,direct_range")] == ["hybrid", "direct_range"]
    with pytest.raises(VvlpError, match="triangulation"):
        get_methods("triangulation")


def noisy(m: PairMeasurements, std_bearing_rad: float, std_range_m: float, rng) -> PairMeasurements:
    """Gaussian noise of the given stds on exact measurements (stds reported as such)."""
    s = m.bearing_rad.shape
    return PairMeasurements(
        m.bearing_rad + std_bearing_rad * rng.standard_normal(s),
        np.full(s, std_bearing_rad),
        m.range_m + std_range_m * rng.standard_normal(s),
        np.full(s, std_range_m),
        m.rx_separation_m,
        m.prev_bearing_rad,
        m.prev_range_m,
        m.displacement_m,
        m.displacement_angle_rad,
    )


def test_fused_recovers_position_heading_and_separation_from_exact_measurements():
    h, w = np.radians([12.0, -8.0, 0.0, 25.0]), np.array([1.5, 1.4, 1.7, 1.6])
    # stds of 1 um / 1 urad: the weak heading and separation priors pull by ~1e-11 m
    m = exact_measurements(TX1, TX1 + w[:, None] * np.column_stack([np.cos(h), -np.sin(h)]), std=1e-6)
    fix, psi, sep = METHODS["fused"].estimate_full(m)
    np.testing.assert_allclose(np.column_stack([fix.x_m, fix.y_m]), TX1, atol=1e-7)
    np.testing.assert_allclose(psi, h, atol=1e-7)
    np.testing.assert_allclose(sep, w, atol=1e-7)


def test_fused_gradient_is_the_derivative_of_its_likelihood():
    """The kernel's J^T W r (with priors) equals minus the numerical gradient of the negative
    log-likelihood it returns, in all four unknowns (checks the hand-written Jacobian)."""
    from vvlp_sumo.positioning.fused import _links, _normal_equations

    rng = np.random.default_rng(5)
    m = noisy(exact_measurements(TX1, TX1 + [1.5, 0.2]), 1e-2, 0.05, rng)
    b, bs, r, rs, sep = _links(m)
    info, grad = np.empty((4, 4)), np.empty(4)
    for i, p in enumerate(np.column_stack([TX1 + 0.03, np.full(4, 0.1), np.full(4, 1.45)])):
        _normal_equations(*p, sep[i], b, bs, r, rs, i, info, grad, True)
        numeric = np.empty(4)
        for k in range(4):
            dp = np.zeros(4)
            dp[k] = 1e-6
            f = lambda q: _normal_equations(*q, sep[i], b, bs, r, rs, i, np.empty((4, 4)), np.empty(4), True)
            numeric[k] = (f(p + dp) - f(p - dp)) / 2e-6
        np.testing.assert_allclose(grad, -numeric, rtol=1e-5, atol=1e-6 * np.abs(numeric).max())
        assert np.all(np.linalg.eigvalsh(info) > 0)  # information of 8 links plus priors


def test_fused_reaches_the_ml_fix_for_far_targets():
    """At 38-47 m the links barely fix the target's heading and light separation; plain
    Gauss-Newton (6 steps, no backtracking) left 13 of these 4000 rows up to 2.9 sigma from the
    ML fix. Every row must end within the stopping rule's own scale (a last step below 0.1 sigma)
    of the fully converged optimum (500 steps, no stopping rule, from the returned fix)."""
    from vvlp_sumo.positioning.fused import _crlb_xy, _gauss_newton, _links

    rng = np.random.default_rng(7)
    n = 4000
    tx1 = np.column_stack([rng.uniform(-6, 6, n), rng.uniform(38, 47, n)])
    h = rng.normal(0, np.radians(3), n)
    m = noisy(exact_measurements(tx1, tx1 + 1.5 * np.column_stack([np.cos(h), -np.sin(h)])), 2e-3, 0.1, rng)
    fix, psi, sep = METHODS["fused"].estimate_full(m)
    p = np.column_stack([fix.x_m, fix.y_m, psi, sep])
    assert np.isfinite(p).all()
    ml = p.copy()
    _gauss_newton(ml, np.ones(n, bool), *_links(m), 500, -1.0)
    cx, cy = np.empty(n), np.empty(n)
    _crlb_xy(ml, *_links(m), cx, cy)
    off_sigma = np.hypot((p[:, 0] - ml[:, 0]) / np.sqrt(cx), (p[:, 1] - ml[:, 1]) / np.sqrt(cy))
    assert off_sigma.max() < 0.1
    assert np.all(sep > 0)


def test_fused_leaves_the_mirrored_parameterisation():
    """(psi + pi, -W) places TX 2 where (psi, W) does; from a start in that mirrored half-space
    (as a far target's hybrid start can be) the fix ends at the physical W > 0, psi ~ 0."""
    from vvlp_sumo.positioning.fused import _gauss_newton, _links

    tx1 = np.array([[1.0, 45.0]])
    m = noisy(exact_measurements(tx1, tx1 + [1.5, 0.0]), 2e-3, 0.1, np.random.default_rng(2))
    p = np.array([[1.0, 45.0, np.pi - 0.05, -1.5]])
    _gauss_newton(p, np.ones(1, bool), *_links(m), 20, 1e-2)
    assert p[0, 3] > 0 and abs(p[0, 2]) < np.radians(30)


#: Subsets of TX 1's links (rx, kind) that determine TX 1 on their own; every other link (TX 2's
#: included) is missing. kind: "b" bearing, "r" range.
TX1_SUBSETS = {
    "bearings at both RXs": (("0", "b"), ("1", "b")),
    "ranges at both RXs": (("0", "r"), ("1", "r")),
    "bearing and range at RX 1 only": (("0", "b"), ("0", "r")),
    "bearing and range at RX 2 only": (("1", "b"), ("1", "r")),
    "bearing at RX 1, range at RX 2": (("0", "b"), ("1", "r")),
    "bearing at RX 2, range at RX 1": (("1", "b"), ("0", "r")),
}


def only_links(m: PairMeasurements, keep) -> PairMeasurements:
    """``m`` with every measurement missing except TX 1's links in ``keep`` ((rx, kind) pairs)."""
    b, bs = np.full_like(m.bearing_rad, np.nan), np.full_like(m.bearing_rad, np.nan)
    r, rs = np.full_like(m.range_m, np.nan), np.full_like(m.range_m, np.nan)
    for rx, kind in keep:
        i = int(rx)
        if kind == "b":
            b[:, i, 0], bs[:, i, 0] = m.bearing_rad[:, i, 0], m.bearing_std_rad[:, i, 0]
        else:
            r[:, i, 0], rs[:, i, 0] = m.range_m[:, i, 0], m.range_std_m[:, i, 0]
    return PairMeasurements(
        b, bs, r, rs, m.rx_separation_m, m.prev_bearing_rad, m.prev_range_m, m.displacement_m, m.displacement_angle_rad
    )


@pytest.mark.parametrize("subset", list(TX1_SUBSETS))
def test_fused_fixes_tx1_from_any_subset_that_determines_it(subset):
    """docs/positioning.md: any links that fix TX 1 give a fused fix, a single RX's bearing and
    range included; exact measurements give TX 1 exactly, and its bound is finite."""
    m = only_links(exact_measurements(TX1, TX1 + [1.5, 0.0], std=1e-4), TX1_SUBSETS[subset])
    fix = METHODS["fused"].estimate(m)
    assert np.all(fix.reason == Reason.OK), (subset, fix.reason)
    np.testing.assert_allclose(np.column_stack([fix.x_m, fix.y_m]), TX1, atol=1e-7)
    cx, cy = METHODS["fused"].crlb_xy_m2(TX1, m, TX1 + [1.5, 0.0])
    assert np.all(np.isfinite(cx) & np.isfinite(cy) & (cx > 0) & (cy > 0)), subset


def test_fused_without_a_determining_subset_has_no_fix():
    """One bearing of TX 1 alone (with all of TX 2's links) does not determine TX 1 (the priors on
    heading and separation are weak): NaN with NO_SECOND_LINK, not a prior-driven guess."""
    m = exact_measurements(TX1, TX1 + [1.5, 0.0], std=1e-4)
    b = m.bearing_rad.copy()
    b[:, 1, 0] = np.nan
    r = m.range_m.copy()
    r[:, :, 0] = np.nan
    fix = METHODS["fused"].estimate(dataclasses.replace(m, bearing_rad=b, range_m=r))
    assert np.all(fix.reason == Reason.NO_SECOND_LINK) and np.all(np.isnan(fix.x_m))


class PolarFromRx1(Estimator):
    """A method of one's own, through the public interface only: TX 1 from its bearing and range
    at RX 1 (the polar fix), with its CRLB from the public Jacobian helpers."""

    name = "toy_polar"
    reference = "test"
    needs = "bearing and range of TX 1 at RX 1"

    def estimate(self, m: PairMeasurements) -> Fix:
        th, d = m.bearing_rad[:, 0, 0], m.range_m[:, 0, 0]
        missing = ~np.isfinite(th) | ~np.isfinite(d)
        return Fix.from_xy(d * np.sin(th), d * np.cos(th), missing, np.zeros(len(th), bool))

    def crlb_xy_m2(self, tx1_xy, m, tx2_xy=None):
        x, y = tx1_xy[:, 0], tx1_xy[:, 1]
        return fisher_crlb(
            bearing_gradient(x, y, 0.0),
            range_gradient(x, y, 0.0),
            m.bearing_std_rad[:, 0, 0] ** 2,
            m.range_std_m[:, 0, 0] ** 2,
        )


@pytest.fixture
def toy_method():
    est = register_method(PolarFromRx1())
    yield est
    del METHODS[est.name]  # the registry is a plain public dict


def test_a_registered_method_runs_in_the_replay_and_in_sumo(toy_method, tmp_path):
    """A method registered through the public interface runs everywhere a built-in one does: the
    relative-trajectory replay (ES2's lane change) and a SUMO run, meeting its own CRLB."""
    from vvlp_sumo.config import preset
    from vvlp_sumo.cosim.runner import SumoRun
    from vvlp_sumo.cosim.scenarios import resolve_scenario
    from vvlp_sumo.paper.es2 import es2_config, es2_trajectory
    from vvlp_sumo.recorder import read_table
    from vvlp_sumo.relative import replay

    cfg = preset("physics")
    res = replay(es2_trajectory(), es2_config(cfg), get_methods("toy_polar,hybrid"), 400, seed=1)
    x, y, reason = res.fixes["toy_polar"]
    assert (reason == Reason.OK).mean() > 0.99
    ratio = np.hypot(np.std(x, axis=0, ddof=1), np.std(y, axis=0, ddof=1)) / np.sqrt(
        res.crlb_xy_m2["toy_polar"].sum(-1)
    )
    assert np.all(np.abs(np.log(ratio)) < 0.25)  # 400 iterations: sampling sd of a std ~3.5 %
    out = tmp_path / "toy"
    with SumoRun(resolve_scenario("lane_change"), cfg, get_methods("toy_polar"), duration_s=1.0, out_dir=out) as run:
        run.run()
    est = read_table(out, "estimates")
    assert set(est.method) == {"toy_polar"} and (est.reason == Reason.OK).mean() > 0.9
    assert np.isfinite(est.sqrt_crlb_m).all()


def test_register_method_refuses_bad_or_taken_names():
    with pytest.raises(VvlpError, match="taken"):
        register_method(METHODS["hybrid"])
    with pytest.raises(VvlpError, match="Estimator"):
        register_method(object())

    class NoBound(Estimator):
        name = "no_bound"

        def estimate(self, m):
            return None

    with pytest.raises(VvlpError, match="crlb_xy_m2"):
        register_method(NoBound())


def test_a_fix_beyond_what_the_receivers_see_is_implausible():
    """The pair stage's gate: a fix beyond the maximum range (+ 10 m) or outside both receivers'
    FoV (+ 10 deg) keeps its coordinates but is coded IMPLAUSIBLE; one inside is left alone."""
    from vvlp_sumo import pair_stage
    from vvlp_sumo.config import preset

    cfg = preset("physics")  # 50 m, +-53 deg
    x = np.array([0.5, 0.0, 0.0, 30.0, 15.0, np.nan])
    y = np.array([40.0, 59.0, 61.0, 10.0, 15.0, np.nan])  # far, at the FoV edge (45 deg: inside)
    fix = Fix(x, y, np.array([0, 0, 0, 0, 0, Reason.NO_SECOND_LINK], np.int8))
    gated = pair_stage.gate_implausible(cfg, fix, np.full(6, 1.6))
    assert list(gated.reason) == [0, 0, Reason.IMPLAUSIBLE, Reason.IMPLAUSIBLE, 0, Reason.NO_SECOND_LINK]
    np.testing.assert_array_equal(gated.x_m, x)  # coordinates kept


def test_running_range_roots_physics_and_survey():
    """Two circle intersections (|p| = r1, |p - D| = r0): ``larger_y`` takes the one in front with
    the larger y and gives no fix where the circles miss each other; the survey's convention clips
    cos(psi) to [-1, 1] (the point on the displacement line) and always takes the '+' root (the
    displacement's direction turned counter-clockwise)."""
    rr = METHODS["running_range"]
    # target at (3, 4) moved by D = (0, 0.5): the mirror root about D's line is (-3, 4): same y;
    # move it diagonally so the roots differ in y: D = (0.4, 0.4), roots p and its mirror
    p, prev = np.array([[3.0, 4.0]]), np.array([[2.6, 3.6]])
    m = exact_measurements(p, p + [1.5, 0.0], prev_tx1_xy=prev)
    fix = rr.estimate(m)
    assert np.allclose([fix.x_m[0], fix.y_m[0]], p[0], atol=1e-9)  # larger y: the truth here
    u = (p - prev)[0] / np.hypot(*(p - prev)[0])
    mirror = 2 * (p[0] @ u) * u - p[0]  # p reflected about D's line
    assert mirror[1] < p[0, 1]
    survey = rr.estimate(dataclasses.replace(m, running_range_root="survey_plus_clipped"))
    plus = p[0] if (u[0] * p[0, 1] - u[1] * p[0, 0]) > 0 else mirror  # counter-clockwise of D
    assert np.allclose([survey.x_m[0], survey.y_m[0]], plus, atol=1e-9)
    # circles that miss (the current range much longer than the previous one plus |D|)
    miss = dataclasses.replace(m, range_m=m.range_m * 2.0)
    assert rr.estimate(miss).reason[0] == Reason.NO_INTERSECTION
    clipped = rr.estimate(dataclasses.replace(miss, running_range_root="survey_plus_clipped"))
    r1 = miss.range_m[0, 0, 0]
    assert clipped.reason[0] == Reason.OK and np.isclose(np.hypot(clipped.x_m[0], clipped.y_m[0]), r1)
    assert abs(clipped.x_m[0] * u[1] - clipped.y_m[0] * u[0]) < 1e-9  # on the displacement line


def test_a_fix_without_a_finite_bound_does_not_count():
    """Rows whose bound is not finite (here a bearing known to no precision, std infinite: the
    Fisher information of direct bearing is singular) keep their coordinates but are marked
    DEGENERATE_GEOMETRY by the pair stage, so that reason OK always carries a finite bound; the
    other rows are untouched."""
    from vvlp_sumo.config import preset
    from vvlp_sumo.pair_stage import fixes_and_bounds, sqrt_crlb_m

    tx1 = TX1
    pm = exact_measurements(tx1, tx1 + [1.6, 0.0])
    std = pm.bearing_std_rad.copy()
    std[1] = np.inf  # row 1: no information in its bearings
    pm = dataclasses.replace(pm, bearing_std_rad=std)
    tx_mid = np.concatenate([np.stack([tx1, tx1 + [1.6, 0.0]], axis=1), np.zeros((len(tx1), 2, 1))], axis=-1)
    fixes, bounds = fixes_and_bounds(preset("physics"), pm, get_methods("direct_bearing"), tx_mid)
    fix, bound = fixes["direct_bearing"], sqrt_crlb_m(bounds["direct_bearing"])
    assert not np.isfinite(bound[1]) and np.isfinite(fix.x_m[1]) and fix.reason[1] == Reason.DEGENERATE_GEOMETRY
    others = np.arange(len(tx1)) != 1
    assert (fix.reason[others] == Reason.OK).all() and np.isfinite(bound[others]).all()
    np.testing.assert_allclose(np.column_stack([fix.x_m, fix.y_m]), tx1, atol=1e-9)
