"""Golden values of the Poiseuille L2 error (Re = 1000, c0 = 10 m/s, CFL 0.25, midpoint, CPU f64)
for each beta, first order and MUSCL, at dp 0.04 (t = 1 s) and dp 0.02 (t = 0.5 s: the figure
already separates the three beta by orders of magnitude there, at half the cost).

Measured with tests/scene_runs.py, the same as
    scenes/poiseuille.py --dp DP --t-end T --beta B [--muscl] --quiet --no-pictures   (l2_error)
The tolerance is +-10 %: the runs are deterministic (bitwise repeatable on one machine), so
any change of the physics that moves the error shows, while a legitimate change of the
integrator's details (a few per cent) does not. Re-measure after a deliberate change of the
scheme and say why the numbers moved.
"""
import pytest

from scene_runs import poiseuille

TOLERANCE = 0.10
T_END = {0.04: 1.0, 0.02: 0.5}
GOLDEN_L2 = {  # (dp, muscl): {beta: l2_error}
    (0.04, False): {"c0": 0.4561, "zhang": 0.01687, "new": 0.001747},
    (0.04, True): {"c0": 0.09137, "zhang": 0.007136, "new": 0.001402},
    (0.02, False): {"c0": 0.1607, "zhang": 0.002473, "new": 0.0006001},
    (0.02, True): {"c0": 0.03330, "zhang": 0.001048, "new": 0.0005325},
}
ZHANG_ETA_01_L2 = {False: 0.001352, True: 0.001035}  # dp 0.04, t = 1 s, eta = 0.1
# beta = relative (eq. R1, not the paper's), dp 0.04, t = 1 s: at the level of the run with no
# dissipation at all (--beta-scale 0: 0.001382 first order, 0.001398 MUSCL), which is the point of
# it; Mach to the first power instead of squared gives 0.0048 at dp 0.02
RELATIVE_L2 = {False: 0.001437, True: 0.001299}


@pytest.mark.parametrize("beta", ["c0", "zhang", "new"])
@pytest.mark.parametrize("muscl", [False, True], ids=["first_order", "muscl"])
@pytest.mark.parametrize("dp", [0.04, 0.02])
def test_poiseuille_l2_golden(dp, muscl, beta):
    l2 = poiseuille(beta, dp, muscl, T_END[dp])["l2_error"]
    expected = GOLDEN_L2[dp, muscl][beta]
    assert abs(l2 / expected - 1) < TOLERANCE, (l2, expected)


@pytest.mark.parametrize("muscl", [False, True], ids=["first_order", "muscl"])
def test_poiseuille_l2_golden_relative(muscl):
    l2 = poiseuille("relative", 0.04, muscl, 1.0)["l2_error"]
    assert abs(l2 / RELATIVE_L2[muscl] - 1) < TOLERANCE, l2


@pytest.mark.parametrize("muscl", [False, True], ids=["first_order", "muscl"])
def test_eta_study_small_eta_is_several_times_more_accurate(muscl):
    """Paper Figs 4-5: zhang's dissipation scales with eta, so at dp 0.04 eta = 0.1 has an L2
    error several times below eta = 3 (measured 12.5x first order, 6.9x MUSCL). An eta that
    does not reach the beta (hard-coded, or dropped on the way) makes the two runs equal."""
    small = poiseuille("zhang", 0.04, muscl, 1.0, eta=0.1)["l2_error"]
    default = poiseuille("zhang", 0.04, muscl, 1.0, eta=3.0)["l2_error"]
    assert default > 5 * small, (small, default)
    assert abs(small / ZHANG_ETA_01_L2[muscl] - 1) < TOLERANCE, small
