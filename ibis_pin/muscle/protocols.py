"""Driving signals of a standalone MTU experiment: MTU length l_mtu(t) and stimulation s(t).

A *length protocol* has ``length(t)`` [m] and its analytic ``rate(t)`` [m/s], both of shape
(m,) (no finite differences), and ``breakpoints(t0, t1)``: times where a signal is not smooth,
at which the integrator restarts.  A *stimulation* is callable, ``s(t)`` [-] of shape (m,) or
a scalar, with the same ``breakpoints``.  Any object with these methods can drive
:func:`ibis_pin.muscle.simulate.simulate_mtu`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike


def _as_array(value: ArrayLike) -> np.ndarray:
    return np.atleast_1d(np.asarray(value, dtype=float))


@dataclass(frozen=True)
class Isometric:
    """Constant MTU length ``l_mtu`` [m], shape (m,)."""

    l_mtu: ArrayLike

    def length(self, t: float) -> np.ndarray:
        """MTU length [m] at time ``t`` [s]."""
        return _as_array(self.l_mtu)

    def rate(self, t: float) -> np.ndarray:
        """MTU lengthening rate [m/s] (zero)."""
        return np.zeros_like(_as_array(self.l_mtu))

    def breakpoints(self, t0: float, t1: float) -> tuple[float, ...]:
        """No breakpoints."""
        return ()


@dataclass(frozen=True)
class Isokinetic:
    """Hold ``l_mtu_start`` [m] until ``t_start`` [s], then change length at ``velocity`` [m/s].

    ``velocity`` > 0 lengthens (eccentric), < 0 shortens (concentric); shapes (m,).
    """

    l_mtu_start: ArrayLike
    velocity: ArrayLike
    t_start: float = 0.0

    def length(self, t: float) -> np.ndarray:
        """MTU length [m] at time ``t`` [s]."""
        return _as_array(self.l_mtu_start) + _as_array(self.velocity) * max(t - self.t_start, 0.0)

    def rate(self, t: float) -> np.ndarray:
        """MTU lengthening rate [m/s] at time ``t`` [s]."""
        return _as_array(self.velocity) * (1.0 if t >= self.t_start else 0.0)

    def breakpoints(self, t0: float, t1: float) -> tuple[float, ...]:
        """The ramp start, if inside (t0, t1)."""
        return (self.t_start,) if t0 < self.t_start < t1 else ()


@dataclass(frozen=True)
class SinusoidalLength:
    """Work-loop length l_mtu = mean + amplitude · sin(2π f t + phase) [m]; shapes (m,).

    ``frequency_hz`` [Hz], ``phase`` [rad].
    """

    l_mtu_mean: ArrayLike
    amplitude: ArrayLike
    frequency_hz: float
    phase: float = 0.0

    def length(self, t: float) -> np.ndarray:
        """MTU length [m] at time ``t`` [s]."""
        angle = 2.0 * np.pi * self.frequency_hz * t + self.phase
        return _as_array(self.l_mtu_mean) + _as_array(self.amplitude) * np.sin(angle)

    def rate(self, t: float) -> np.ndarray:
        """MTU lengthening rate [m/s], analytic."""
        omega = 2.0 * np.pi * self.frequency_hz
        return _as_array(self.amplitude) * omega * np.cos(omega * t + self.phase)

    def breakpoints(self, t0: float, t1: float) -> tuple[float, ...]:
        """No breakpoints (smooth)."""
        return ()


@dataclass(frozen=True)
class ConstantStimulation:
    """Constant stimulation ``level`` [-] (scalar or shape (m,))."""

    level: ArrayLike

    def __call__(self, t: float) -> np.ndarray:
        """Stimulation [-] at time ``t`` [s]."""
        return np.asarray(self.level, dtype=float)

    def breakpoints(self, t0: float, t1: float) -> tuple[float, ...]:
        """No breakpoints."""
        return ()


@dataclass(frozen=True)
class PulseStimulation:
    """``level_on`` for t_on ≤ t < t_off, else ``level_off`` [-] (a twitch / tetanus pulse, times in s)."""

    t_on: float
    t_off: float
    level_on: ArrayLike = 1.0
    level_off: ArrayLike = 0.0

    def __call__(self, t: float) -> np.ndarray:
        """Stimulation [-] at time ``t`` [s]."""
        return np.asarray(self.level_on if self.t_on <= t < self.t_off else self.level_off, dtype=float)

    def breakpoints(self, t0: float, t1: float) -> tuple[float, ...]:
        """Switching times inside (t0, t1)."""
        return tuple(tb for tb in (self.t_on, self.t_off) if t0 < tb < t1)


@dataclass(frozen=True)
class BurstStimulation:
    """Periodic burst: ``level_on`` during a fraction ``duty`` of each cycle of ``frequency_hz`` [Hz].

    The burst of cycle k starts at (k + ``onset``)/f, ``onset`` a cycle fraction in [0, 1).
    """

    frequency_hz: float
    duty: float
    onset: float = 0.0
    level_on: ArrayLike = 1.0
    level_off: ArrayLike = 0.0

    def __call__(self, t: float) -> np.ndarray:
        """Stimulation [-] at time ``t`` [s]."""
        phase = (t * self.frequency_hz - self.onset) % 1.0
        return np.asarray(self.level_on if phase < self.duty else self.level_off, dtype=float)

    def breakpoints(self, t0: float, t1: float) -> tuple[float, ...]:
        """Burst starts and ends inside (t0, t1)."""
        k0 = int(np.floor(t0 * self.frequency_hz - self.onset)) - 1
        k1 = int(np.ceil(t1 * self.frequency_hz - self.onset)) + 1
        times = []
        for k in range(k0, k1 + 1):
            for fraction in (0.0, self.duty):
                tb = (k + self.onset + fraction) / self.frequency_hz
                if t0 < tb < t1:
                    times.append(tb)
        return tuple(sorted(times))
