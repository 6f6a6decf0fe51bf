"""Explicit embedded Runge–Kutta steppers with error control and dense output (issue 15).

:class:`RK45` (Dormand–Prince 5(4), quartic dense output of Shampine) and :class:`RK23`
(Bogacki–Shampine 3(2), cubic Hermite dense output) step an ODE ẏ = f(t, y) with local
extrapolation: each step takes the higher-order solution and controls the error of the
embedded lower-order one in the rms norm of e / (atol + rtol max(|y|, |y_new|)) (Hairer,
Nørsett & Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., Sec. II.4). An
accepted step with error norm ε < 1 scales h by min(10, 0.9 ε^(−1/(p+1))) (p the embedded
order; no growth right after a rejection), a rejected one by max(0.2, 0.9 ε^(−1/(p+1))). The
first step is chosen by Hairer–Nørsett–Wanner's algorithm (II.4) unless ``first_step`` is given.

These are the classes ``scipy.integrate.RK45`` / ``RK23`` of SciPy 1.17 (BSD-3-Clause, © SciPy
developers; reference: ``scipy/integrate/_ivp/rk.py``, ``base.py``, ``common.py``): the same
tableaux and the same numpy operations in the same order, so every step, evaluation count and
dense output is scipy's bit for bit (``tests/test_runge_kutta.py``). They exist so that
``ibis-pin flight`` does not import ``scipy.integrate``, whose import (it pulls in
``scipy.optimize``, ``scipy.special`` and ``scipy.spatial``) cost ~0.13 s of its start-up.
Left out: ``vectorized`` right-hand sides and the warning on extraneous keyword arguments.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np

from ibis_pin.exceptions import ParameterError, SolverError

#: Multiplies the step size factor that the asymptotic error behaviour predicts.
SAFETY = 0.9
#: Smallest factor of a step size decrease, largest of an increase.
MIN_FACTOR = 0.2
MAX_FACTOR = 10
#: Machine epsilon of float64 (rtol is raised to at least 100 EPS).
EPS = np.finfo(float).eps
TOO_SMALL_STEP = "Required step size is less than spacing between numbers."


def rms_norm(x: np.ndarray) -> float:
    """Root-mean-square norm ‖x‖₂ / √n."""
    return np.linalg.norm(x) / x.size ** 0.5


def select_initial_step(
    fun: Callable, t0: float, y0: np.ndarray, t_bound: float, max_step: float, f0: np.ndarray,
    direction: float, order: int, rtol, atol,
) -> float:
    """First step size |h| [time unit] (Hairer, Nørsett & Wanner, Sec. II.4, "starting step
    size"): h0 = 0.01 d0/d1 from the scaled norms of y0 and f0, one explicit Euler trial
    evaluation for d2 ≈ ‖f′‖, h1 = (0.01 / max(d1, d2))^(1/(order+1)); the result
    min(100 h0, h1, |t_bound − t0|, max_step). ``order`` is the error estimator's order."""
    if y0.size == 0:
        return np.inf
    interval_length = abs(t_bound - t0)
    if interval_length == 0.0:
        return 0.0
    scale = atol + np.abs(y0) * rtol
    d0 = rms_norm(y0 / scale)
    d1 = rms_norm(f0 / scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, interval_length)  # the trial evaluation stays inside [t0, t_bound]
    y1 = y0 + h0 * direction * f0
    f1 = fun(t0 + h0 * direction, y1)
    d2 = rms_norm((f1 - f0) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1 / (order + 1))
    return min(100 * h0, h1, interval_length, max_step)


def _tolerances(rtol, atol, n: int):
    """``rtol`` (raised to 100 EPS with a warning) and ``atol`` as an array (scalar or (n,))."""
    if np.any(rtol < 100 * EPS):
        warnings.warn(f"At least one element of `rtol` is too small. Setting `rtol = np.maximum(rtol, {100 * EPS})`.",
                      stacklevel=4)
        rtol = np.maximum(rtol, 100 * EPS)
    atol = np.asarray(atol)
    if atol.ndim > 0 and atol.shape != (n,):
        raise ParameterError("atol", f"shape {atol.shape} is neither scalar nor ({n},)")
    if np.any(atol < 0):
        raise ParameterError("atol", "must be non-negative")
    return rtol, atol


class DenseOutput:
    """The interpolant of one step from ``t_old`` to ``t``: y(t′) = y_old + h Q p(x),
    x = (t′ − t_old)/h, p = (x, x², …, x^(k+1)); ``Q`` (n, k+1) = Kᵀ P."""

    def __init__(self, t_old: float, t: float, y_old: np.ndarray, Q: np.ndarray):
        self.t_old, self.t = t_old, t
        self.t_min, self.t_max = min(t, t_old), max(t, t_old)
        self.h = t - t_old
        self.Q = Q
        self.order = Q.shape[1] - 1
        self.y_old = y_old

    def __call__(self, t) -> np.ndarray:
        """The state (n,) at the time ``t`` or (n, m) at the times ``t`` (m,)."""
        t = np.asarray(t)
        if t.ndim > 1:
            raise ParameterError("t", "must be a float or a 1-D array")
        x = (t - self.t_old) / self.h
        if t.ndim == 0:
            p = np.cumprod(np.tile(x, self.order + 1))
        else:
            p = np.cumprod(np.tile(x, (self.order + 1, 1)), axis=0)
        y = self.h * np.dot(self.Q, p)
        if y.ndim == 2:
            y += self.y_old[:, None]
        else:
            y += self.y_old
        return y


class ConstantDenseOutput:
    """The interpolant of a step of zero length (or of a system of no equations): ``value``."""

    def __init__(self, t_old: float, t: float, value: np.ndarray):
        self.t_old, self.t = t_old, t
        self.t_min, self.t_max = min(t, t_old), max(t, t_old)
        self.value = value

    def __call__(self, t) -> np.ndarray:
        """``value`` (n,) at the time ``t`` or (n, m) at the times ``t`` (m,)."""
        t = np.asarray(t)
        if t.ndim > 1:
            raise ParameterError("t", "must be a float or a 1-D array")
        if t.ndim == 0:
            return self.value
        out = np.empty((self.value.shape[0], t.shape[0]))
        out[:] = self.value[:, None]
        return out


class RungeKutta:
    """An explicit embedded Runge–Kutta method (Butcher tableau ``A``, ``B``, ``C``; error
    weights ``E``; dense output matrix ``P``) stepping ẏ = ``fun``(t, y) from (t0, y0) towards
    ``t_bound``.

    :param fun: right-hand side ``fun(t, y) -> (n,)``.
    :param t0: initial time; ``t_bound`` the time not stepped past (either direction).
    :param y0: initial state (n,) (real or complex).
    :param max_step: largest step size (> 0); ``rtol``, ``atol`` the tolerances (``atol``
        scalar or (n,)); ``first_step`` the first step size (0 < first_step ≤ |t_bound − t0|),
        default chosen by :func:`select_initial_step`.
    :raises ParameterError: ``y0`` not 1-D or not finite, or a bad step size or tolerance.

    Attributes, as scipy's: ``t``, ``y`` (the current state), ``t_old``, ``status``
    (``"running"``, ``"finished"``, ``"failed"``), ``h_abs`` (the step size proposed next),
    ``nfev`` (right-hand side evaluations), ``n``, ``direction``.
    """

    C: np.ndarray
    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    P: np.ndarray
    order: int
    error_estimator_order: int
    n_stages: int

    def __init__(self, fun: Callable, t0: float, y0, t_bound: float, max_step: float = np.inf,
                 rtol=1e-3, atol=1e-6, first_step: float | None = None):
        self.t_old, self.t, self.t_bound = None, t0, t_bound
        y0 = np.asarray(y0)
        dtype = complex if np.issubdtype(y0.dtype, np.complexfloating) else float
        self.y = y0.astype(dtype, copy=False)
        if self.y.ndim != 1:
            raise ParameterError("y0", "must be 1-dimensional")
        if not np.isfinite(self.y).all():
            raise ParameterError("y0", "all components of the initial state must be finite")
        self._fun, self._dtype = fun, dtype
        self.direction = np.sign(t_bound - t0) if t_bound != t0 else 1
        self.n = self.y.size
        self.status = "running"
        self.nfev = 0
        self.y_old = None
        if max_step <= 0:
            raise ParameterError("max_step", "must be positive")
        self.max_step = max_step
        self.rtol, self.atol = _tolerances(rtol, atol, self.n)
        self.f = self.fun(self.t, self.y)
        if first_step is None:
            self.h_abs = select_initial_step(self.fun, self.t, self.y, t_bound, max_step, self.f, self.direction,
                                             self.error_estimator_order, self.rtol, self.atol)
        elif first_step <= 0:
            raise ParameterError("first_step", "must be positive")
        elif first_step > np.abs(t_bound - t0):
            raise ParameterError("first_step", "exceeds the integration interval")
        else:
            self.h_abs = first_step
        self.K = np.empty((self.n_stages + 1, self.n), dtype=self.y.dtype)
        self.error_exponent = -1 / (self.error_estimator_order + 1)
        self.h_previous = None

    def fun(self, t: float, y: np.ndarray) -> np.ndarray:
        """The right-hand side at (t, y) as an array of the state's dtype, counted in ``nfev``."""
        self.nfev += 1
        return np.asarray(self._fun(t, y), dtype=self._dtype)

    @property
    def step_size(self) -> float | None:
        """|t − t_old| of the last step (None before the first)."""
        return None if self.t_old is None else np.abs(self.t - self.t_old)

    def step(self) -> str | None:
        """Take one accepted step (``status`` becomes ``"finished"`` at ``t_bound``, ``"failed"``
        when the step size falls below the spacing of floats at t); returns the failure message
        or None.

        :raises SolverError: the solver has finished or failed (a RuntimeError, as scipy's)."""
        if self.status != "running":
            raise SolverError("Attempt to step on a failed or finished solver.")
        if self.n == 0 or self.t == self.t_bound:  # no equations or no interval
            self.t_old = self.t
            self.t = self.t_bound
            self.status = "finished"
            return None
        t = self.t
        success, message = self._step_impl()
        if not success:
            self.status = "failed"
        else:
            self.t_old = t
            if self.direction * (self.t - self.t_bound) >= 0:
                self.status = "finished"
        return message

    def _stages(self, t: float, y: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """One Runge–Kutta step of size ``h`` from (t, y) with the stages in the rows of
        ``K`` (K[0] = f(t, y), K[-1] = f(t + h, y_new)); returns y_new and f(t + h, y_new)."""
        K = self.K
        K[0] = self.f
        for s, (a, c) in enumerate(zip(self.A[1:], self.C[1:], strict=True), start=1):
            dy = np.dot(K[:s].T, a[:s]) * h
            K[s] = self.fun(t + c * h, y + dy)
        y_new = y + h * np.dot(K[:-1].T, self.B)
        f_new = self.fun(t + h, y_new)
        K[-1] = f_new
        return y_new, f_new

    def _step_impl(self) -> tuple[bool, str | None]:
        """Trials from the proposed step size (bounded by ``max_step`` and 10 ulp of t, cut at
        ``t_bound``) until one's error norm is below 1; the next size proposed from it."""
        t, y = self.t, self.y
        min_step = 10 * np.abs(np.nextafter(t, self.direction * np.inf) - t)
        if self.h_abs > self.max_step:
            h_abs = self.max_step
        elif self.h_abs < min_step:
            h_abs = min_step
        else:
            h_abs = self.h_abs
        step_rejected = False
        while True:
            if h_abs < min_step:
                return False, TOO_SMALL_STEP
            t_new = t + h_abs * self.direction
            if self.direction * (t_new - self.t_bound) > 0:
                t_new = self.t_bound  # the step is cut at the end
            h = t_new - t
            h_abs = np.abs(h)
            y_new, f_new = self._stages(t, y, h)
            scale = self.atol + np.maximum(np.abs(y), np.abs(y_new)) * self.rtol
            error_norm = rms_norm(np.dot(self.K.T, self.E) * h / scale)
            if error_norm < 1:
                factor = MAX_FACTOR if error_norm == 0 else min(MAX_FACTOR, SAFETY * error_norm ** self.error_exponent)
                h_abs *= min(1, factor) if step_rejected else factor
                break
            h_abs *= max(MIN_FACTOR, SAFETY * error_norm ** self.error_exponent)
            step_rejected = True
        self.h_previous = h
        self.y_old = y
        self.t, self.y, self.h_abs, self.f = t_new, y_new, h_abs, f_new
        return True, None

    def dense_output(self) -> DenseOutput | ConstantDenseOutput:
        """The interpolant over the last step.

        :raises SolverError: no step taken yet (a RuntimeError, as scipy's)."""
        if self.t_old is None:
            raise SolverError("Dense output is available after a successful step was made.")
        if self.n == 0 or self.t == self.t_old:
            return ConstantDenseOutput(self.t_old, self.t, self.y)
        return DenseOutput(self.t_old, self.t, self.y_old, self.K.T.dot(self.P))


class RK23(RungeKutta):
    """Bogacki–Shampine 3(2) (Bogacki & Shampine, Appl. Math. Lett. 2(4), 321–325, 1989):
    third-order steps, second-order error control, cubic Hermite dense output."""

    order = 3
    error_estimator_order = 2
    n_stages = 3
    C = np.array([0, 1/2, 3/4])
    A = np.array([[0, 0, 0], [1/2, 0, 0], [0, 3/4, 0]])
    B = np.array([2/9, 1/3, 4/9])
    E = np.array([5/72, -1/12, -1/9, 1/8])
    P = np.array([[1, -4 / 3, 5 / 9], [0, 1, -2/3], [0, 4/3, -8/9], [0, -1, 1]])


class RK45(RungeKutta):
    """Dormand–Prince 5(4) (Dormand & Prince, J. Comput. Appl. Math. 6(1), 19–26, 1980):
    fifth-order steps, fourth-order error control, quartic dense output with Shampine's
    optimal c₆ (Shampine, Math. Comp. 46(173), 135–150, 1986)."""

    order = 5
    error_estimator_order = 4
    n_stages = 6
    C = np.array([0, 1/5, 3/10, 4/5, 8/9, 1])
    A = np.array([
        [0, 0, 0, 0, 0],
        [1/5, 0, 0, 0, 0],
        [3/40, 9/40, 0, 0, 0],
        [44/45, -56/15, 32/9, 0, 0],
        [19372/6561, -25360/2187, 64448/6561, -212/729, 0],
        [9017/3168, -355/33, 46732/5247, 49/176, -5103/18656],
    ])
    B = np.array([35/384, 0, 500/1113, 125/192, -2187/6784, 11/84])
    E = np.array([-71/57600, 0, 71/16695, -71/1920, 17253/339200, -22/525, 1/40])
    P = np.array([
        [1, -8048581381/2820520608, 8663915743/2820520608, -12715105075/11282082432],
        [0, 0, 0, 0],
        [0, 131558114200/32700410799, -68118460800/10900136933, 87487479700/32700410799],
        [0, -1754552775/470086768, 14199869525/1410260304, -10690763975/1880347072],
        [0, 127303824393/49829197408, -318862633887/49829197408, 701980252875 / 199316789632],
        [0, -282668133/205662961, 2019193451/616988883, -1453857185/822651844],
        [0, 40617522/29380423, -110615467/29380423, 69997945/29380423],
    ])
