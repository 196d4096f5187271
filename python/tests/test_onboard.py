"""OnboardController: the controller stepped from a loop of one's own commands what the
relative model asks of it."""

import numpy as np
import pytest

import coni

LEVEL = (1.0, 0.0, 0.0, 0.0)
HOVER_MPS2 = 9.81


def baseline_step(p_N_m, point=(-1.0, 0.0, 2.0)):
    """One step of the baseline preset (the paper's: no estimator, the measurement is x0) at rest."""
    controller = coni.OnboardController(controller="baseline")
    return controller.step(0.0, point, p_N_m, (0, 0, 0), LEVEL)


def test_at_the_point_it_hovers():
    """At rest on the point, level, with the target still: the hover command, T = g and no
    rates, to within what the solver's tolerances leave (1e-3 m/s^2, 1e-3 rad/s: a thousandth
    of the climb command below)."""
    step = baseline_step((-1.0, 0.0, 2.0))
    assert step["status"] == "solved" and not step["fallback"] and not step["from_estimator"]
    assert abs(step["thrust_mps2"] - HOVER_MPS2) < 1e-3
    assert np.max(np.abs(step["rate_B_radps"])) < 1e-3
    np.testing.assert_array_equal(step["x0_p_N_m"], (-1.0, 0.0, 2.0))


def test_below_the_point_it_climbs_and_above_it_descends():
    """Half a metre low it pushes more than hover, half a metre high less: p_z's sign reaches T."""
    assert baseline_step((-1.0, 0.0, 1.5))["thrust_mps2"] > HOVER_MPS2 + 0.5
    assert baseline_step((-1.0, 0.0, 2.5))["thrust_mps2"] < HOVER_MPS2 - 0.5


def test_behind_the_point_it_pitches_forward():
    """A metre behind the point (x too small) it rotates to accelerate along +x: a positive
    body rate about y (nose down in FLU)."""
    step = baseline_step((-2.0, 0.0, 2.0))
    assert step["rate_B_radps"][1] > 0.1


def test_the_default_preset_on_its_estimator():
    """The default preset fuses the measurements and IMU samples it is given: after a second of
    inputs at 100 Hz its x0 comes from the estimator and stays on the measured point."""
    controller = coni.OnboardController()
    reference = coni.author({"name": "hold", "start": {"position": [-1.0, 0.0, 2.0]},
                             "goal": {"position": [-1.0, 0.0, 1.9]}, "limits": {"max_speed_mps": 1.0, "max_accel_mps2": 1.0}})
    for k in range(100):
        t = 0.01 * k
        controller.add_imu(t, t, (0, 0, HOVER_MPS2), (0, 0, 0))
        controller.add_measurement(t, t, (-1.0, 0.0, 2.0), (0, 0, 0), LEVEL)
        step = controller.step(t, reference, (-1.0, 0.0, 2.0), (0, 0, 0), LEVEL)
    assert step["from_estimator"] and step["status"] == "solved"
    assert np.linalg.norm(step["x0_p_N_m"] - np.array([-1.0, 0.0, 2.0])) < 0.01


def test_errors():
    """A preset or an input that is wrong is an InputError naming it."""
    with pytest.raises(coni.InputError, match="nope"):
        coni.OnboardController(controller="nope")
    controller = coni.OnboardController()
    with pytest.raises(coni.InputError, match="q_NB"):
        controller.add_measurement(0.0, 0.0, (0, 0, 0), (0, 0, 0), (2.0, 0, 0, 0))
    with pytest.raises(coni.InputError, match="p_N_m: expected 3 numbers"):
        controller.step(0.0, (0, 0, 1), (0, 0), (0, 0, 0), LEVEL)
