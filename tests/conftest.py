import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "scenes"))
for _group in ("studies", "figures", "bench", "testing"):  # the tools, by their module names
    sys.path.insert(0, os.path.join(ROOT, "tools", _group))
sys.path.insert(0, os.path.join(ROOT, "tools"))


@pytest.fixture(scope="session", autouse=True)
def taichi_cpu_f64():
    """One Taichi runtime for the in-process tests: CPU, f64. Scene runs use subprocesses."""
    from taichi_sph.platform import backend
    backend.init("cpu", "f64", quiet=True)
    yield


def run_script(*args, timeout=600):
    """Runs a scene or tool script in a fresh interpreter; returns CompletedProcess."""
    import subprocess
    return subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout)
