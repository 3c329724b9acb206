"""Bad input is refused with one line on stderr, a non-zero exit, no traceback, and nothing
written as if it were a result."""

import pytest

from conftest import run_script

BAD_POISEUILLE = [
    (["--dp", "-0.02"], "--dp must be positive"),
    (["--dp", "0"], "--dp must be positive"),
    (["--dp", "abc"], "not a number"),
    (["--dp", "0.2"], "too coarse"),
    (["--dp", "0.03"], "must divide"),
    (["--beta", "roe"], "unknown --beta"),
    (["--t-end", "-1"], "--t-end must be positive"),
    (["--t-end", "0"], "--t-end must be positive"),
    (["--h-factor", "0.3"], "--h-factor 0.3 is outside [1, 4]: below 1 the kernel sum"),
    (["--h-factor", "50"], "--h-factor 50 is outside [1, 4]: above 4"),
    (["--vmin", "0.5"], "--vmin 0.5 is not below"),  # the error pictures' range is symmetric
    (["--eta", "-3"], "--eta must not be negative"),
    (["--beta-scale", "-1"], "--beta-scale must not be negative"),
    (["--viscous-regularisation", "0"], "--viscous-regularisation must be positive"),
    (["--cfl", "0"], "--cfl must be positive"),
    (["--precision", "f16"], "invalid choice"),
    (["--cfl", "5"], "--cfl 5 is above 2"),
    (["--c0", "2"], "U_max/c0 = 0.5"),
    (["--c0", "1e300"], "steps (at most 1e+08)"),
    (["--snapshot-every", "1e-300"], "at most 10000 are written"),
    (["--threads", "100000"], "--threads must be from 1 to 1024"),
    (["--dp", "0.04", "--h-factor", "3"], "with --h-factor 3: the periodic length 0.4 m must hold two kernel "
                                          "supports (4 h = 0.48 m); use --h-factor <= 2.5"),
]


def _assert_refused(proc, expected):
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip() and not ln.startswith("[Taichi]")]
    assert len(lines) == 1, proc.stderr
    assert expected in lines[0]


@pytest.mark.parametrize("argv, expected", BAD_POISEUILLE)
def test_poiseuille_refuses_bad_input(tmp_path, argv, expected):
    out = tmp_path / "out"
    proc = run_script("scenes/poiseuille.py", *argv, "--out", str(out), "--quiet")
    _assert_refused(proc, expected)
    assert not out.exists(), "a refused run must not create its output folder"


def test_unwritable_output_folder_is_refused(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    proc = run_script("scenes/poiseuille.py", "--out", str(blocker / "sub"), "--quiet")
    _assert_refused(proc, "cannot write to output folder")


@pytest.mark.parametrize("argv, expected", [
    (["--dp", "0.1"], "too coarse"),
    (["--dp", "-1"], "--dp must be positive"),
    (["--beta", "C0"], "unknown --beta"),
    (["--speed", "-1"], "--speed must be positive"),
    (["--c0", "-20"], "--c0 must be positive"),
    (["--vmin", "2"], "--vmin 2 is not below the pictures' default upper end 1.25"),
    (["--vmax", "-1"], "--vmax -1 is not above the pictures' default lower end -0.25"),
    (["--vmin", "1", "--vmax", "0"], "--vmin must be below --vmax"),
    (["--h-factor", "0.99"], "outside [1, 4]"),
    (["--speed", "5.01", "--c0", "20"], "U/c0 = 0.25"),  # beyond the weakly-compressible bound
    (["--speed", "30", "--c0", "20"], "holds up to U/c0 = 0.25"),
    (["--offset", "1"], "--offset 1 must be in [0, 1)"),
    (["--offset", "-0.2"], "--offset -0.2 must be in [0, 1)"),
    (["--offset", "nan"], "must be in [0, 1)"),
    (["--offset", "0.999"], "--offset 0.999 with --dp 0.01: the jets (67 rows) would overlap by 0.067 of a row"),
])
def test_jet_refuses_bad_input(tmp_path, argv, expected):
    out = tmp_path / "out"
    proc = run_script("scenes/jet_impact.py", *argv, "--out", str(out), "--quiet")
    _assert_refused(proc, expected)
    assert proc.returncode == 2
    assert not out.exists()


def test_vmin_alone_is_fine_when_pictures_are_off_or_the_range_is_not_empty(tmp_path):
    proc = run_script("scenes/jet_impact.py", "--vmin", "2", "--no-pictures", "--dp", "0.04", "--t-end", "0.002",
                      "--out", str(tmp_path / "a"), "--quiet")
    assert proc.returncode == 0, proc.stderr


def test_h_factor_bounds_run(tmp_path):
    """Both ends of the accepted range run (the neighbour lists and walls size themselves)."""
    for script, hf, dp in (("scenes/poiseuille.py", "1", "0.04"), ("scenes/jet_impact.py", "4", "0.04")):
        proc = run_script(script, "--h-factor", hf, "--dp", dp, "--t-end", "0.002",
                          "--out", str(tmp_path / hf), "--quiet", "--no-pictures")
        assert proc.returncode == 0, proc.stderr


def test_help_lists_common_flags():
    proc = run_script("scenes/poiseuille.py", "--help")
    assert proc.returncode == 0
    for flag in ("--dp", "--t-end", "--beta", "--eta", "--muscl", "--c0", "--precision", "--arch",
                 "--cfl", "--out", "--snapshot-every", "--quiet"):
        assert flag in proc.stdout


def test_the_former_integrator_name_is_still_taken_with_a_note(tmp_path):
    """'verlet' was the midpoint scheme in two loops, not DualSPHysics' Verlet: it runs as
    midpoint-split, says so in one line, and the summary records the name it has now."""
    import json
    from conftest import run_script
    from taichi_sph.engine.config import SolverConfig
    assert SolverConfig(dp=0.1, c0=10.0, domain_lo=(0, 0), domain_hi=(1, 1), integrator="verlet").validate() \
        .integrator == "midpoint-split"
    proc = run_script("scenes/poiseuille.py", "--dp", "0.04", "--t-end", "0.005", "--integrator", "verlet",
                      "--no-pictures", "--quiet", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert [l for l in proc.stderr.splitlines() if l.strip()] == [
        "note: --integrator verlet is called midpoint-split now (it is not DualSPHysics' Verlet scheme)"]
    assert json.loads((tmp_path / "summary.json").read_text())["integrator"] == "midpoint-split"
