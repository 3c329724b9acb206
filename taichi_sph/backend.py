"""Taichi initialisation, called by scene scripts and test fixtures (never at import)."""
import contextlib
import io
import sys

import taichi as ti

ARCHS = ("cpu", "cuda", "vulkan", "gpu")
PRECISIONS = ("f32", "f64")


def init(arch="cpu", precision="f64", quiet=False, **kwargs):
    """Initialises Taichi and returns the name of the arch that actually runs.

    Taichi falls back to the CPU when the requested GPU backend is missing; that is
    reported as one warning line on stderr, and the caller records the real arch."""
    if arch not in ARCHS:
        raise ValueError(f"unknown arch {arch!r}; choose one of {', '.join(ARCHS)}")
    if precision not in PRECISIONS:
        raise ValueError(f"unknown precision {precision!r}; choose f32 or f64")
    ti_arch = {"cpu": ti.cpu, "cuda": ti.cuda, "vulkan": ti.vulkan, "gpu": ti.gpu}[arch]
    fp = ti.f64 if precision == "f64" else ti.f32
    banner = io.StringIO()
    with contextlib.redirect_stdout(banner if quiet else sys.stdout):
        ti.init(arch=ti_arch, default_fp=fp, default_ip=ti.i32,
                log_level=ti.ERROR if quiet else ti.WARN, **kwargs)
    actual = current_arch()
    if arch != "gpu" and actual != arch:
        print(f"warning: arch {arch} is not available here; running on {actual}", file=sys.stderr)
    elif arch == "gpu" and actual == "cpu":
        print("warning: no GPU backend is available here; running on cpu", file=sys.stderr)
    return actual


def current_arch():
    a = ti.lang.impl.current_cfg().arch
    if a in (ti.x64, ti.arm64):
        return "cpu"
    return {ti.cuda: "cuda", ti.vulkan: "vulkan"}.get(a, str(a).split(".")[-1])


def taichi_version():
    return ".".join(str(v) for v in ti.__version__)
