"""The run report: streamed part by part (bounded memory), against all-at-once references."""

import numpy as np
import pandas as pd
import pytest

from vvlp_sumo.config import preset
from vvlp_sumo.cosim.runner import SumoRun
from vvlp_sumo.cosim.scenarios import resolve_scenario
from vvlp_sumo.positioning import get_methods
from vvlp_sumo.reasons import Reason
from vvlp_sumo.recorder import read_table
from vvlp_sumo.report.run_report import ERROR_EDGES_M, PAIR_KEYS, write_report


def reference_episodes(est: pd.DataFrame, period_s: float) -> pd.DataFrame:
    """Episodes of the whole table at once (the report's definition, written plainly): maximal
    runs of OK rows per (pair, method) with gaps of at most 1.5 periods; the end reason is the
    next row's reason if it follows within 1.5 periods, else LEFT_VIEW."""
    out = []
    for key, g in est.sort_values("time_s").groupby(PAIR_KEYS, observed=True):
        t, ok, reason = g.time_s.to_numpy(), (g.reason == Reason.OK).to_numpy(), g.reason.to_numpy()
        i = 0
        while i < len(g):
            if not ok[i]:
                i += 1
                continue
            j = i
            while j + 1 < len(g) and ok[j + 1] and t[j + 1] - t[j] <= 1.5 * period_s:
                j += 1
            nxt = j + 1 < len(g) and t[j + 1] - t[j] <= 1.5 * period_s
            out.append(
                dict(
                    zip(PAIR_KEYS, map(str, key)),
                    begin_s=t[i],
                    end_s=t[j],
                    n_fixes=j - i + 1,
                    end_reason=Reason(reason[j + 1]).name if nxt else "LEFT_VIEW",
                    min_error_m=np.nanmin(g.error_m.to_numpy()[i : j + 1]),
                    max_error_m=np.nanmax(g.max_error_m.to_numpy()[i : j + 1]),
                )
            )
            i = j + 1
    return pd.DataFrame(out)


@pytest.fixture(scope="module")
def small_parts_run(tmp_path_factory):
    """The lane change with parts of 300 rows (dozens of parts, pairs spanning their borders),
    the target hidden part of the time so that episodes end and restart."""
    out = tmp_path_factory.mktemp("rep") / "lc"
    cfg = preset("physics").replace({"daylight.condition": "direct_sun", "weather.condition": "fog"})
    with SumoRun(
        resolve_scenario("lane_change"),
        cfg,
        get_methods("direct_bearing,hybrid,fused"),
        duration_s=8.0,
        out_dir=out,
        chunk_rows=300,
    ) as run:
        run.run()
    return out


def test_streamed_episodes_equal_the_all_at_once_ones(small_parts_run):
    write_report(small_parts_run)
    est = read_table(small_parts_run, "estimates")
    assert len(list((small_parts_run / "estimates").glob("part-*.parquet"))) > 10
    ref = reference_episodes(est, 0.01)
    got = pd.read_parquet(small_parts_run / "episodes.parquet")
    assert (ref.end_reason != "LEFT_VIEW").any() and len(ref) > 5  # episodes end inside the run too
    cols = PAIR_KEYS + ["begin_s", "end_s", "n_fixes", "end_reason", "min_error_m", "max_error_m"]
    norm = lambda f: f[cols].astype({k: str for k in PAIR_KEYS}).sort_values(cols).reset_index(drop=True)
    pd.testing.assert_frame_equal(norm(got), norm(ref), check_dtype=False)


def test_summary_quantiles_match_the_exact_ones_to_the_histogram_bin(small_parts_run):
    text, _ = write_report(small_parts_run)
    est = read_table(small_parts_run, "estimates")
    ok = est[est.reason == Reason.OK]
    width = ERROR_EDGES_M[1] / ERROR_EDGES_M[0]  # relative width of a bin
    for m, g in ok.groupby("method", observed=True):
        line = next(ln for ln in text.splitlines() if ln.startswith(str(m) + " "))
        values = line.split()
        median = float(values[4])
        exact = float(np.median(g.error_m))
        assert abs(np.log(median / exact)) < np.log(width) + 5e-3  # + the printed 3 digits


