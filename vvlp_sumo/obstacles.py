"""Static obstacles to the line of sight: buildings, as SUMO polygons give them.

A city scenario's additional files may hold polygons (``<poly>``, as ``polyconvert`` writes them
from OpenStreetMap, type ``building`` for a building's footprint). A polygon whose type is
listed in ``obstacles.polygon_types`` (docs/configuration.md) blocks every link whose 2-D
segment crosses its outline: an LED light and a receiver on either side of a wall do not see
each other. SUMO's polygons carry no height, so a footprint blocks at every height, except for
links whose two vehicles are both in a tunnel (below the buildings; the tunnel's own walls are
not modelled): the caller passes which links those are.

Pure numpy and compiled kernels on 2-D coordinates in the network frame [m] (no SUMO calls):
the outlines' edges are binned once on a square grid, and each link segment tests the edges of
the cells its bounding box covers (work proportional to the links and the walls near them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .jit import inline_kernel, kernel

#: Grid cell [m] of the edges' bins (ours): about a city block's side, so a 50 m link looks at
#: 3 x 3 cells and a cell holds the walls of a few buildings.
CELL_M = 25.0
#: Most cells a grid may have (ours: 4 M cells, 32 MB of bin offsets); a larger extent takes
#: larger cells.
MAX_CELLS = 4_000_000


def polygon_edges(shapes) -> np.ndarray:
    """(E, 4) x0, y0, x1, y1 [m] of the outlines of polygons ``shapes`` (sequences of (x, y)
    points, closed or not: each is closed), zero-length edges left out."""
    edges = []
    for shape in shapes:
        p = np.asarray(shape, float).reshape(-1, 2)
        if len(p) < 2:
            continue
        if not np.array_equal(p[0], p[-1]):
            p = np.vstack([p, p[:1]])
        e = np.hstack([p[:-1], p[1:]])
        edges.append(e[(e[:, 0] != e[:, 2]) | (e[:, 1] != e[:, 3])])
    return np.vstack(edges) if edges else np.zeros((0, 4))


@dataclass
class Obstacles:
    """The outline edges of the obstacle polygons, binned on a grid (:meth:`from_polygons`)."""

    edges: np.ndarray  # (E, 4) x0, y0, x1, y1 [m]
    polygons: int  # how many polygons they outline
    origin_m: np.ndarray  # (2,) the grid's lower-left corner
    cell_m: float
    shape: tuple[int, int]  # cells in x, y
    start: np.ndarray  # (cells + 1,) bin offsets into items: cell c's edges are items[start[c]:start[c + 1]]
    items: np.ndarray  # edge indices

    @classmethod
    def from_polygons(cls, shapes, cell_m: float = CELL_M) -> "Obstacles":
        shapes = list(shapes)
        edges = polygon_edges(shapes)
        if len(edges) == 0:
            return cls(edges, 0, np.zeros(2), cell_m, (1, 1), np.zeros(2, np.int64), np.zeros(0, np.int64))
        lo = np.minimum(edges[:, :2], edges[:, 2:]).min(axis=0)
        hi = np.maximum(edges[:, :2], edges[:, 2:]).max(axis=0)
        cell_m = max(cell_m, float(np.sqrt(np.prod(hi - lo + cell_m) / MAX_CELLS)))
        nx, ny = (np.floor((hi - lo) / cell_m).astype(int) + 1).tolist()
        start, items = _bin_edges(edges, lo[0], lo[1], cell_m, nx, ny)
        return cls(edges, len(shapes), lo, cell_m, (nx, ny), start, items)

    def blocked(self, p0_m: np.ndarray, p1_m: np.ndarray) -> np.ndarray:
        """(n,) whether segment p0 -> p1 ((n, 2) each, [m]) crosses or touches an outline edge;
        False where an end is NaN (an unknown pose)."""
        p0 = np.ascontiguousarray(p0_m, float).reshape(-1, 2)
        p1 = np.ascontiguousarray(p1_m, float).reshape(-1, 2)
        out = np.zeros(len(p0), bool)
        if len(self.edges):
            nx, ny = self.shape
            _blocked(
                p0, p1, self.edges, self.origin_m[0], self.origin_m[1], self.cell_m, nx, ny, self.start, self.items, out
            )
        return out


@kernel
def _bin_edges(edges, x0, y0, cell, nx, ny):
    """CSR bins of the edges over the cells their bounding boxes cover (a counting sort)."""
    start = np.zeros(nx * ny + 1, np.int64)
    for fill in range(2):  # count, then fill
        if fill:
            for c in range(nx * ny):
                start[c + 1] += start[c]
            items, filled = np.empty(start[-1], np.int64), start[:-1].copy()
        for e in range(edges.shape[0]):
            ix0 = int((min(edges[e, 0], edges[e, 2]) - x0) / cell)
            ix1 = int((max(edges[e, 0], edges[e, 2]) - x0) / cell)
            iy0 = int((min(edges[e, 1], edges[e, 3]) - y0) / cell)
            iy1 = int((max(edges[e, 1], edges[e, 3]) - y0) / cell)
            for ix in range(ix0, ix1 + 1):
                for iy in range(iy0, iy1 + 1):
                    c = ix * ny + iy
                    if fill:
                        items[filled[c]] = e
                        filled[c] += 1
                    else:
                        start[c + 1] += 1
    return start, items


@inline_kernel
def _orient(ax, ay, bx, by, cx, cy):
    """Twice the signed area of triangle a, b, c (> 0: c left of a -> b)."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@inline_kernel
def segments_meet(ax, ay, bx, by, cx, cy, dx, dy):
    """Whether segments a-b and c-d share a point (crossing, touching or collinear overlap)."""
    if max(ax, bx) < min(cx, dx) or max(cx, dx) < min(ax, bx):
        return False
    if max(ay, by) < min(cy, dy) or max(cy, dy) < min(ay, by):
        return False
    d1, d2 = _orient(ax, ay, bx, by, cx, cy), _orient(ax, ay, bx, by, dx, dy)
    d3, d4 = _orient(cx, cy, dx, dy, ax, ay), _orient(cx, cy, dx, dy, bx, by)
    return d1 * d2 <= 0.0 and d3 * d4 <= 0.0


@kernel
def _blocked(p0, p1, edges, x0, y0, cell, nx, ny, start, items, out):
    for i in range(p0.shape[0]):
        ax, ay, bx, by = p0[i, 0], p0[i, 1], p1[i, 0], p1[i, 1]
        if not (np.isfinite(ax) and np.isfinite(ay) and np.isfinite(bx) and np.isfinite(by)):
            continue
        ix0 = max(int(np.floor((min(ax, bx) - x0) / cell)), 0)
        ix1 = min(int(np.floor((max(ax, bx) - x0) / cell)), nx - 1)
        iy0 = max(int(np.floor((min(ay, by) - y0) / cell)), 0)
        iy1 = min(int(np.floor((max(ay, by) - y0) / cell)), ny - 1)
        hit = False
        for ix in range(ix0, ix1 + 1):
            for iy in range(iy0, iy1 + 1):
                c = ix * ny + iy
                for s in range(start[c], start[c + 1]):
                    e = items[s]
                    if segments_meet(ax, ay, bx, by, edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]):
                        hit = True
                        break
                if hit:
                    break
            if hit:
                break
        out[i] = hit
