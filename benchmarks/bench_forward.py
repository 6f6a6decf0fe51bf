"""Real-time factor of the forward simulation (CMC and open-loop playback) and where the
time goes. Prints figures; asserts nothing.

Usage: ``python benchmarks/bench_forward.py [--duration 1.0] [--profile-top 15] [--step-check]``

Real-time factor = simulated seconds per wall-clock second (targets of issue 7 on the
2-core machine: ≥ 1 for CMC, ≥ 10 for open-loop playback). The open-loop wing diverges
without feedback after ~0.4 s; its factor is measured over what it simulated.

``--step-check`` also integrates the open-loop playback at several fixed steps (control period
= step, or held at 1 ms) against h = 0.25 ms and prints the largest wing-angle difference
[deg] over the first 20, 50, 100 and 200 ms: whether a larger step than the default 1 ms is
safe for playback.
"""

from __future__ import annotations

import argparse
import cProfile
import functools
import io
import pathlib
import pstats
import time
import timeit

import numpy as np

from ibis_pin.control import ExcitationInverter, OpenLoopPlayback, excitation_for_activation
from ibis_pin.forward import ForwardDynamics, ForwardSetup, simulate
from ibis_pin.model import load_bird
from ibis_pin.paths import attachment_geometry
from ibis_pin.simulate_job import build_controller, initial_configuration
from ibis_pin.trim import trim


def _per_call_us(fn, number: int) -> float:
    return min(timeit.repeat(fn, number=number, repeat=3)) / number * 1e6


def _load() -> str:
    """The load average (1, 5, 15 min) of the machine, for the record."""
    path = pathlib.Path("/proc/loadavg")
    return " ".join(path.read_text().split()[:3]) if path.exists() else "n/a"


def step_check(bird, tr, q0, v0, inverse) -> None:
    """Open-loop playback at several fixed steps against h = 0.25 ms (see module docstring)."""
    runs = {}
    for step, period in ((0.25e-3, 1e-3), (0.5e-3, 1e-3), (1e-3, 1e-3), (1e-3, 2e-3), (2e-3, 2e-3)):
        dyn = ForwardDynamics(bird, ForwardSetup(free_dofs=tr.setup.free_dofs, step_s=step))
        ctrl = OpenLoopPlayback.from_inverse(inverse, period_s=period)
        y0 = dyn.initial_state(q0, v0, inverse.activations[0])
        runs[step, period] = simulate(dyn, ctrl, y0, 0.45, on_divergence="stop")
    ref = runs[0.25e-3, 1e-3]
    print("\nopen-loop step check: max |q_wing - q_wing(h = 0.25 ms)| [deg] up to t")
    for (step, period), res in runs.items():
        cells = []
        for t_cut in (0.02, 0.05, 0.1, 0.2):
            if res.t[-1] < t_cut:
                cells.append(f"{t_cut * 1e3:.0f} ms: diverged")
                continue
            keep = res.t <= t_cut + 1e-12
            rows = np.searchsorted(ref.t, res.t[keep] - 1e-12)
            err = np.degrees(np.abs(res.wing_angles()[keep] - ref.wing_angles()[rows]).max())
            cells.append(f"{t_cut * 1e3:.0f} ms: {err:6.2f}")
        stopped = res.extra.get("stopped")
        end = f"stops at {stopped['time_s']:.3f} s" if stopped else "no divergence"
        print(f"  h = {step * 1e3:.2f} ms, control {period * 1e3:.0f} ms: " + ", ".join(cells) + f"; {end}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.0, help="simulated seconds per run")
    parser.add_argument("--profile-top", type=int, default=15, help="functions shown in the profile")
    parser.add_argument("--step-check", action="store_true", help="open-loop accuracy against the step size")
    args = parser.parse_args()

    print(f"load average at start: {_load()}")
    bird = load_bird()
    t0 = time.perf_counter()
    tr = trim(bird, 15.0)
    print(f"trim at 15 m/s: {time.perf_counter() - t0:.1f} s")
    dyn = ForwardDynamics(bird, ForwardSetup(free_dofs=tr.setup.free_dofs))
    q0, v0 = initial_configuration(bird, tr)
    y = dyn.initial_state(q0, v0, 0.05)
    ev = dyn.evaluate(0.0, y)
    s, r = np.full(20, 0.1), np.zeros(14)
    table = bird.muscles.attachments
    timings = {
        "model evaluation (paths + aero + muscles + rnea + crba)": lambda: dyn.evaluate(0.0, y),
        "  of which aerodynamics (blade element)": lambda: dyn.aero.evaluate(ev.q, ev.v),
        "  of which muscle paths (attachment_geometry)": lambda: attachment_geometry(
            dyn.model, dyn.geometry_data, table, ev.q, ev.v
        ),
        "semi-implicit step after the evaluation": lambda: dyn.step_semi_implicit(ev, y, 1e-3, s, r),
        "excitation inversion (20 muscles)": lambda: excitation_for_activation(
            ev.activation, ev.activation + 0.01, 1e-3, dyn.mm
        ),
        "  with the grid set up once (ExcitationInverter)": functools.partial(
            ExcitationInverter(1e-3, dyn.mm), ev.activation, ev.activation + 0.01
        ),
    }
    for label, fn in timings.items():
        print(f"{label:<58s} {_per_call_us(fn, 300):8.1f} us")

    for controller in ("cmc", "open-loop"):
        ctrl, y0 = build_controller(bird, dyn, tr, controller, q0, v0)
        if controller == "cmc":
            state = dyn.state(dyn.evaluate(0.0, y0))
            label = "CMC control step (2 rnea, 2 wing QPs, excitations)"
            call = functools.partial(ctrl, 0.0, state)
            print(f"{label:<58s} {_per_call_us(call, 200):8.1f} us")
        profiler = cProfile.Profile()
        profiler.enable()
        res = simulate(dyn, ctrl, y0, args.duration, on_divergence="stop")
        profiler.disable()
        stopped = res.extra.get("stopped")
        note = f" (stopped at {stopped['time_s']:.3f} s: {stopped['reason']})" if stopped else ""
        print(
            f"\n{controller}: {res.duration_s:.3f} s simulated in {res.wall_time_s:.2f} s wall "
            f"-> real-time factor {res.real_time_factor:.3f}{note}; {res.n_evaluations} evaluations, "
            f"{res.wall_time_s / max(res.n_evaluations, 1) * 1e6:.0f} us per step (with profiler overhead)"
        )
        buf = io.StringIO()
        pstats.Stats(profiler, stream=buf).sort_stats("tottime").print_stats(args.profile_top)
        print("\n".join(line for line in buf.getvalue().splitlines() if line.strip())[:6000])
        fresh, y0 = build_controller(bird, dyn, tr, controller, q0, v0)
        res = simulate(dyn, fresh, y0, args.duration, on_divergence="stop")
        print(
            f"{controller} without profiler: real-time factor {res.real_time_factor:.3f} "
            f"({res.wall_time_s / max(res.n_evaluations, 1) * 1e6:.0f} us per step; load {_load()})"
        )
        if args.step_check and controller == "open-loop":
            step_check(bird, tr, q0, v0, fresh.inverse)


if __name__ == "__main__":
    main()
