"""What a SUMO network file says about its roads: each edge's road class, and the lanes' shapes
to draw a map on.

Read from the ``.net.xml`` (or ``.net.xml.gz``) itself with a streaming XML parse (libsumo
gives neither an edge's type nor the roundabouts). The road class of an edge (first match
wins, docs/real_networks.md):

``junction``
    a junction-internal edge (``function="internal"``: the lanes across an intersection);
``crossing``, ``walkingarea``
    the pedestrian parts of a junction (``function`` of that name);
``roundabout``
    an edge of one of the net's ``<roundabout>`` elements;
``tunnel``, ``bridge``
    an edge whose type names one (OSM imports: ``highway.primary_tunnel``, ``highway.motorway_bridge``);
the edge's type
    without netconvert's ``highway.`` prefix (``motorway``, ``primary``, ``residential``,
    ``service`` ...) or ``untyped`` where the edge has none (a hand-written network).
"""

from __future__ import annotations

import gzip
import itertools
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import VvlpError

#: The class of an edge the network file does not name (e.g. no network file was read).
UNKNOWN = "unknown"


def _open(path: Path):
    return gzip.open(path, "rb") if path.suffix == ".gz" else open(path, "rb")


def road_class(edge_type: str, function: str, in_roundabout: bool) -> str:
    """The road class of one edge (module docstring)."""
    if function == "internal":
        return "junction"
    if function in ("crossing", "walkingarea"):
        return function
    if in_roundabout:
        return "roundabout"
    base = edge_type.removeprefix("highway.")
    for structure in ("tunnel", "bridge"):
        if structure in base.split("_") or structure in base.split("."):
            return structure
    return base or "untyped"


def _events(path: Path):
    try:
        with _open(path) as f:
            yield from ET.iterparse(f, events=("start",))
    except (OSError, ET.ParseError) as exc:
        raise VvlpError(f"{path}: cannot read the SUMO network ({exc})") from None


def road_classes(net_file) -> dict[str, str]:
    """Edge id -> road class of every edge of ``net_file``."""
    path = Path(net_file)
    edges: dict[str, tuple[str, str]] = {}
    roundabout: set[str] = set()
    for _, el in _events(path):
        if el.tag == "edge" and "id" in el.attrib:
            edges[el.attrib["id"]] = (el.attrib.get("type", ""), el.attrib.get("function", ""))
        elif el.tag == "roundabout":
            roundabout.update(el.attrib.get("edges", "").split())
        el.clear()
    return {e: road_class(t, f, e in roundabout) for e, (t, f) in edges.items()}


def lane_shapes(net_file) -> list[np.ndarray]:
    """(k, 2) x, y [m] of every lane of ``net_file`` that is no junction-internal lane (a map's
    roads)."""
    path = Path(net_file)
    shapes, internal = [], False
    for _, el in _events(path):
        if el.tag == "edge":
            internal = el.attrib.get("function", "") == "internal"
        elif el.tag == "lane" and not internal and "shape" in el.attrib:
            pts = [p.split(",")[:2] for p in el.attrib["shape"].split()]
            shapes.append(np.asarray(pts, float))
        el.clear()
    return shapes


class RoadNetwork:
    """The road classes of a run's network (:func:`road_classes`), as codes: ``classes`` the
    class names (the table's categories), :meth:`class_code` an edge's."""

    def __init__(self, edge_classes: dict[str, str], net_file: str | None = None):
        self.net_file = net_file
        self.edge_classes = edge_classes
        self.classes = sorted(set(edge_classes.values())) + [UNKNOWN]
        self._code = {c: i for i, c in enumerate(self.classes)}
        #: edges in a tunnel: their vehicles are below the buildings (:mod:`vvlp_sumo.obstacles`)
        self.has_tunnels = "tunnel" in self._code

    @classmethod
    def from_sumo(cls, api) -> "RoadNetwork":
        """The network SUMO loaded (its ``net-file`` option, resolved by SUMO)."""
        net_file = api.simulation.getOption("net-file")
        return cls(road_classes(net_file) if net_file else {}, net_file or None)

    def class_code(self, edge_id: str) -> int:
        return self._code[self.edge_classes.get(edge_id, UNKNOWN)]