def test_implausible_fixes_are_kept_but_not_counted(tmp_path):
    """A run folder with four rows of one method, one of them an IMPLAUSIBLE fix 2 700 km off:
    the summary counts 3 fixes of 4 pair-instants (availability 0.75), implausible share 0.25, and
    its errors and CDF come from the three plausible fixes only."""
    from vvlp_sumo.recorder import Recorder

    cats = lambda v: pd.Categorical(v)
    frame = pd.DataFrame(
        {
            "time_s": [0.01, 0.02, 0.03, 0.04],
            "ego": cats(["a"] * 4),
            "target": cats(["b"] * 4),
            "ego_face": cats(["front"] * 4),
            "target_face": cats(["rear"] * 4),
            "method": cats(["hybrid"] * 4),
            "reason": np.array([0, 0, Reason.IMPLAUSIBLE, 0], np.int8),
            "error_m": [0.01, 0.02, 2.7e6, 0.03],
            "max_error_m": [0.02, 0.03, 2.7e6, 0.04],
            "distance_m": [10.0] * 4,
        }
    )
    rec = Recorder(tmp_path, {"config": preset("physics").to_dict(), "methods": ["hybrid"], "seed": 0})
    rec.add("estimates", frame)
    rec.close("complete", sim_time_s=0.05, begin_s=0.0)
    text, paths = write_report(tmp_path)
    row = next(ln for ln in text.splitlines() if ln.startswith("hybrid ")).split()
    n, availability, implausible, median = int(row[1]), float(row[2]), float(row[3]), float(row[4])
    assert (n, availability, implausible) == (4, 0.75, 0.25)
    assert median == pytest.approx(0.02, rel=0.02)
    assert (tmp_path / "error_cdf.png").is_file()


def test_the_outage_cdf_drawn_per_distinct_duration_is_the_empirical_cdf():
    """The study report's outage CDF (one corner per distinct duration) is, at every duration
    and between them, the share of outages at most that long, and starts at 1 / n."""
    from vvlp_sumo.report.study_report import _cdf_steps

    rng = np.random.default_rng(3)
    d = 0.25 * rng.integers(1, 40, 2000)  # whole numbers of 0.25 s instants: many ties
    x, y = _cdf_steps(d)
    assert (x[0], y[0]) == (d.min(), 1 / d.size) and x.size == np.unique(d).size + 1
    q = np.r_[np.unique(d), np.unique(d) + 0.1]
    drawn = y[np.searchsorted(x, q, side="right") - 1]  # a post-step line's height at q
    np.testing.assert_array_equal(drawn, (d[None, :] <= q[:, None]).sum(axis=1) / d.size)
    assert _cdf_steps(np.zeros(0))[0].size == 0


def test_the_cell_maps_lanes_are_the_ones_near_its_cells_each_ended_by_a_break():
    """The grey lanes beneath a cell map: one polyline of the lanes whose bounding box reaches
    within the margin of the cells' extent (one crossing the extent with no point inside it
    included), each followed by a NaN row (a break the renderer does not draw); lanes of fewer
    than two points left out."""
    from vvlp_sumo.report.cell_map import _lanes_path

    inside = np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 1.0]])
    across = np.array([[-50.0, 5.0], [50.0, 5.0]])  # both ends outside in x, the line through it
    near = np.array([[14.0, 0.0], [14.0, 3.0]])  # 4 m beyond x1 = 10, within the 5 m margin
    far = np.array([[30.0, 0.0], [31.0, 0.0]])
    point = np.array([[2.0, 2.0]])
    xy = _lanes_path([inside, far, across, point, near], (0.0, 10.0, 0.0, 10.0), 5.0)
    gap = np.full((1, 2), np.nan)
    np.testing.assert_array_equal(xy, np.concatenate([inside, gap, across, gap, near, gap]))
    assert _lanes_path([far, point], (0.0, 10.0, 0.0, 10.0), 5.0).shape == (0, 2)
    assert _lanes_path([], (0.0, 10.0, 0.0, 10.0), 5.0).shape == (0, 2)
