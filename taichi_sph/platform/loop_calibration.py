"""The particle counts below which this CPU runs a loop faster on one thread: the record that
tools/bench/loop_cut_offs.py measures with the scenes themselves, kept per machine.

A top-level parallel loop on a CPU has a fixed cost (waking the thread pool: tens of microseconds
on the 2-core AMD EPYC VM) that a serial loop does not, and its threads join late, so a small
run's loops are faster on one thread. Where the parallel form starts to pay depends on the CPU,
the OS and the thread count, so it is measured, not assumed: tools/bench/loop_cut_offs.py steps a
scene at a ladder of sizes with the loops serial and parallel in one process (the scene's own
kernels, alternating blocks), reads off where the parallel form becomes the faster (crossover(),
eq. C1) and keeps the result here, per CPU model, usable CPUs, thread count, precision and Taichi
version, in $TAICHI_SPH_LOOP_POLICY_DIR, default $XDG_CACHE_HOME/taichi_sph/loop-policy/ (default
~/.cache). loop_policy.py reads it; a record it cannot use (not a dict, a count missing, not a
non-negative integer) is ignored.

Probe loops timed at start-up were tried instead and rejected (docs/performance.md, "Which loops run
on one thread"): their crossings missed the scenes' by 2-4 times either way on the EPYC.
"""
import hashlib
import json
import math
import os
import platform
import tempfile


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
    import taichi as ti  # (here: cpu_model() serves tools that do not start Taichi)
    return max(1, min(int(ti.lang.impl.current_cfg().cpu_max_num_threads), usable_cpus()))


def machine_key():
    """What the cut-offs depend on: CPU model, usable CPUs, Taichi's thread count, precision,
    Taichi version (needs ti.init)."""
    import taichi as ti
    cfg = ti.lang.impl.current_cfg()
    return {"cpu": cpu_model(), "usable_cpus": usable_cpus(), "threads": int(cfg.cpu_max_num_threads),
            "precision": "f64" if cfg.default_fp == ti.f64 else "f32",
            "taichi": ".".join(str(v) for v in ti.__version__)}


def crossover(sizes, serial, parallel):
    """Eq. (C1): the particle count where the parallel form becomes the faster, from the times of
    both at increasing sizes: the step (serial faster below it, parallel from it on) that the
    fewest sizes contradict (the earliest of equals), the crossing interpolated in log n (log of
    T_s/T_p linear between the two sizes around it); None when the serial form is the faster at
    every size, sizes[0] when the parallel one is (below the ladder the pool's fixed cost only
    weighs more). Times must be finite and positive, sizes ascending, the lists of one length."""
    if not (len(sizes) == len(serial) == len(parallel) >= 1) or list(sizes) != sorted(sizes):
        raise ValueError("crossover: sizes ascending, one serial and one parallel time a size")
    if not all(math.isfinite(t) and t > 0 for t in (*serial, *parallel)):
        raise ValueError("crossover: times must be finite and positive")
    q = [math.log(ts / tp) for ts, tp in zip(serial, parallel)]  # > 0: parallel faster
    wrong = [sum(r > 0.0 for r in q[:k]) + sum(r <= 0.0 for r in q[k:]) for k in range(len(q) + 1)]
    k = wrong.index(min(wrong))
    if k == len(q):
        return None
    if k == 0:
        return sizes[0]
    n0, n1 = math.log(sizes[k - 1]), math.log(sizes[k])
    q0, q1 = min(q[k - 1], 0.0), max(q[k], 1e-12)  # (a contradicting size counts as the crossing)
    return int(round(math.exp(n0 + (n1 - n0) * (-q0) / (q1 - q0))))


def cache_dir():
    if os.environ.get("TAICHI_SPH_LOOP_POLICY_DIR"):
        return os.environ["TAICHI_SPH_LOOP_POLICY_DIR"]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "taichi_sph", "loop-policy")


def _count(v):
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def record_path(key):
    digest = hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    return os.path.join(cache_dir(), f"{digest}.json")


def read_json(key):
    """The record kept for key (a dict whose 'key' is key), or None (none, unreadable, another key)."""
    try:
        with open(record_path(key)) as f:
            record = json.load(f)
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("key") != key:
        return None
    return record


def read_record(key):
    """This machine's kept record ({'key', 'cheap_serial_below', 'pair_serial_below', ...}), or None."""
    record = read_json(key)
    if record is None:
        return None
    if not (_count(record.get("cheap_serial_below")) and _count(record.get("pair_serial_below"))):
        return None
    return record


def write_record(record):
    """Keeps record for its key (replacing an older one atomically); returns the path."""
    path = record_path(record["key"])
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(record, f, indent=1)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path
