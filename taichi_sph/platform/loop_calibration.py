"""The particle counts below which this CPU runs a loop faster on one thread: the record that
tools/bench/loop_cut_offs.py measures with the scenes themselves, kept per machine.

A top-level parallel loop on a CPU has a fixed cost (waking the thread pool: tens of microseconds
on the 2-core AMD EPYC VM) that a serial loop does not, and its threads join late, so a small
run's loops are faster on one thread. Where the parallel form starts to pay depends on the CPU,
the OS and the thread count, so it is measured, not assumed: tools/bench/loop_cut_offs.py steps a
scene at a ladder of sizes with the loops serial and parallel in one process (the scene's own
kernels, alternating blocks), reads off where the parallel form becomes the faster (crossover(),
eq. C1) and keeps the result here, per CPU model, usable CPUs, thread count, precision and Taichi
version, in $XDG_CACHE_HOME/taichi_sph/loop-policy/ (default ~/.cache). loop_policy.py reads it.

Probe loops timed at start-up were tried instead and rejected: on the EPYC their crossings (pair
loops ~700-1900 particles, per-particle loops ~10 000-17 000) missed the scenes' by 2-4 times
either way, and one second of timing on a shared machine was disturbed one time in three.
"""
import hashlib
import json
import math
import os
import platform
import tempfile

import taichi as ti


def cpu_model():
    """The CPU model as /proc/cpuinfo names it (platform.processor() elsewhere)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown CPU"


def usable_cpus():
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def effective_threads():
    """The threads a parallel loop divides its work among: Taichi's, at most the usable CPUs."""
    return max(1, min(int(ti.lang.impl.current_cfg().cpu_max_num_threads), usable_cpus()))


def machine_key():
    """What the cut-offs depend on: CPU model, usable CPUs, Taichi's thread count, precision,
    Taichi version (needs ti.init)."""
    cfg = ti.lang.impl.current_cfg()
    return {"cpu": cpu_model(), "usable_cpus": usable_cpus(), "threads": int(cfg.cpu_max_num_threads),
            "precision": "f64" if cfg.default_fp == ti.f64 else "f32",
            "taichi": ".".join(str(v) for v in ti.__version__)}


def crossover(sizes, serial, parallel):
    """Eq. (C1): the particle count where the parallel form becomes the faster, from the times of
    both at increasing sizes: the step (serial faster below it, parallel from it on) that the
    fewest sizes contradict (the earliest of equals), the crossing interpolated in log n (log of
    T_s/T_p linear between the two sizes around it); None when the serial form is the faster at
    every size, 0 when the parallel one is."""
    q = [math.log(ts / tp) for ts, tp in zip(serial, parallel)]  # > 0: parallel faster
    wrong = [sum(r > 0.0 for r in q[:k]) + sum(r <= 0.0 for r in q[k:]) for k in range(len(q) + 1)]
    k = wrong.index(min(wrong))
    if k == len(q):
        return None
    if k == 0:
        return 0
    n0, n1 = math.log(sizes[k - 1]), math.log(sizes[k])
    q0, q1 = min(q[k - 1], 0.0), max(q[k], 1e-12)  # (a contradicting size counts as the crossing)
    return int(round(math.exp(n0 + (n1 - n0) * (-q0) / (q1 - q0))))


def cache_dir():
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "taichi_sph", "loop-policy")


def record_path(key):
    digest = hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    return os.path.join(cache_dir(), f"{digest}.json")


def read_record(key):
    """This machine's kept record ({'key', 'cheap_serial_below', 'pair_serial_below', ...}), or None."""
    try:
        with open(record_path(key)) as f:
            record = json.load(f)
    except (OSError, ValueError):
        return None
    return record if record.get("key") == key else None


def write_record(record):
    """Keeps record for its key (replacing an older one atomically); returns the path."""
    path = record_path(record["key"])
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        json.dump(record, f, indent=1)
    os.replace(tmp, path)
    return path
