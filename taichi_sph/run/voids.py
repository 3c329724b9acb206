"""The void figure of the diagnostics: the area of the cavities the particles enclose, on the host
in numpy, at snapshots only (docs/stability.md, "void_fraction").

Each particle covers a disc of radius COVER_RADIUS dp, rasterised on a grid of cells CELL dp
wide over the particles' bounding box (a cell is covered when its centre lies in a disc). The
empty cells 4-connected to the grid's border are the outside; the empty cells not reached from
it are the enclosed holes. A square lattice's widest gap, the centre of its cell, is 0.707 dp
from the nearest particle, under 0.75 dp: a lattice, and the inside of any fluid whose particles
are no more than 1.06 dp apart, read exactly 0. A cut-out circular hole of radius R reads about
pi (R - 0.18 dp)^2: the discs reach 0.68 dp past the hole's rim on average where the particles'
own area (a dp x dp square each) reaches 0.5 dp, so the figure reads 7 % low at R = 5 dp, 3.6 %
at 10 dp (tests/test_diagnostics.py measures it). A gap between two rows of particles wider
than 1.12 dp (the contact plane of the jets) opens a lens of 0.37 x 0.83 dp at 1.49 dp: the
cells of dp/4 see it wherever the grid falls, cells of dp/2 may not.

The work is vectorised over particles (a loop over the few dozen stencil offsets only) and the
flood fill runs whole rows and columns at a time: each sweep gives every run of empty cells
along a row (then a column) that holds a reached cell to the outside, until a sweep adds none.
A periodic direction is not wrapped: a cavity cut by the periodic boundary reads as open.
"""
import math

import numpy as np

COVER_RADIUS = 0.75  # [dp] radius of the disc each particle covers (> 0.707: a lattice is covered)
CELL = 0.25          # [dp] raster cell (the lens of a 1.49 dp row gap is 0.37 dp wide)


def covered_cells(position, dp, cell=CELL, radius=COVER_RADIUS):
    """(covered, cell size [m]): boolean grid [row = y, column = x] over the bounding box of
    `position` padded by radius + 2 cells, True where a cell's centre lies within radius*dp of
    a particle."""
    x = np.asarray(position, dtype=np.float64)
    c, rad = cell * dp, radius * dp
    lo = x.min(axis=0) - rad - 2 * c
    shape = np.ceil((x.max(axis=0) + rad + 2 * c - lo) / c).astype(int)  # (nx, ny)
    covered = np.zeros((shape[1], shape[0]), dtype=bool)
    base = np.floor((x - lo) / c).astype(np.int64)  # the cell holding each particle
    reach = int(math.ceil(radius / cell)) + 1
    for di in range(-reach, reach + 1):
        for dj in range(-reach, reach + 1):
            ix, iy = base[:, 0] + di, base[:, 1] + dj
            cx, cy = lo[0] + (ix + 0.5) * c, lo[1] + (iy + 0.5) * c
            hit = (cx - x[:, 0]) ** 2 + (cy - x[:, 1]) ** 2 <= rad * rad
            covered[iy[hit], ix[hit]] = True
    return covered, c


def _runs_reached(empty, reached):
    """Along each row of the grids: every run of empty cells that holds a reached cell, reached
    (one sweep of the flood fill)."""
    start = empty.copy()
    start[:, 1:] &= ~empty[:, :-1]  # a run starts at an empty cell after a covered one, or at a row's start
    run = np.where(empty, np.cumsum(start.ravel()).reshape(empty.shape), 0)
    hit = np.zeros(int(run.max()) + 1, dtype=bool)
    hit[run[reached & empty]] = True
    hit[0] = False  # covered cells
    return hit[run]


def outside(empty):
    """The empty cells 4-connected to the grid's border, by alternate row and column sweeps of
    _runs_reached until one adds no cell."""
    reached = np.zeros_like(empty)
    reached[0, :], reached[-1, :], reached[:, 0], reached[:, -1] = empty[0, :], empty[-1, :], empty[:, 0], empty[:, -1]
    count = -1
    while True:
        reached = _runs_reached(empty, reached)
        reached = _runs_reached(empty.T, reached.T).T
        n = int(np.count_nonzero(reached))
        if n == count:
            return reached
        count = n


def enclosed_area(position, dp, cell=CELL, radius=COVER_RADIUS):
    """Area [m^2] of the empty cells that no path of empty cells joins to the outside: the holes
    the particles enclose."""
    if len(position) == 0:
        return 0.0
    covered, c = covered_cells(position, dp, cell, radius)
    empty = ~covered
    return float(np.count_nonzero(empty & ~outside(empty))) * c * c


def void_fraction(position, fluid, dp):
    """Enclosed hole area over the fluid's area n_fluid dp^2. Every particle given covers (walls
    too: a cavity against a wall is enclosed); `fluid` selects the fluid particles."""
    n = int(np.count_nonzero(fluid))
    if n == 0:
        return 0.0
    return enclosed_area(position, dp) / (n * dp * dp)
