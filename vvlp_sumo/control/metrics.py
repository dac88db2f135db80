"""Per car and run: how well a platoon drove (CLOSED_LOOP.md's definitions), from the control
table (:meth:`.loop.ControlLoop.table`) after the followers started to follow.

* spacing error e_i = g_i - d(v_i): the true bumper gap against the controller's desired one
  (r + h v for the time-gap controllers, the constant spacing for PATH); RMS and max |e|;
* string stability at the leader's sinusoid frequency f0: gamma_i = A_i(f0) / A_{i-1}(f0), A the
  speed amplitude of a least-squares fit of mean + sine + cosine at f0 over the whole periods
  from one period after the sinusoid starts (stable: every gamma <= 1); the RMS of that fit's
  residual is the broadband speed fluctuation (noise-driven growth is invisible at f0);
* the braking case: ||e_i||_2 / ||e_{i-1}||_2 and the infinity-norm ratio (from the second
  follower on);
* safety: the minimum true gap, TTC (gap over closing speed while closing in) and time headway
  (gap over speed); collisions: the vehicles each car ran into (SUMO's, control_collisions.parquet,
  which lists a collision at every step the two overlap);
* comfort: RMS acceleration and jerk (the difference of successive accelerations over the
  step), peak deceleration;
* the measurements: the share of steps not ``normal`` (an outage: held, coasting, fallback,
  braking, or never measured), the longest such run [s], the time in fallback or braking [s],
  the mean age of the measurement used [s].
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from .controllers import parse_controller
from .profiles import parse_profile

#: the per-car columns (docs/control.md)
CAR_COLUMNS = (
    "vehicle",
    "position",
    "spacing_error_rms_m",
    "spacing_error_max_m",
    "gamma",
    "speed_amplitude_m_s",
    "speed_noise_rms_m_s",
    "error_l2_ratio",
    "error_inf_ratio",
    "min_gap_m",
    "min_ttc_s",
    "min_time_headway_s",
    "accel_rms_m_s2",
    "jerk_rms_m_s3",
    "peak_decel_m_s2",
    "outage_share",
    "longest_outage_s",
    "fallback_s",
    "age_mean_s",
    "collisions",
)


def car_metrics(
    table: pd.DataFrame, spacing_m, begin_s: float, dt_s: float, f0_hz: float = 0.0, f0_start_s: float = 0.0,
    collisions: pd.DataFrame | None = None,
) -> pd.DataFrame:  # fmt: skip
    """One row per platoon member of CAR_COLUMNS (the leader: its speed amplitude and comfort)."""
    t_all = table[table["time_s"] >= begin_s - 1e-9]
    rows, prev = [], None
    for vehicle, car in t_all.groupby("vehicle", sort=False):
        car = car.sort_values("time_s")
        t, v = car["time_s"].to_numpy(), car["speed_m_s"].to_numpy()
        gap, v_pred = car["gap_true_m"].to_numpy(), car["v_pred_true_m_s"].to_numpy()
        e = gap - np.asarray(spacing_m(v), float)
        amplitude, noise = _sine_fit(t, v, f0_hz, f0_start_s)
        a = car["accel_m_s2"].to_numpy()
        with np.errstate(divide="ignore", invalid="ignore"):
            ttc = np.where(v > v_pred, gap / (v - v_pred), np.nan)
            headway = np.where(v > 0, gap / v, np.nan)
        outage = ~car["mode"].isin(["normal", "leader"]).to_numpy()
        age = car["age_s"].to_numpy()
        row = {
            "vehicle": vehicle,
            "position": int(car["position"].iloc[0]),
            "spacing_error_rms_m": _rms(e),
            "spacing_error_max_m": float(np.nanmax(np.abs(e))) if np.isfinite(e).any() else np.nan,
            "gamma": _ratio(amplitude, prev["speed_amplitude_m_s"]) if prev is not None else np.nan,
            "speed_amplitude_m_s": amplitude,
            "speed_noise_rms_m_s": noise,
            "error_l2_ratio": np.nan,
            "error_inf_ratio": np.nan,
            "min_gap_m": _min(gap),
            "min_ttc_s": _min(ttc),
            "min_time_headway_s": _min(headway),
            "accel_rms_m_s2": _rms(a),
            "jerk_rms_m_s3": _rms(np.diff(a) / dt_s) if a.size > 1 else np.nan,
            "peak_decel_m_s2": float(max(0.0, -np.min(a))) if a.size else np.nan,
            "outage_share": float(outage.mean()) if car["position"].iloc[0] > 0 else np.nan,
            "longest_outage_s": _longest(outage) * dt_s if car["position"].iloc[0] > 0 else np.nan,
            "fallback_s": float(car["mode"].isin(["fallback", "brake"]).sum() * dt_s),
            "age_mean_s": float(np.mean(age[np.isfinite(age)])) if np.isfinite(age).any() else np.nan,
            "collisions": _collisions(collisions, vehicle),
            "_e": e,
        }
        if prev is not None and np.isfinite(prev["_e"]).any():
            row["error_l2_ratio"] = _ratio(_norm(e, 2), _norm(prev["_e"], 2))
            row["error_inf_ratio"] = _ratio(_norm(e, np.inf), _norm(prev["_e"], np.inf))
        rows.append(row)
        prev = row
    return pd.DataFrame(rows)[list(CAR_COLUMNS)] if rows else pd.DataFrame(columns=list(CAR_COLUMNS))


def _sine_fit(t: np.ndarray, v: np.ndarray, f0_hz: float, start_s: float) -> tuple[float, float]:
    """(amplitude at f0 [m/s], RMS of the residual [m/s]) over whole periods from one period
    after ``start_s``; (NaN, NaN) without f0 or a whole period."""
    if not f0_hz > 0:
        return np.nan, np.nan
    period = 1.0 / f0_hz
    lo = start_s + period
    n_periods = np.floor((t.max() - lo) / period + 1e-9) if t.size else 0
    if n_periods < 1:
        return np.nan, np.nan
    keep = (t >= lo - 1e-9) & (t < lo + n_periods * period - 1e-9)
    w = 2 * np.pi * f0_hz * t[keep]
    design = np.column_stack([np.ones(keep.sum()), np.sin(w), np.cos(w)])
    coef, *_ = np.linalg.lstsq(design, v[keep], rcond=None)
    residual = v[keep] - design @ coef
    return float(np.hypot(coef[1], coef[2])), float(np.sqrt(np.mean(residual**2)))


def _collisions(collisions: pd.DataFrame | None, vehicle: str) -> int:
    """The vehicles ``vehicle`` ran into (SUMO lists a collision at every step the two overlap:
    one per victim counts)."""
    if collisions is None or not len(collisions):
        return 0
    return int(collisions.loc[collisions["collider"] == vehicle, "victim"].nunique())


def _ratio(a: float, b: float) -> float:
    """a / b; NaN where b is 0 or unknown (a car ahead that did not move at f0)."""
    return float(a / b) if np.isfinite(b) and b > 0 else np.nan


def _rms(x) -> float:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x**2))) if x.size else np.nan


def _min(x) -> float:
    x = np.asarray(x, float)
    return float(np.nanmin(x)) if np.isfinite(x).any() else np.nan


def _norm(x, order) -> float:
    x = np.asarray(x, float)
    return float(np.linalg.norm(x[np.isfinite(x)], order))


def _longest(flags: np.ndarray) -> int:
    """The longest run of True."""
    if not flags.any():
        return 0
    edges = np.diff(np.r_[0, flags.astype(np.int8), 0])
    return int((np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)).max())


def run_metrics(out_dir: str | Path) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """(the control table, its per-car metrics, control_run.json) of a controlled run's folder
    (what :meth:`.loop.ControlLoop.write` wrote there)."""
    out = Path(out_dir)
    facts = json.loads((out / "control_run.json").read_text())
    table = pd.read_parquet(out / "control.parquet")
    collisions = pd.read_parquet(out / "control_collisions.parquet")
    controller = parse_controller(facts["control"])
    profile = parse_profile(facts["profile"], "control_run.json profile") if facts.get("profile") else None
    f0 = profile.frequency_hz if profile is not None and profile.kind == "sine" else 0.0
    start = profile.start_s if profile else 0.0
    cars = car_metrics(table, controller.spacing_m, facts["begin_s"], facts["step_s"], f0, start, collisions)
    return table, cars, facts
