"""Particle lattices for building a scene: blocks of particles at the centres of a square grid
of spacing dp, and the wall thickness the kernel needs (docs/api.md, "Building the particles")."""
import math

import numpy as np

SUPPORT_FACTOR = 2.0  # the kernel's support over h (physics/kernel.py; here without importing Taichi)


def lattice(lo, hi, dp):
    """Positions (n, 2) of the particles filling the box lo <= r <= hi at the centres of square
    cells dp wide, row by row (x fastest): round((hi - lo)/dp) cells each way, so the box's
    sides should be whole multiples of dp. An empty box gives an empty (0, 2) array."""
    nx = max(int(round((hi[0] - lo[0]) / dp)), 0)
    ny = max(int(round((hi[1] - lo[1]) / dp)), 0)
    xs = lo[0] + (np.arange(nx) + 0.5) * dp
    ys = lo[1] + (np.arange(ny) + 0.5) * dp
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.ravel(), gy.ravel()])


def wall_layers(h_factor):
    """Rows of wall particles a wall needs: one kernel support (SUPPORT_FACTOR h) thick, so that
    a fluid particle at the wall sees a full support of particles."""
    return int(math.ceil(SUPPORT_FACTOR * h_factor - 1e-9))
