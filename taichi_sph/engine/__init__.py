"""The engine that runs the physics: the particle state, the neighbour search and lists, the loops
over particles, the three integrators, the solver and its configuration."""
