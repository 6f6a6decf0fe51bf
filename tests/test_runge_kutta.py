"""The explicit Runge–Kutta steppers (ibis_pin.flight.runge_kutta, issue 15) are scipy's RK45 / RK23:
every step (t, y, proposed size, evaluation count, status) and every dense output bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate

from ibis_pin.exceptions import ParameterError
from ibis_pin.flight import runge_kutta
from ibis_pin.flight.hybrid import HybridDynamics
from ibis_pin.flight.setup import FlightSetup
from ibis_pin.gait.harmonic import Table51Gait


def _van_der_pol(t, y, mu=5.0):
    """Van der Pol oscillator, μ = 5: relaxation jumps that make the controller reject steps."""
    return [y[1], mu * (1.0 - y[0] ** 2) * y[1] - y[0]]


def _lockstep(method, fun, t0, y0, t_end, **options) -> tuple[int, int]:
    """Step scipy's and our solver side by side, asserting they agree bit for bit after every
    step (dense output at interior points too); returns (accepted steps, rejected trials)."""
    ref = getattr(scipy.integrate, method)(fun, t0, y0, t_end, **options)
    ours = getattr(runge_kutta, method)(fun, t0, y0, t_end, **options)
    assert ours.h_abs == ref.h_abs and ours.nfev == ref.nfev
    steps = 0
    while ref.status == "running":
        assert ref.step() == ours.step()
        steps += 1
        assert (ours.t, ours.t_old, ours.h_abs, ours.nfev, ours.status) == (ref.t, ref.t_old, ref.h_abs, ref.nfev,
                                                                           ref.status)
        assert np.array_equal(ours.y, ref.y) and ours.step_size == ref.step_size
        inside = np.linspace(ref.t_old, ref.t, 7)[1:-1]
        dense_ref, dense = ref.dense_output(), ours.dense_output()
        assert np.array_equal(dense(inside), dense_ref(inside))
        assert np.array_equal(dense(inside[2]), dense_ref(inside[2]))
    assert ours.status == "finished"
    start_evaluations = 1 if options.get("first_step") else 2  # f(t0) [and select_initial_step's trial]
    trials = (ref.nfev - start_evaluations) // ref.n_stages
    return steps, trials - steps


@pytest.mark.parametrize("method", ["RK45", "RK23"])
def test_steps_with_rejections_are_scipys(method):
    # property: Van der Pol μ = 5 over [0, 12] (two relaxation jumps), rtol 1e-6: rejected trials happen
    steps, rejected = _lockstep(method, _van_der_pol, 0.0, [2.0, 0.0], 12.0, rtol=1e-6, atol=1e-8)
    assert steps > 100 and rejected > 5


@pytest.mark.parametrize("method", ["RK45", "RK23"])
@pytest.mark.parametrize("options", [{"first_step": 0.37}, {"first_step": 1e-4, "max_step": 0.05},
                                     {"atol": np.array([1e-8, 1e-5])}])
def test_first_step_max_step_and_vector_atol_are_scipys(method, options):
    # property: a given first step (too large: rejected at once / small), a step bound, per-component atol
    options = {"rtol": 1e-6, "atol": 1e-8} | options
    steps, _ = _lockstep(method, _van_der_pol, 0.0, [2.0, 0.0], 6.0, **options)
    assert steps > 10


def test_backwards_and_zero_length_integrations_are_scipys():
    # property: t_bound < t0 steps backwards; t_bound = t0 finishes in one step with a constant interpolant
    _lockstep("RK45", _van_der_pol, 3.0, [2.0, 0.0], 0.0, rtol=1e-6, atol=1e-8)
    ours = runge_kutta.RK45(_van_der_pol, 1.0, [2.0, 0.0], 1.0)
    with pytest.raises(RuntimeError):  # scipy's error type (SolverError is one)
        ours.dense_output()
    assert ours.step() is None and ours.status == "finished"
    np.testing.assert_array_equal(ours.dense_output()(np.array([1.0, 1.0])), [[2.0, 2.0], [0.0, 0.0]])
    with pytest.raises(RuntimeError):
        ours.step()


def test_quarter_wingbeat_of_the_flight_is_scipys(bird):
    # property: HybridDynamics.rhs of the table51 gait at 15 m/s (the rhs ibis-pin flight integrates),
    # RK45 at the flight's tolerances (1e-9) over a quarter wingbeat
    setup = FlightSetup()
    dyn = HybridDynamics(bird, Table51Gait.from_params(bird.params), setup)
    y0 = dyn.initial_state({"base_x": 15.0, "base_z": -0.9})
    steps, rejected = _lockstep(setup.method, dyn.rhs, 0.0, y0, dyn.period_s / 4, rtol=setup.rtol, atol=setup.atol)
    assert setup.method == "RK45" and steps > 10 and rejected > 0


@pytest.mark.parametrize(("kwargs", "key"), [
    ({"first_step": 0.0}, "first_step"), ({"first_step": 10.0}, "first_step"), ({"max_step": -1.0}, "max_step"),
    ({"atol": [1e-6, 1e-6, 1e-6]}, "atol"), ({"atol": -1.0}, "atol"), ({"y0": [np.nan, 0.0]}, "y0"),
    ({"y0": [[1.0, 0.0]]}, "y0"),
])
def test_bad_input_names_the_argument(kwargs, key):
    # property: what scipy rejects with a ValueError is a ParameterError (a ValueError) naming the argument
    args = {"y0": [2.0, 0.0]} | kwargs
    with pytest.raises(ParameterError) as err:
        runge_kutta.RK45(_van_der_pol, 0.0, args.pop("y0"), 1.0, **args)
    assert err.value.key == key


def test_too_small_rtol_is_raised_with_a_warning_as_scipy_does():
    # property: rtol below 100 ε becomes 100 ε (scipy's common.validate_tol), with a warning
    with pytest.warns(UserWarning, match="rtol"):
        ours = runge_kutta.RK45(_van_der_pol, 0.0, [2.0, 0.0], 1.0, rtol=1e-20)
    assert ours.rtol == 100 * np.finfo(float).eps
