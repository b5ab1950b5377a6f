"""The 1-DOF sampled-wall theory (analyses/stiffness_theory.py) against closed forms derived
independently of its matrices (module docstring): the massless Jury bound, the large-mass ZOH
bound, the semi-implicit integrator's bound."""

import pytest

from hiro.analyses.stiffness_theory import Loop1D, damping_limit, k_max

T = 1e-3


@pytest.mark.parametrize("B", [0.0, 5.0, 10.0, 20.0])
def test_massless_wall_is_the_jury_bound(B):
    # m = 0.03 g << b T = 27 g: x_{k+1} = x_k + (T/b) u_k, B on the backward difference
    p = Loop1D(m_f=3e-5, m_t=0.0, b_p=27.0, substeps=3000, velocity="difference", T=T)
    want = 2 * (27.0 - B) / T
    assert k_max(p, B, k_hi=1e5) == pytest.approx(want, rel=0.015)


def test_massless_wall_damping_limit_is_b():
    # the constant term of z² − (1 − KT/b − B/b) z − B/b: |B/b| < 1
    p = Loop1D(m_f=3e-5, m_t=0.0, b_p=27.0, substeps=3000, velocity="difference", T=T)
    assert damping_limit(p, K=10.0) == pytest.approx(27.0, rel=0.02)


@pytest.mark.parametrize("B", [0.0, 5.0, 20.0])
def test_large_mass_behind_a_zoh_rises_with_damping(B):
    # m = 1 kg, no physical damping, c = 10 + B sampled on the measured velocity, exact ZOH (N large):
    # det Φ = 1 − cT/m + KT²/2m < 1  <=>  K < 2c/T
    p = Loop1D(m_f=1.0, m_t=0.0, c_s=10.0, substeps=2000, T=T)
    assert k_max(p, B, k_hi=2e5) == pytest.approx(2 * (10.0 + B) / T, rel=0.005)


@pytest.mark.parametrize("B", [0.0, 50.0])
def test_semi_implicit_step_at_the_period_falls_with_damping(B):
    # N = 1: det Φ = 1 − cT/m, P(−1) = 4 − KT²/m − 2cT/m  =>  K < 4m/T² − 2c/T
    m, c = 0.03, 2.0 + B
    p = Loop1D(m_f=m, m_t=0.0, c_s=2.0, substeps=1, T=T)
    assert k_max(p, B, k_hi=2e5, rel=1e-9) == pytest.approx(4 * m / T**2 - 2 * c / T, rel=1e-4)


def test_a_wrong_mass_split_changes_the_answer():
    # the force loop sees only the tool-side mass through the sensor: moving mass across the
    # sensor must change K_max (a model that ignored the split would not)
    a = Loop1D(m_f=0.024, m_t=0.005, c_s=3.0, K1=0.5, K2=200.0, substeps=10)
    b = Loop1D(m_f=0.005, m_t=0.024, c_s=3.0, K1=0.5, K2=200.0, substeps=10)
    assert abs(k_max(a, 5.0, 2e5) - k_max(b, 5.0, 2e5)) > 0.1 * k_max(a, 5.0, 2e5)
