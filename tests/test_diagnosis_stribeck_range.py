"""A Stribeck fit without its Coulomb part is not a plausible friction (issue 9: a detent where the
joint dwells, draw 276543, was named a Stribeck hump with f_c = 0)."""

from __future__ import annotations


def test_a_stribeck_hump_without_coulomb_part_is_not_plausible():
    """f_c at its bound 0 beside a hump (what a detent where the joint dwells fits): implausible;
    the generator's own ratios (f_s/f_c up to ~41) stay plausible."""
    from hiro.analyses.diagnosis.effects.stribeck import Stribeck

    st = Stribeck()
    assert not st.plausible({"f_c": 0.0, "f_s": 0.0104, "v_s": 0.05}, None, "j")
    assert st.plausible({"f_c": 0.00219, "f_s": 0.02869, "v_s": 0.05}, None, "j")
    assert st.plausible({"f_c": 0.1, "f_s": 0.1 * 41, "v_s": 0.05}, None, "j")
    assert not st.plausible({"f_c": 0.01, "f_s": 0.009, "v_s": 0.05}, None, "j")
