"""Issue 9, the noise scale of coloured noise: a gravity-loaded arm joint's noise scale stays near
the noise (a seeded plant that is not the diagnosis model)."""

from __future__ import annotations


from test_diagnosis_physics import draw_seed   # one copy (tests/ is on sys.path)


def test_noise_scale_of_a_gravity_loaded_arm_joint_is_near_its_noise():
    """A clean HIRO log (perturbed plant, torque noise of 0.02 N·m RMS low-passed over 50-200 ms):
    the noise scale of the arm's shoulder joint, whose floor is the replay's resolution (0.3 % of
    its gravity torque), is not that floor multiplied by the colour correction 1/√(1 − ρ₁) (which
    made it about 5x the noise and hid a Coulomb friction 5x the noise)."""
    from hiro.analyses.diagnosis.adversarial import draw_adversarial
    from hiro.analyses.diagnosis.core import diagnose
    from hiro.analyses.diagnosis.hidden import NOISE

    seed = draw_seed(776525)
    print(f"clean arm seed {seed}")
    case = draw_adversarial(seed, duration=4.0, setups=("hiro3",), clean=True)
    d = diagnose(case.log, keep_series=False)
    for j in ("arm_j2", "arm_j3"):
        sigma = d.nominal["tau"][j]["noise"]
        assert 0.4 * NOISE["arm"] <= sigma <= 2.5 * NOISE["arm"], (seed, j, sigma)
    assert not d.causes and not d.unexplained, (seed, d.names(), d.unexplained)
