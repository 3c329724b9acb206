"""Run as a script by taichi_sph.platform.backend.probe: `python gpu_probe.py cuda|vulkan`.

Initialises Taichi on the backend, runs one kernel and prints `ARCH <arch that ran>` and, for
Vulkan, `DEVICE <name>` (read from Taichi's trace log), so that the parent can tell a software
Vulkan driver from a GPU. A crash here ends only this process. It is a file, not `python -c`,
because Taichi compiles a kernel from its source file.
"""
import sys

import taichi as ti


def main(arch):
    ti.init(arch=getattr(ti, arch), log_level=ti.TRACE if arch == "vulkan" else ti.ERROR)
    a = ti.lang.impl.current_cfg().arch
    x = ti.field(ti.f32, 4)

    @ti.kernel
    def fill():
        for i in x:
            x[i] = i

    fill()
    if x.to_numpy().sum() != 6:
        return 1
    print("ARCH", "cpu" if a in (ti.x64, ti.arm64) else str(a).split(".")[-1], flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
