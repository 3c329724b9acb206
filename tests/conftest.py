import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "scenes"))
for _group in ("studies", "figures", "bench", "testing"):  # the tools, by their module names
    sys.path.insert(0, os.path.join(ROOT, "tools", _group))
sys.path.insert(0, os.path.join(ROOT, "tools"))

# The suite's compiled kernels in an offline cache of their own, large enough to hold them all. In
# Taichi's shared default one (~/.cache/taichi, 100 MB, least recently used files dropped) the
# suite's kernels (one set per scheme and particle count) crowded each other out, and every
# run compiled most of them again (3-5 s a solver). The cache is keyed by each kernel's IR, so a
# changed kernel is compiled anew; the scene runs in subprocesses inherit these settings. A
# TI_OFFLINE_CACHE_FILE_PATH or TI_OFFLINE_CACHE_MAX_SIZE_OF_FILES already set is kept.
os.environ.setdefault("TI_OFFLINE_CACHE_FILE_PATH", os.path.join(
    os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "taichi_sph", "test-kernels"))
os.environ.setdefault("TI_OFFLINE_CACHE_MAX_SIZE_OF_FILES", str(1 << 30))  # bytes: 1 GiB (Taichi reads an int32)
# The loop cut-offs a developer kept for this machine (taichi_sph/platform/loop_calibration.py) do not
# reach the suite: it runs with the defaults, here and in the scene runs it starts.
os.environ["TAICHI_SPH_LOOP_POLICY_DIR"] = os.path.join(ROOT, ".pytest_cache", "no-loop-policy")


# The files that take longest (seconds of one core, kernels compiled afresh, before the suite was
# sped up: report_smoke 67, golden_poiseuille 54, shifting 52, integrators 36, baseline 33, ...),
# run first, longest first; the rest follow in their usual order. With `make test` (-n 2 --dist
# loadfile) each worker takes the next file when it is done, so the two end within a short file
# of each other: in xdist's own order (files with the most tests first) the one-test report
# smoke came last and kept one worker busy for a minute while the other idled.
LONGEST_FIRST = ("test_report_smoke.py", "test_golden_poiseuille.py", "test_shifting.py", "test_integrators.py",
                 "test_baseline.py", "test_pair_rates.py", "test_docs_commands.py", "test_beta_stats.py",
                 "test_poiseuille.py", "test_cli.py", "test_warm_runs.py", "test_neighbour_list.py",
                 "test_interrupt.py", "test_golden_jets.py", "test_neighbours.py", "test_frame.py")


def pytest_configure(config):
    """--dist loadfile hands out the files in the collection's order (not xdist's by test count)."""
    if getattr(config.option, "dist", None) == "loadfile":
        config.option.loadscopereorder = False


def pytest_collection_modifyitems(config, items):
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: a file's tests keep their order


@pytest.fixture(scope="session", autouse=True)
def taichi_cpu_f64():
    """One Taichi runtime for the in-process tests: CPU, f64. Scene runs use subprocesses."""
    from taichi_sph.platform import backend
    backend.init("cpu", "f64", quiet=True)
    yield


@pytest.fixture(scope="module", autouse=True)
def taichi_afresh_for_each_file(taichi_cpu_f64):
    """Each test file starts in a fresh Taichi runtime (CPU, f64). The offline cache keys a kernel
    by the tree of fields it reads, and a process's trees are numbered in the order its solvers
    were built: without this, a file's kernels had other keys whenever other files had run before
    it in its worker (xdist hands the files out by timing), and a rerun compiled them again
    (measured: a scheme built second in a process, its kernels cached from a run where it came
    first, 2.6 s; after a reset, 0.8 s). A file's module fixtures come after this one."""
    import taichi as ti
    from taichi_sph.platform import backend
    ti.reset()
    backend.init("cpu", "f64", quiet=True)
    yield


def run_script(*args, timeout=600):
    """Runs a scene or tool script in a fresh interpreter; returns CompletedProcess."""
    import subprocess
    return subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout)
