"""The physics of the scheme: the kernel, the Riemann solver and the beta velocities, MUSCL, the
wall states, the pair terms of eqs. 1-6, particle shifting and the free surface. Each equation
lives in a small function next to the paper's equation number (docs/scheme.md)."""
