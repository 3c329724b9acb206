"""Taichi initialisation, called by scene scripts and test fixtures (never at import).

``gpu`` is resolved here rather than by ``ti.init(arch=ti.gpu)``, which tries OpenGL among
others and can crash the process (a segfault on a machine without a GPU): CUDA, then Vulkan,
are each probed in a child process, so a backend that crashes takes only the probe down.
Taichi itself is imported only when a function below needs it.
"""
import contextlib
import io
import os
import re
import subprocess
import sys

ARCHS = ("cpu", "cuda", "vulkan", "gpu")
PRECISIONS = ("f32", "f64")
GPU_ORDER = ("cuda", "vulkan")  # what `gpu` tries, in this order; never OpenGL
PROBE_TIMEOUT = 60.0  # seconds; a probe that hangs counts as "not available"

# software Vulkan drivers: they run the GPU code path on the CPU, more slowly than `cpu`
SOFTWARE_VULKAN = ("llvmpipe", "lavapipe", "swiftshader", "softpipe")


def probe(arch, timeout=PROBE_TIMEOUT, script=None):
    """(works, note): whether Taichi initialises `arch` (cuda or vulkan) and runs a kernel on
    a GPU, tried in a child process (taichi_sph/platform/gpu_probe.py) so that a crashing driver cannot
    take the caller down; a software Vulkan device does not count as a GPU."""
    script = script or os.path.join(os.path.dirname(os.path.abspath(__file__)), "gpu_probe.py")
    env = dict(os.environ, ENABLE_TAICHI_HEADER_PRINT="0", TI_ENABLE_PYBUF="0")
    try:
        proc = subprocess.run([sys.executable, script, arch], capture_output=True, text=True,
                              timeout=timeout, env=env, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return False, "no answer"
    except OSError as e:
        return False, str(e)
    if proc.returncode != 0:
        return False, "crashed" if proc.returncode < 0 else "failed"
    if f"ARCH {arch}" not in proc.stdout.splitlines():
        return False, "not available"
    device = re.search(r'Vulkan Device "([^"]+)"', proc.stdout + proc.stderr)
    if device and any(k in device.group(1).lower() for k in SOFTWARE_VULKAN):
        return False, f"software driver only ({device.group(1).split(' (')[0]})"
    return True, "works"


def pick_gpu(probe=probe):
    """(the first backend of GPU_ORDER that works here or None, {arch: note})."""
    notes = {}
    for arch in GPU_ORDER:
        works, notes[arch] = probe(arch)
        if works:
            return arch, notes
    return None, notes


def init(arch="cpu", precision="f64", quiet=False, **kwargs):
    """Initialises Taichi and returns the name of the arch that actually runs.

    A requested GPU backend that is missing falls back to the CPU, reported as one warning
    line on stderr; the caller records the real arch. `gpu` means the first of cuda, vulkan
    that runs on a GPU here: a software Vulkan driver (Mesa's llvmpipe) does not count, since it
    runs the GPU code path on the CPU more slowly than `cpu` (ask for `vulkan` to use it)."""
    if arch not in ARCHS:
        raise ValueError(f"unknown arch {arch!r}; choose one of {', '.join(ARCHS)}")
    if precision not in PRECISIONS:
        raise ValueError(f"unknown precision {precision!r}; choose f32 or f64")
    wanted, notes = arch, {}
    if arch == "gpu":
        arch, notes = pick_gpu()
        arch = arch or "cpu"
    import taichi as ti
    ti_arch = {"cpu": ti.cpu, "cuda": ti.cuda, "vulkan": ti.vulkan}[arch]
    fp = ti.f64 if precision == "f64" else ti.f32
    banner = io.StringIO()
    # a GPU backend that falls back prints Taichi's own warning too: one line of ours instead
    fallback_quiet = quiet or arch != "cpu"
    with contextlib.redirect_stdout(banner if quiet else sys.stdout):
        ti.init(arch=ti_arch, default_fp=fp, default_ip=ti.i32,
                log_level=ti.ERROR if fallback_quiet else ti.WARN, **kwargs)
    actual = current_arch()
    if wanted == "gpu" and actual == "cpu":
        tried = ", ".join(f"{a}: {n}" for a, n in notes.items())
        print(f"warning: no GPU backend works here ({tried}); running on cpu", file=sys.stderr)
    elif wanted != "gpu" and actual != arch:
        print(f"warning: arch {arch} is not available here; running on {actual}", file=sys.stderr)
    return actual


def current_arch():
    import taichi as ti
    a = ti.lang.impl.current_cfg().arch
    if a in (ti.x64, ti.arm64):
        return "cpu"
    return {ti.cuda: "cuda", ti.vulkan: "vulkan"}.get(a, str(a).split(".")[-1])


def taichi_version():
    import taichi as ti
    return ".".join(str(v) for v in ti.__version__)
