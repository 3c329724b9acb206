"""--arch gpu: GPU backends probed in child processes, CUDA then Vulkan, never OpenGL; without a
GPU the run falls back to the CPU with one warning line and exit 0 (it used to segfault)."""
import json

from conftest import run_script
from taichi_sph.platform import backend


def test_gpu_order_is_cuda_then_vulkan_and_stops_at_the_first_that_works():
    tried = []

    def fake(works):
        def probe(arch):
            tried.append(arch)
            return arch in works, "works" if arch in works else "not available"
        return probe

    assert backend.GPU_ORDER == ("cuda", "vulkan")  # ti.gpu would try OpenGL too, and crash
    assert backend.pick_gpu(fake({"cuda", "vulkan"})) == ("cuda", {"cuda": "works"})
    assert tried == ["cuda"]
    tried.clear()
    arch, notes = backend.pick_gpu(fake({"vulkan"}))
    assert arch == "vulkan" and tried == ["cuda", "vulkan"]
    tried.clear()
    arch, notes = backend.pick_gpu(fake(set()))
    assert arch is None and notes == {"cuda": "not available", "vulkan": "not available"}


def test_a_crashing_probe_does_not_take_the_caller_down(tmp_path):
    crash = tmp_path / "crash.py"
    crash.write_text("import os, signal\nos.kill(os.getpid(), signal.SIGSEGV)\n")
    assert backend.probe("vulkan", script=str(crash)) == (False, "crashed")
    hang = tmp_path / "hang.py"
    hang.write_text("import time\ntime.sleep(60)\n")
    assert backend.probe("cuda", timeout=1.0, script=str(hang)) == (False, "no answer")


def test_the_probe_tells_a_software_vulkan_driver_from_a_gpu(tmp_path):
    fake = tmp_path / "fake_probe.py"
    fake.write_text("import sys\nprint('ARCH', sys.argv[1])\n"
                    "print('RHI Debug : Vulkan Device \"llvmpipe (LLVM 15.0.6, 256 bits)\" supports Vulkan')\n")
    works, note = backend.probe("vulkan", script=str(fake))
    assert not works and "software" in note and "llvmpipe" in note
    fake.write_text("import sys\nprint('ARCH', sys.argv[1])\n"
                    "print('RHI Debug : Vulkan Device \"NVIDIA H100\" supports Vulkan')\n")
    assert backend.probe("vulkan", script=str(fake)) == (True, "works")


def test_arch_gpu_runs_and_falls_back_with_one_warning_line(tmp_path):
    """Passes with and without a Vulkan driver: llvmpipe is not a GPU, so both fall back here."""
    out = tmp_path / "gpu"
    proc = run_script("scenes/jet_impact.py", "--arch", "gpu", "--dp", "0.04", "--t-end", "0.002",
                      "--out", str(out), "--quiet", "--no-pictures")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["arch_requested"] == "gpu" and s["status"] == "completed"
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    if s["arch"] == "cpu":
        assert len(lines) == 1 and lines[0].startswith("warning: no GPU backend works here"), proc.stderr
        assert "cuda:" in lines[0] and "vulkan:" in lines[0]
    else:  # a machine with a GPU
        assert s["arch"] in backend.GPU_ORDER and lines == [], proc.stderr
