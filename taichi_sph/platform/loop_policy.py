"""Which loops run on one thread: on a CPU a parallel loop has a fixed cost that small runs feel.

On the 2-core test machine (Taichi 1.7.4, CPU) a top-level parallel loop costs about 90 us
however few its iterations and whatever the thread count, a serial one about 13 us (a loop of
10 000 additions: 17 us). A step launches 4-15 loops, so a run of a few hundred particles
spent most of its 2 ms a step there. On a CPU, loops whose work per particle is small (updates,
the binning, the permutation) run serially below CHEAP_SERIAL_BELOW particles, the pair loops
(tens of neighbours each) below PAIR_SERIAL_BELOW. On a GPU nothing is serialised (one GPU
thread is slow, and Vulkan's serial pair loops came out wrong in Taichi 1.7.4). Compile-time
switches: the size class is part of the kernels' code, like the field shapes it comes from.
"""
import taichi as ti

CHEAP_SERIAL_BELOW = 20_000   # particles: per-particle updates, binning, permutation
PAIR_SERIAL_BELOW = 1_500     # particles: loops over neighbours


def _on_cpu():
    return ti.lang.impl.current_cfg().arch in (ti.x64, ti.arm64)


def cheap_loops_serial(n):
    return _on_cpu() and n < CHEAP_SERIAL_BELOW


def pair_loops_serial(n):
    return _on_cpu() and n < PAIR_SERIAL_BELOW
