"""An object seen from straight above: the highest visible point per square cell (base frame, m).

Each cell counts once whatever the viewing angle, so a histogram of cell heights is not
biased toward surfaces the camera sees face-on (vertical faces fall into the cells of their
top edge). The Vision Module finds containers' walls and floors on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HeightMap:
    """The object seen from straight above: the highest visible point per square cell.

    Each cell counts once whatever the viewing angle, so a histogram of cell heights is not
    biased toward surfaces the camera sees face-on (vertical faces fall into the cells of
    their top edge).
    """

    cell_m: float
    cells: np.ndarray  # (M, 2) integer cell coordinates (x, y) / cell_m
    top_z: np.ndarray  # (M,) highest point of each cell (m)
    point_cell: np.ndarray  # (N,) index into ``cells`` of every point

    def point_top(self) -> np.ndarray:
        """(N,) the top height of the cell of every point."""
        return self.top_z[self.point_cell]

    def cell_centers(self) -> np.ndarray:
        """(M, 2) base-frame xy of the cell centres."""
        return (self.cells + 0.5) * self.cell_m


def height_map(points: np.ndarray, cell_m: float = 0.005) -> HeightMap:
    """The :class:`HeightMap` of (N, 3) base-frame points on ``cell_m`` square cells."""
    pts = np.asarray(points, dtype=float)
    keys = np.floor(pts[:, :2] / cell_m).astype(np.int64)
    _, first, point_cell = np.unique(
        keys[:, 0] * 2**32 + keys[:, 1], return_index=True, return_inverse=True
    )
    cells = keys[first]
    top = np.full(len(cells), -np.inf)
    np.maximum.at(top, point_cell.reshape(-1), pts[:, 2])
    return HeightMap(cell_m=cell_m, cells=cells, top_z=top, point_cell=point_cell.reshape(-1))
