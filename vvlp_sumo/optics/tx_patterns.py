"""TX radiation patterns: radiant intensity I [W/sr] toward a direction given in the TX frame.

Directions are given by two angles in the lamp's own frame (the photometric H-V convention):
``h_rad`` horizontal angle from the boresight, positive to the right as seen from behind the
lamp looking along its boresight; ``v_rad`` vertical angle (elevation), positive up. A unit
direction is (right, forward, up) = (sin h cos v, cos h cos v, sin v), so the 3-D angle phi from
the boresight satisfies cos phi = cos h cos v.

Every pattern is normalised so that the integral of I over the sphere equals P_tx (PHYSICS.md 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from ..errors import VvlpError


def lambertian_order(half_power_angle_rad: float, rounding: str = "exact") -> float:
    """Lambertian order m = -ln 2 / ln cos(Phi) for half-power angle Phi.

    ``rounding="truncate"`` reproduces the survey simulator's ``int()`` (SURVEY_PRESET.md 3):
    m = 11 for 20 deg instead of 11.1.
    """
    if not 0.0 < half_power_angle_rad < np.pi / 2:
        raise VvlpError(f"half-power angle {np.degrees(half_power_angle_rad):g} deg: expected (0, 90)")
    m = -np.log(2.0) / np.log(np.cos(half_power_angle_rad))
    return float(int(m)) if rounding == "truncate" else float(m)


@dataclass(frozen=True)
class LambertianPattern:
    """Generalised Lambertian: I(phi) = P_tx (m+1)/(2 pi) cos^m(phi) for phi < 90 deg (Eq. 3)."""

    power_w: float
    order: float

    def intensity_w_per_sr(self, h_rad: np.ndarray, v_rad: np.ndarray) -> np.ndarray:
        # the angle phi off the boresight: cos phi = cos h cos v; |h| > 90 deg (behind the lamp)
        # makes cos h < 0; |v| <= 90 deg always.
        cos_phi = np.cos(h_rad) * np.cos(v_rad)
        return self.intensity_at_cos(np.where(np.abs(h_rad) < np.pi / 2, cos_phi, 0.0))

    def intensity_at_cos(self, cos_phi: np.ndarray) -> np.ndarray:
        """I [W/sr] at cos phi of the angle off the boresight; 0 at and beyond 90 deg."""
        cos_phi = np.where(cos_phi > 0.0, cos_phi, 0.0)
        return self.power_w * (self.order + 1.0) / (2.0 * np.pi) * cos_phi**self.order

    def intensity_toward(self, geom) -> np.ndarray:
        """I [W/sr] toward the receivers of ``geom`` (a channel.LinkGeometry): Eq. 3 needs only
        cos phi, the TX->RX direction along the boresight (no angles)."""
        return self.intensity_at_cos(geom.boresight_cos)


@dataclass(frozen=True, eq=False)
class TabulatedPattern:
    """Relative intensity on a (vertical x horizontal) angle grid, bilinear, zero outside.

    Normalised on construction (:func:`tabulated_pattern`) so that the sphere integral of the
    bilinear interpolant equals ``power_w``.
    """

    power_w: float
    horizontal_angle_rad: np.ndarray
    vertical_angle_rad: np.ndarray
    intensity_table_w_per_sr: np.ndarray  # shape (n_vertical, n_horizontal)

    @cached_property
    def _interpolator(self) -> RegularGridInterpolator:
        return RegularGridInterpolator(
            (self.vertical_angle_rad, self.horizontal_angle_rad),
            self.intensity_table_w_per_sr,
            method="linear",
            bounds_error=False,
            fill_value=0.0,
        )

    def intensity_toward(self, geom) -> np.ndarray:
        """I [W/sr] toward the receivers of ``geom`` (a channel.LinkGeometry), at its (h, v)."""
        return self.intensity_w_per_sr(*geom.tx_frame_angles_rad())

    def intensity_w_per_sr(self, h_rad: np.ndarray, v_rad: np.ndarray) -> np.ndarray:
        interp = self._interpolator
        h, v = np.broadcast_arrays(np.asarray(h_rad, float), np.asarray(v_rad, float))
        return interp(np.stack([v.ravel(), h.ravel()], axis=-1)).reshape(h.shape)


def _bilinear_sphere_weights(h_rad: np.ndarray, v_rad: np.ndarray) -> np.ndarray:
    """Weights W such that sum(W * table) is the exact integral of the bilinear interpolant of
    ``table`` times cos(v) over the grid's rectangle (dOmega = cos v dh dv)."""
    dh = np.diff(h_rad)
    wh = np.zeros_like(h_rad)
    wh[:-1] += dh / 2
    wh[1:] += dh / 2  # trapezoid is exact for a function linear in h on each cell
    v0, v1 = v_rad[:-1], v_rad[1:]
    dv = v1 - v0
    # On [v0, v1] with t = (v - v0)/dv: int t cos v dv = sin v1 + (cos v1 - cos v0)/dv.
    w_upper = np.sin(v1) + (np.cos(v1) - np.cos(v0)) / dv
    w_lower = (np.sin(v1) - np.sin(v0)) - w_upper
    wv = np.zeros_like(v_rad)
    wv[:-1] += w_lower
    wv[1:] += w_upper
    return np.outer(wv, wh)


