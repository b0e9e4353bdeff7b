"""The stage pictures' cells: a stage workspace as the markers draw it (``StageCells``), small
enough to send from the planning process (the workspace's fiber component and representatives
make megabytes)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StageCells:
    """A stage workspace as the markers draw it: its lattice cells merged into rectangles, per
    det J branch. The planning process sends this instead of the workspace, whose fiber
    component and representatives make megabytes, and the rectangles cover exactly its cells
    with far fewer points than one per cell."""

    stage: int
    cell_count: int
    # branch (+1 elbow-up only, -1 elbow-down only, 0 both) -> (k, 4) rows x0, x1, y0, y1 (m)
    rectangles: dict


def stage_cells(workspace) -> StageCells:
    """The StageCells of a StageWorkspace."""
    up, down = workspace.elbow_up, workspace.elbow_down
    lattice = workspace.lattice
    rectangles = {}
    for branch, mask in ((0, up & down), (1, up & ~down), (-1, down & ~up)):
        # lattice rows are x and columns y (Lattice.centers)
        cells = merged_rectangles(mask) * lattice.cell - lattice.half_extent
        if len(cells):
            rectangles[branch] = cells
    return StageCells(workspace.stage, workspace.cell_count, rectangles)


def merged_rectangles(mask: np.ndarray) -> np.ndarray:
    """(k, 4) row_begin, row_end, col_begin, col_end (ends exclusive) of disjoint rectangles
    whose union is ``mask``'s True cells: each row's runs, a run continued downwards while the
    next row has a run of the same columns."""
    padded = np.zeros((mask.shape[0], mask.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    steps = np.diff(padded, axis=1)
    rows, begins = np.nonzero(steps == 1)
    _, ends = np.nonzero(steps == -1)   # row-major, so each run's end pairs with its begin
    if not len(rows):
        return np.zeros((0, 4), dtype=np.int64)
    order = np.lexsort((rows, ends, begins))
    rows, begins, ends = rows[order], begins[order], ends[order]
    first = np.ones(len(rows), dtype=bool)
    first[1:] = ~((begins[1:] == begins[:-1]) & (ends[1:] == ends[:-1])
                  & (rows[1:] == rows[:-1] + 1))
    heads = np.nonzero(first)[0]
    tails = np.append(heads[1:] - 1, len(rows) - 1)
    return np.stack([rows[heads], rows[tails] + 1, begins[heads], ends[heads]], axis=1)
