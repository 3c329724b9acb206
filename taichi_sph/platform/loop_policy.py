"""Which loops run on one thread: on a CPU a parallel loop has a fixed cost that small runs feel.

A top-level parallel loop of Taichi 1.7.4 on a CPU costs some tens of microseconds however few its
iterations (waking the thread pool), a serial one only the launch; a step launches 4-15 loops, so
a run of a few hundred particles spends most of its step there. On a CPU, loops whose work per
particle is small (updates, the binning, the permutation) run serially below one particle count,
the pair loops (tens of neighbours each) below another:
  - on one thread, every loop is serial (a parallel loop then only adds the pool's cost: the
    53k-particle jets 2.5 % and the Poiseuille dp 0.01 6 % faster a step on the AMD EPYC);
  - else the counts measured on this CPU by tools/bench/loop_cut_offs.py, if it has been run here
    (loop_calibration.py keeps them per CPU model, thread count, precision and Taichi version);
  - else DEFAULT: counts measured with the scenes on the 2-core AMD EPYC VM before that tool, kept
    because the tool's crossings there moved by 2-3 times from one set of runs to the next;
  - SolverConfig.cheap_serial_below / pair_serial_below pin either count (>= 0).
On a GPU nothing is serialised (one GPU thread is slow, and Vulkan's serial pair loops came out
wrong in Taichi 1.7.4). Compile-time switches: the size class is part of the kernels' code, like
the field shapes it comes from.
"""
import taichi as ti

from . import loop_calibration

# (per-particle loops, pair loops) [particles]: measured with the scenes on the 2-core AMD EPYC VM,
# f64, 2 threads (docs/performance.md, "Which loops run on one thread")
DEFAULT = (20_000, 1_500)
DEFAULT_SOURCE = "defaults of a 2-core AMD EPYC (tools/bench/loop_cut_offs.py --write measures this CPU)"


def _on_cpu():
    return ti.lang.impl.current_cfg().arch in (ti.x64, ti.arm64)


def cut_offs():
    """(cheap_below, pair_below, source) for the current ti.init: the particle counts below which
    the per-particle loops and the pair loops run serially (None: always), and where they come from."""
    if not _on_cpu():
        return 0, 0, "gpu: never serial"
    if loop_calibration.effective_threads() == 1:
        return None, None, "one thread: always serial"
    record = loop_calibration.read_record(loop_calibration.machine_key())
    if record is not None:
        return record["cheap_serial_below"], record["pair_serial_below"], \
            f"measured on this CPU {record.get('measured_at', '')}".strip()
    return (*DEFAULT, DEFAULT_SOURCE)


def _below(n, cut, pinned):
    if pinned is not None and pinned >= 0:
        return n < pinned
    return cut is None or n < cut


def cheap_loops_serial(n, pinned=None):
    """Whether n particles' per-particle loops run on one thread (pinned >= 0: below that count)."""
    return _on_cpu() and _below(n, cut_offs()[0], pinned)


def pair_loops_serial(n, pinned=None):
    """Whether n particles' pair loops run on one thread (pinned >= 0: below that count)."""
    return _on_cpu() and _below(n, cut_offs()[1], pinned)


def choose(n, cheap_pinned=-1, pair_pinned=-1):
    """The choice for n particles, as a run's summary.json records it: {'serial_cheap',
    'serial_pairs', 'cheap_serial_below', 'pair_serial_below' (None: always serial), 'source'}."""
    cheap, pairs, source = cut_offs()  # once: the flags and the counts from the same reading
    if not _on_cpu():
        return {"serial_cheap": False, "serial_pairs": False, "cheap_serial_below": 0, "pair_serial_below": 0,
                "source": source}
    pins = [p is not None and p >= 0 for p in (cheap_pinned, pair_pinned)]
    if all(pins):
        source = "pinned"
    elif any(pins):
        source = f"{source}; one pinned"
    cheap = cheap_pinned if pins[0] else cheap
    pairs = pair_pinned if pins[1] else pairs
    return {"serial_cheap": _below(n, cheap, None), "serial_pairs": _below(n, pairs, None),
            "cheap_serial_below": cheap, "pair_serial_below": pairs, "source": source}