class LaneCodes:
    """Integer codes of the lanes and edges a run has seen (the tables' categorical columns),
    registered on first sight, with each lane's edge and index and each edge's road class."""

    def __init__(self, network: RoadNetwork):
        self.network = network
        self.lanes: dict[str, int] = {}  # lane id -> code
        self.edges: dict[str, int] = {}  # edge id -> code
        self.lane_edge: list[int] = []  # edge code of each lane code
        self.edge_class: list[int] = []  # road class code of each edge code
        self.lane_index: list[int] = []  # SUMO lane index of each lane code (-1: not a number)
        self._codes: tuple | None = None  # (lane edge, lane index, edge class) arrays
        self._dtypes: tuple | None = None  # (lane, edge) categorical dtypes

    def code(self, lane_id: str) -> int:
        """Code of a lane id (and of its edge: SUMO lane ids are "<edge id>_<lane index>",
        internal lanes too), registered on first sight."""
        code = self.lanes.get(lane_id)
        if code is not None:
            return code
        code = self.lanes[lane_id] = len(self.lanes)
        edge_id, _, suffix = lane_id.rpartition("_")
        edge_id = edge_id or lane_id
        if edge_id not in self.edges:
            self.edges[edge_id] = len(self.edges)
            self.edge_class.append(self.network.class_code(edge_id))
        self.lane_edge.append(self.edges[edge_id])
        self.lane_index.append(int(suffix) if suffix.isdigit() else -1)
        return code

    def codes(self, lane_ids) -> np.ndarray:
        """:meth:`code` of each of ``lane_ids`` (one dictionary lookup each; lanes not seen
        before registered in order)."""
        out = np.fromiter(map(self.lanes.get, lane_ids, itertools.repeat(-1)), np.int64, len(lane_ids))
        for j in np.flatnonzero(out < 0).tolist():
            out[j] = self.code(lane_ids[j])
        return out

    def _arrays(self) -> tuple:
        """(each lane code's edge code, lane index, each edge code's class code), with one more
        entry for code -1 (no lane: edge -1, index -1, class ``unknown``); rebuilt only after
        new lanes were seen (edges come with lanes)."""
        if self._codes is None or len(self._codes[0]) != len(self.lanes) + 1:
            self._codes = (
                np.asarray(self.lane_edge + [-1]),
                np.asarray(self.lane_index + [-1]),
                np.asarray(self.edge_class + [len(self.network.classes) - 1]),
            )
        return self._codes

    def edge_of(self, lane_codes: np.ndarray) -> np.ndarray:
        """The edge code of each lane code (-1, no lane: -1)."""
        return self._arrays()[0][lane_codes]

    def dtypes(self) -> tuple[pd.CategoricalDtype, pd.CategoricalDtype]:
        """The lane and edge categories (codes in order of first sight): built anew only after
        new lanes were seen, ~1 ms each on a city's thousands of lanes, so asked for only where
        a table takes the lanes as columns."""
        if self._dtypes is None or len(self._dtypes[0].categories) != len(self.lanes):
            self._dtypes = (pd.CategoricalDtype(list(self.lanes)), pd.CategoricalDtype(list(self.edges)))
        return self._dtypes

    def index_of(self, lane_codes: np.ndarray) -> np.ndarray:
        """SUMO's lane index of each lane code (-1: no lane)."""
        return self._arrays()[1][lane_codes]

    def road_class_of(self, edge_codes: np.ndarray) -> np.ndarray:
        """The road class code of each edge code (no edge, -1: the class ``unknown``)."""
        return self._arrays()[2][edge_codes]

    def in_tunnel(self, edge_codes: np.ndarray) -> np.ndarray:
        """Whether each edge code (-1: none) is a tunnel edge."""
        if not self.network.has_tunnels:
            return np.zeros(len(edge_codes), bool)
        return self.road_class_of(edge_codes) == self.network.classes.index("tunnel")


def codes_of(column) -> np.ndarray:
    """The integer codes of a lane or edge column of a SUMO context: a categorical's codes, or
    the column itself where it holds codes (:meth:`vvlp_sumo.cosim.fleet_reader.FleetReader.context`)."""
    return np.asarray(column.codes) if isinstance(column, pd.Categorical) else column


def obstacle_polygons(polygon_api, types: str) -> list[np.ndarray]:
    """The shapes (k, 2) [m] of the polygons SUMO loaded (the additional files' ``<poly>``) whose
    type is one of ``types`` (comma-separated; a type matches itself and its subtypes:
    ``building`` matches ``building`` and ``building.yes``)."""
    wanted = [t.strip() for t in types.split(",") if t.strip()]
    if not wanted or polygon_api.getIDCount() == 0:
        return []
    shapes = []
    for pid in polygon_api.getIDList():
        kind = polygon_api.getType(pid)
        if any(kind == t or kind.startswith(t + ".") for t in wanted):
            shapes.append(np.asarray([pt[:2] for pt in polygon_api.getShape(pid)], float).reshape(-1, 2))
    return shapes
