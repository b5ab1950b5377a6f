"""Mobility counted from the DART model, requirements (2)-(3), the rank check (spec §2)."""

import numpy as np

from hiro.analyses.mobility import BALL_CONSTRAINT_DIM, count_assembly, count_mobility, k_max, min_fingers_for
from hiro.assembly import assemble


def test_knife_three_fingers_counted_from_the_model():
    asm = assemble("knife")
    assert all(c.getDimension() == BALL_CONSTRAINT_DIM for c in asm.constraints.values())
    m = count_assembly(asm)
    assert (m.N, m.m, m.sum_l, m.M, m.D, m.F_tool) == (11, 12, 18, 6, 9, 6)
    assert m.requirement_2 and m.requirement_3
    # the rotor, sensor and seat bodies are welded into their links: 9 finger links + knife + ground
    assert len(m.links) == 11


def test_tweezers_three_fingers():
    m = count_assembly(assemble("tweezers"))
    assert (m.N, m.m, m.sum_l, m.M, m.D, m.F_tool) == (12, 13, 19, 7, 9, 7)


def test_general_result_M_equals_k_plus_6_for_any_n():
    asm = assemble("tweezers")
    for fingers in (["thumb", "index"], ["thumb", "index", "middle"], ["thumb", "index", "middle", "ring"],
                    ["thumb", "index", "middle", "ring", "little"]):
        m = count_mobility(asm.robot, asm.tool_skel, fingers)
        assert m.M == 7 and m.D == 3 * len(fingers)
    assert [k_max(n) for n in (2, 3, 4, 5)] == [0, 3, 6, 9]
    assert [min_fingers_for(k) for k in (0, 1, 3, 4, 6, 7, 9)] == [2, 3, 3, 4, 4, 5, 5]


def test_two_fingers_pass_the_formula_but_lose_rank():
    asm = assemble("knife", ["thumb", "index"])
    m = count_assembly(asm)
    assert m.M == 6 and m.D == 6 and m.requirement_2 and m.requirement_3
    assert np.linalg.matrix_rank(asm.D_tool(), tol=1e-9) == 5
