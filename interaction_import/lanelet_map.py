"""Lanelet2 maps of the INTERACTION dataset: lanelets' centre lines in map metres.

A documented reader of the OSM XML (standard library), not the ``lanelet2`` package: its PyPI
wheels exist for Linux x86_64 only, and an import needs only nodes, ways and the lanelet
relations. What it reads:

- ``<node>``: map metres from attributes ``x``/``y`` (the dataset's ``.osm_xy`` files), from tags
  ``local_x``/``local_y`` (Lanelet2's local coordinates), or else from ``lat``/``lon`` projected as
  the dataset's devkit does (Lanelet2 ``UtmProjector(Origin(0, 0))``): UTM in the zone of the
  origin (zone 31 for lon = 0) minus the origin's own UTM coordinates, so (0, 0) -> (0, 0) m.
  Projection by pyproj (PROJ), WGS 84.
- ``<way>``: polylines (node references in order).
- ``<relation>`` with tag ``type=lanelet``: members ``left`` and ``right`` (ways). Walkways and
  crosswalks (``subtype`` walkway, crosswalk, stairs) are skipped: no vehicle drives there.

Centre line: both bounds resampled to the same number of points by arc length and averaged
(Lanelet2's own centre line is the same for the parallel bounds of road lanelets). A bound
drawn in the opposite direction to the other is reversed first. Driving direction: the lanelet's
``left`` bound lies on the left of it; when the bounds' point order puts ``left`` on the right,
the direction is the reverse of the point order (the devkit map draws all bounds west to east
although its second lanelet carries traffic westward). Width: mean distance between the bounds.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vvlp_sumo.errors import VvlpError

#: lanelet subtypes without vehicle traffic (Lanelet2's tagging specification)
NON_ROAD_SUBTYPES = ("walkway", "crosswalk", "stairs")
#: centre-line sampling step [m] along the longer bound (the dataset's maps have ~1 m detail)
SAMPLE_STEP_M = 1.0


@dataclass(frozen=True)
class Lanelet:
    id: str
    centre_m: np.ndarray  # (k, 2) map frame [m], in driving direction
    width_m: float


def _utm_local(lat: np.ndarray, lon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The devkit's projection: UTM (zone of lat = lon = 0, i.e. 31 north) relative to the origin."""
    from pyproj import Transformer

    to_utm = Transformer.from_crs("EPSG:4326", "EPSG:32631", always_xy=True)  # WGS 84 / UTM 31N
    e0, n0 = to_utm.transform(0.0, 0.0)
    e, n = to_utm.transform(lon, lat)
    return np.asarray(e) - e0, np.asarray(n) - n0


def _resample(line: np.ndarray, k: int) -> np.ndarray:
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(line, axis=0).T))])
    u = np.linspace(0.0, s[-1], k)
    return np.column_stack([np.interp(u, s, line[:, 0]), np.interp(u, s, line[:, 1])])


def centre_line(left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, float]:
    """(centre line in driving direction (k, 2), mean width [m]) of a lanelet's bounds (see module)."""
    if np.hypot(*(left[0] - right[-1])) + np.hypot(*(left[-1] - right[0])) < np.hypot(*(left[0] - right[0])) + np.hypot(
        *(left[-1] - right[-1])
    ):
        right = right[::-1]  # bounds drawn in opposite directions
    length = max(np.hypot(*np.diff(b, axis=0).T).sum() for b in (left, right))
    k = max(2, int(np.ceil(length / SAMPLE_STEP_M)) + 1)
    lk, rk = _resample(left, k), _resample(right, k)
    centre = 0.5 * (lk + rk)
    tangent = np.gradient(centre, axis=0)
    to_left = lk - centre
    if np.sum(tangent[:, 0] * to_left[:, 1] - tangent[:, 1] * to_left[:, 0]) < 0:
        centre = centre[::-1]  # 'left' lies on the right of the point order: traffic runs the other way
    return centre, float(np.mean(np.hypot(*(lk - rk).T)))


def read_lanelet_map(path: str | Path) -> list[Lanelet]:
    """The road lanelets of a Lanelet2 ``.osm``/``.osm_xy`` map (one-line error if unreadable)."""
    path = Path(path)
    if not path.is_file():
        raise VvlpError(f"{path}: no such map file")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise VvlpError(f"{path}: not a readable OSM XML map ({exc})") from None
    if root.tag != "osm":
        raise VvlpError(f"{path}: root element <{root.tag}>, expected <osm> (a Lanelet2 map)")
    ids, xy, latlon = [], [], []
    for node in root.iter("node"):
        nid = node.get("id")
        tags = {t.get("k"): t.get("v") for t in node.iter("tag")}
        try:
            if node.get("x") is not None and node.get("y") is not None:
                xy.append((float(node.get("x")), float(node.get("y"))))
            elif "local_x" in tags and "local_y" in tags:
                xy.append((float(tags["local_x"]), float(tags["local_y"])))
            else:
                latlon.append((len(ids), float(node.get("lat")), float(node.get("lon"))))
                xy.append((np.nan, np.nan))
        except (TypeError, ValueError):
            raise VvlpError(f"{path}: node {nid}: expected numeric x/y, local_x/local_y or lat/lon") from None
        ids.append(nid)
    if not ids:
        raise VvlpError(f"{path}: no <node> elements (not a Lanelet2 map)")
    xy = np.array(xy, float)
    if latlon:
        rows, lat, lon = (np.array(c) for c in zip(*latlon))
        xy[rows.astype(int), 0], xy[rows.astype(int), 1] = _utm_local(lat, lon)
    node_xy = dict(zip(ids, xy))
    ways = {}
    for way in root.iter("way"):
        refs = [nd.get("ref") for nd in way.iter("nd")]
        unknown = [r for r in refs if r not in node_xy]
        if unknown:
            raise VvlpError(f"{path}: way {way.get('id')} refers to missing node {unknown[0]}")
        ways[way.get("id")] = np.array([node_xy[r] for r in refs], float)
    lanelets = []
    for rel in root.iter("relation"):
        tags = {t.get("k"): t.get("v") for t in rel.iter("tag")}
        if tags.get("type") != "lanelet" or tags.get("subtype") in NON_ROAD_SUBTYPES:
            continue
        bounds = {m.get("role"): m.get("ref") for m in rel.iter("member") if m.get("type") == "way"}
        for role in ("left", "right"):
            if role not in bounds:
                raise VvlpError(f"{path}: lanelet {rel.get('id')} has no '{role}' way member")
            if bounds[role] not in ways or len(ways[bounds[role]]) < 2:
                raise VvlpError(
                    f"{path}: lanelet {rel.get('id')}: {role} bound {bounds[role]} is not a way of 2+ nodes"
                )
        centre, width = centre_line(ways[bounds["left"]], ways[bounds["right"]])
        lanelets.append(Lanelet(rel.get("id"), centre, width))
    if not lanelets:
        raise VvlpError(f"{path}: no road lanelets (relations with type=lanelet)")
    return lanelets
