"""The kinds of particle (the `kind` field and the snapshots' `kind`): fluid, or a wall's dummy
particle, whose state the fluid's extrapolates (boundary.py). The physics reads them; the engine's
Particles stores them."""
FLUID = 0
WALL = 1
