"""Face pairs: one ego face (two receivers) seeing one target face (two TXs).

Geometry of a face pair is given in the ego face's receiver frame (origin at RX 1, x toward RX 2
at (L, 0), y along the face normal, z up): the two TX positions (n, 2, 3) and the target face's
boresight, (n, 2) horizontal or (n, 3) in frames pitched with the road
(:func:`~vvlp_sumo.geometry.face_pair_geometry`). :func:`measure_face_pairs` runs channel ->
measurements for the four links of every pair (each link's noise includes the other TX's shot
noise) and returns the direct measurements as (n, 2, 2) [rx, tx] arrays, the input of the
position estimators.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .channel import ChannelModel, LinkBudget, LinkGeometry, link_budget
from .jit import kernel
from .measure import measure_links
from .measure.signals import signals_from_budgets, window_budgets
from .reasons import Reason


@dataclass(frozen=True)
class FaceMeasurements:
    bearing_rad: np.ndarray  # (n, 2, 2) [rx, tx]
    bearing_std_rad: np.ndarray
    bearing_reason: np.ndarray
    range_m: np.ndarray
    range_std_m: np.ndarray
    range_reason: np.ndarray
    snr_window_db: np.ndarray
    #: (n, 2, 2) the links' reasons by budget and expected SNR: a pair is in view where one is OK
    expected_reason: np.ndarray


def heading_boresight(heading_rad: np.ndarray) -> np.ndarray:
    """Tail-light boresight -(sin h, cos h) of a target with heading h from +y toward +x."""
    return np.stack([-np.sin(heading_rad), -np.cos(heading_rad)], -1)


def face_link_geometry(tx_xyz_m: np.ndarray, boresight: np.ndarray, rx_separation_m: np.ndarray) -> LinkGeometry:
    """The 4 links (rx, tx) of n face pairs, flattened in (pair, rx, tx) order: each TX relative
    to RX 1 at the origin or RX 2 at (L, 0, 0), with its face's boresight ((n, 2) or (n, 3))."""
    n = tx_xyz_m.shape[0]
    boresight = np.asarray(boresight, float)
    k = boresight.shape[-1]
    rel, bore = np.empty((n, 2, 2, 3)), np.empty((n, 2, 2, k))
    _face_links(
        np.asarray(tx_xyz_m, float),
        boresight,
        np.broadcast_to(np.asarray(rx_separation_m, float), (n,)),
        rel,
        bore,
    )
    return LinkGeometry(rel.reshape(-1, 3), bore.reshape(-1, k))


@kernel
def _face_links(tx, boresight, L, rel, bore):
    for i in range(tx.shape[0]):
        for r in range(2):
            for t in range(2):
                rel[i, r, t, 0] = tx[i, t, 0] - (L[i] if r == 1 else 0.0)
                rel[i, r, t, 1] = tx[i, t, 1] - 0.0
                rel[i, r, t, 2] = tx[i, t, 2] - 0.0
                for c in range(boresight.shape[1]):
                    bore[i, r, t, c] = boresight[i, c]


def measure_face_pairs(
    tx_start: np.ndarray,
    bore_start: np.ndarray,
    tx_end: np.ndarray | None,
    bore_end: np.ndarray | None,
    rx_separation_m: np.ndarray,
    model: ChannelModel,
    rng: np.random.Generator,
) -> FaceMeasurements:
    """Measurements of n face pairs over their window (start and end geometry)."""
    n = tx_start.shape[0]
    L = np.broadcast_to(np.asarray(rx_separation_m, float), (n,))
    g0 = face_link_geometry(tx_start, bore_start, L)
    g1 = None if tx_end is None else face_link_geometry(tx_end, bore_end, L)
    lb0, lb1, g1 = window_budgets(g0, g1, model)
    return measure_from_budgets(g0, lb0, g1, lb1, model, rng)


def face_budgets(
    tx_xyz_m: np.ndarray,
    boresight: np.ndarray,
    rx_separation_m: np.ndarray,
    model: ChannelModel,
    weather: str | None = None,
    daylight: str | None = None,
) -> tuple[LinkGeometry, LinkBudget]:
    """The 4 links of n face pairs at one instant each and their link budgets (for callers that
    share one instant's budget between two windows, one's end and the next one's start), in
    ``weather`` and ``daylight`` (default: the configured ones)."""
    n = tx_xyz_m.shape[0]
    g = face_link_geometry(tx_xyz_m, boresight, np.broadcast_to(np.asarray(rx_separation_m, float), (n,)))
    return g, link_budget(g, model, weather, daylight)


def measure_from_budgets(
    g0: LinkGeometry,
    lb0: LinkBudget,
    g1: LinkGeometry,
    lb1: LinkBudget,
    model: ChannelModel,
    rng: np.random.Generator,
    daylight: str | None = None,
) -> FaceMeasurements:
    """Measurements of n face pairs from their links' geometry and budgets at the window's start
    and end (4 n links in (pair, rx, tx) order), the background light of ``daylight``."""
    n = lb0.power_w.shape[0] // 4
    # the other light of link (rx i, tx j) is link (i, 1-j) of the same pair: its window-average
    # quadrant power adds its shot noise
    sig = signals_from_budgets(lb0, lb1, g0, g1, model, daylight, partner_light=True)
    m = measure_links(sig, model, rng)
    s = (n, 2, 2)
    return FaceMeasurements(
        m.bearing_rad.reshape(s),
        m.bearing_std_rad.reshape(s),
        m.bearing_reason.reshape(s),
        m.range_m.reshape(s),
        m.range_std_m.reshape(s),
        m.range_reason.reshape(s),
        m.snr_window_db.reshape(s),
        m.expected_reason.reshape(s),
    )


def blank_links(m: FaceMeasurements, blocked: np.ndarray, reason: int = Reason.OCCLUDED) -> FaceMeasurements:
    """``m`` with the links where ``blocked`` (n, 2, 2) removed: NaN values, ``reason`` (a link
    whose line of sight another vehicle blocks is OCCLUDED). (A copy and a masked fill per
    array: ~3x cheaper than ``np.where``'s fresh select.)"""
    if not blocked.any():
        return m

    def blank(a: np.ndarray, fill) -> np.ndarray:
        out = a.copy()
        np.copyto(out, fill, where=blocked)
        return out

    occ, nan = np.int8(reason), np.nan
    return FaceMeasurements(
        blank(m.bearing_rad, nan),
        blank(m.bearing_std_rad, nan),
        blank(m.bearing_reason, occ),
        blank(m.range_m, nan),
        blank(m.range_std_m, nan),
        blank(m.range_reason, occ),
        blank(m.snr_window_db, nan),
        blank(m.expected_reason, occ),
    )