def tabulated_pattern(
    power_w: float,
    horizontal_angle_deg: np.ndarray,
    vertical_angle_deg: np.ndarray,
    relative_intensity: np.ndarray,
    source: str = "pattern table",
) -> TabulatedPattern:
    """Validate a relative-intensity table and normalise it to ``power_w`` on the sphere."""
    h = np.asarray(horizontal_angle_deg, dtype=float)
    v = np.asarray(vertical_angle_deg, dtype=float)
    rel = np.asarray(relative_intensity, dtype=float)
    for name, axis, limit in (("horizontal_angle_deg", h, 180.0), ("vertical_angle_deg", v, 90.0)):
        if axis.ndim != 1 or axis.size < 2:
            raise VvlpError(f"{source}: {name} must be a 1-D axis of at least 2 angles")
        if not np.all(np.diff(axis) > 0):
            raise VvlpError(f"{source}: {name} must be strictly increasing")
        if axis[0] < -limit or axis[-1] > limit:
            raise VvlpError(f"{source}: {name} must lie within [-{limit:g}, {limit:g}] deg")
    if rel.shape != (v.size, h.size):
        raise VvlpError(
            f"{source}: relative_intensity has shape {rel.shape}; expected "
            f"(n_vertical, n_horizontal) = ({v.size}, {h.size})"
        )
    if not np.all(np.isfinite(rel)) or np.any(rel < 0):
        raise VvlpError(f"{source}: relative_intensity must be finite and non-negative")
    hr, vr = np.radians(h), np.radians(v)
    integral_sr = float(np.sum(_bilinear_sphere_weights(hr, vr) * rel))
    if integral_sr <= 0:
        raise VvlpError(f"{source}: relative_intensity is zero everywhere")
    return TabulatedPattern(power_w, hr, vr, rel * (power_w / integral_sr))


def load_pattern_file(path: str | Path, power_w: float) -> TabulatedPattern:
    """Load a tabulated pattern (docs/physics.md, "Tabulated TX patterns").

    CSV: ``#`` comment lines, then a header ``v_deg\\h_deg,h_1,...,h_n`` whose cells after the
    first are the horizontal angles [deg]; each following row is ``v_deg,value_1,...,value_n``.
    NPZ: arrays ``horizontal_angle_deg`` (n_h), ``vertical_angle_deg`` (n_v) and
    ``relative_intensity`` (n_v, n_h). Values are relative (any scale).
    """
    path = Path(path)
    if not path.is_file():
        raise VvlpError(f"{path}: no such pattern file")
    if path.suffix.lower() == ".npz":
        with np.load(path) as data:
            missing = {"horizontal_angle_deg", "vertical_angle_deg", "relative_intensity"} - set(data)
            if missing:
                raise VvlpError(f"{path}: missing array(s) {', '.join(sorted(missing))}")
            return tabulated_pattern(
                power_w, data["horizontal_angle_deg"], data["vertical_angle_deg"], data["relative_intensity"], str(path)
            )
    if path.suffix.lower() != ".csv":
        raise VvlpError(f"{path}: unknown pattern file type; expected .csv or .npz")
    lines = [ln for ln in path.read_text().splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    try:
        header = lines[0].split(",")
        h = np.array([float(c) for c in header[1:]])
        rows = [np.array([float(c) for c in ln.split(",")]) for ln in lines[1:]]
        if any(r.size != h.size + 1 for r in rows):
            raise ValueError("rows must have one vertical angle and one value per horizontal angle")
        table = np.array(rows)
    except (ValueError, IndexError) as exc:
        raise VvlpError(f"{path}: malformed pattern CSV ({exc})") from None
    if table.ndim != 2 or table.shape[0] < 2:
        raise VvlpError(f"{path}: pattern CSV needs at least 2 data rows")
    return tabulated_pattern(power_w, h, table[:, 0], table[:, 1:], str(path))


#: Analytic asymmetric example (ours, not a measured lamp): a separable cosine-power beam,
#: wide horizontally (30 deg half-power), narrow vertically (10 deg half-power) and aimed
#: 1.5 deg down like a low beam's cut-off. Sampled on a 0.5 deg grid.
ASYMMETRIC_EXAMPLE = {"half_power_h_deg": 30.0, "half_power_v_deg": 10.0, "tilt_v_deg": -1.5}


def asymmetric_example_pattern(power_w: float) -> TabulatedPattern:
    """The shipped analytic asymmetric pattern, as a tabulated pattern (see ASYMMETRIC_EXAMPLE)."""
    p = ASYMMETRIC_EXAMPLE
    m_h = lambertian_order(np.radians(p["half_power_h_deg"]))
    m_v = lambertian_order(np.radians(p["half_power_v_deg"]))
    h = np.arange(-90.0, 90.0 + 1e-9, 0.5)
    v = np.arange(-90.0, 90.0 + 1e-9, 0.5)
    hh, vv = np.meshgrid(h, v)
    rel = np.cos(np.radians(hh)) ** m_h * np.clip(np.cos(np.radians(vv - p["tilt_v_deg"])), 0.0, None) ** m_v
    return tabulated_pattern(power_w, h, v, rel, "asymmetric example")


def make_pattern(tx_cfg) -> LambertianPattern | TabulatedPattern:
    """The pattern a :class:`~vvlp_sumo.config.TxConfig` describes."""
    if tx_cfg.pattern == "lambertian":
        return LambertianPattern(
            tx_cfg.power_w, lambertian_order(np.radians(tx_cfg.half_power_angle_deg), tx_cfg.lambertian_order_rounding)
        )
    if tx_cfg.pattern == "asymmetric_example":
        return asymmetric_example_pattern(tx_cfg.power_w)
    if not tx_cfg.pattern_file:
        raise VvlpError("tx.pattern = 'tabulated' needs tx.pattern_file (a .csv or .npz table)")
    return load_pattern_file(tx_cfg.pattern_file, tx_cfg.power_w)
