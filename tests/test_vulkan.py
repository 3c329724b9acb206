"""The GPU code path on Vulkan (Mesa's software driver in CI): every scene agrees with the CPU."""
import json

import h5py
import numpy as np
import pytest

from conftest import run_script


def _run(tmp_path, scene, arch, *argv):
    out = tmp_path / f"{scene}_{arch}"
    proc = run_script(f"scenes/{scene}.py", "--arch", arch, "--out", str(out), "--quiet", "--no-pictures", *argv)
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    if arch == "vulkan" and s["arch"] != "vulkan":
        pytest.skip("no Vulkan driver on this machine (install mesa-vulkan-drivers libvulkan1)")
    return out, s


def _last_snapshot(out):
    with h5py.File(out / "particles.h5", "r") as f:
        g = f["snapshots"][sorted(f["snapshots"])[-1]]
        return {k: g[k][()] for k in ("position", "velocity", "pressure")}


def test_poiseuille_vulkan_matches_cpu_f64(tmp_path):
    argv = ("--dp", "0.04", "--t-end", "0.05", "--beta", "zhang", "--muscl")
    out_v, s_v = _run(tmp_path, "poiseuille", "vulkan", *argv)
    out_c, s_c = _run(tmp_path, "poiseuille", "cpu", *argv)
    assert s_v["steps"] == s_c["steps"]
    assert abs(s_v["l2_error"] - s_c["l2_error"]) < 1e-6 * s_c["l2_error"]
    v, c = _last_snapshot(out_v), _last_snapshot(out_c)
    np.testing.assert_allclose(v["velocity"], c["velocity"], atol=1e-10)


def test_jet_vulkan_matches_cpu_f32(tmp_path):
    argv = ("--dp", "0.04", "--t-end", "0.01", "--beta", "new", "--muscl", "--precision", "f32")
    out_v, s_v = _run(tmp_path, "jet_impact", "vulkan", *argv)
    out_c, s_c = _run(tmp_path, "jet_impact", "cpu", *argv)
    # f32 on two backends rounds differently: the same peaks to 1e-3, the same field to 1e-2 of rho0 c0 U
    assert abs(s_v["max_pressure_nondim"] - s_c["max_pressure_nondim"]) < 1e-3
    assert abs(s_v["peak_pressure_nondim"] - s_c["peak_pressure_nondim"]) < 1e-3
    v, c = _last_snapshot(out_v), _last_snapshot(out_c)
    assert np.max(np.abs(v["pressure"] - c["pressure"])) < 1e-2 * s_c["pressure_reference"]


def test_dam_break_vulkan_matches_cpu_f64(tmp_path):
    """Gravity, free-slip walls with their normals, the hydrostatic jump and the wall pairs' beta
    on the GPU code path: the same front and the same field as the CPU's after 0.05 s."""
    argv = ("--dp", "0.1", "--t-end", "0.05", "--snapshot-every", "0.025")
    out_v, s_v = _run(tmp_path, "dam_break", "vulkan", *argv)
    out_c, s_c = _run(tmp_path, "dam_break", "cpu", *argv)
    assert s_v["steps"] == s_c["steps"]
    assert abs(s_v["front_over_L"] - s_c["front_over_L"]) < 1e-9
    v, c = _last_snapshot(out_v), _last_snapshot(out_c)
    np.testing.assert_allclose(v["velocity"], c["velocity"], atol=1e-9)
    np.testing.assert_allclose(v["pressure"], c["pressure"], atol=1e-6 * s_c["pressure_reference"])
