"""Benchmark: contraction + activation derivatives of the bird's 20 muscles, µs per call (printed only).

Run: ``python benchmarks/bench_muscle.py``.  Uses ``bird.muscles`` (calibrated l_opt, both
wings) when :func:`ibis_pin.load_bird` is available, else the published App. B set mirrored.
"""

from __future__ import annotations

import timeit

import numpy as np

from ibis_pin.muscle import (
    MTUParameters,
    SteadyStateLUT,
    activation_derivative,
    fibre_velocity,
    steady_state_fibre_length,
)
from ibis_pin.params import load_params


def twenty_muscles(params) -> MTUParameters:
    """The 20 MTUs of both wings: ``bird.muscles`` if the model loader exists, else App. B twice."""
    try:
        from ibis_pin import load_bird

        return MTUParameters.from_muscle_set(load_bird().muscles, params.muscle_model)
    except ImportError:
        one_wing = MTUParameters.from_params(params.muscles, params.muscle_model)
        return MTUParameters(
            f_iso=np.tile(one_wing.f_iso, 2),
            l_opt=np.tile(one_wing.l_opt, 2),
            l_slack_norm=np.tile(one_wing.l_slack_norm, 2),
            alpha0=np.tile(one_wing.alpha0, 2),
            names=tuple(f"{n}_{side}" for side in "RL" for n in one_wing.names),
        )


def microseconds(func, repeat: int = 7, number: int = 2000) -> float:
    """Best-of-``repeat`` time of one call of ``func`` [µs]."""
    return min(timeit.repeat(func, repeat=repeat, number=number)) / number * 1e6


def main() -> None:
    params = load_params()
    model = params.muscle_model
    mtu = twenty_muscles(params)
    rng = np.random.default_rng(0)
    l_mtu = mtu.reference_mtu_length() * rng.uniform(0.95, 1.05, mtu.size)
    a = rng.uniform(0.05, 1.0, mtu.size)
    s = rng.uniform(0.0, 1.0, mtu.size)
    l_ce = steady_state_fibre_length(l_mtu, a, mtu, model) * rng.uniform(0.99, 1.01, mtu.size)
    lut = SteadyStateLUT.build(mtu, model)

    def both():
        fibre_velocity(l_mtu, l_ce, a, mtu, model)
        activation_derivative(a, s, model)

    cases = [
        ("contraction derivative dl_CE/dt", lambda: fibre_velocity(l_mtu, l_ce, a, mtu, model), 2000),
        ("activation derivative da/dt", lambda: activation_derivative(a, s, model), 2000),
        ("contraction + activation", both, 2000),
        ("steady state, exact solver", lambda: steady_state_fibre_length(l_mtu, a, mtu, model), 50),
        ("steady state, LUT interpolation", lambda: lut.fibre_length(l_mtu, a), 2000),
    ]
    print(f"muscles: {mtu.size}")
    for label, func, number in cases:
        print(f"{label:<34s}: {microseconds(func, number=number):9.1f} µs/call")


if __name__ == "__main__":
    main()
