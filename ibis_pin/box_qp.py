"""Exact, warm-started active-set solver of the per-wing static-optimisation QP.

Eliminating the reserves r = t − B a (t = τ − R F_pas, B = R diag(F_act)) turns the QP of
:mod:`ibis_pin.static_optimization` into a box-constrained least-squares problem in the
activations alone:

    min_a  aᵀ a + (t − B a)ᵀ W (t − B a)   s.t.  a_min ≤ a ≤ 1,    W = (w_r / r_ref²) I,

i.e. ½ aᵀ H a + gᵀ a with H = 2 (I + Bᵀ W B) (positive definite) and g = −2 Bᵀ W t.
A primal–dual active-set iteration (Kunisch & Rendl 2003, block pivoting) starting from the
previous frame's active set usually stops after the first KKT check, because the set of
saturated muscles changes rarely along a smooth wingbeat. The KKT conditions are checked
exactly (stationarity on free variables by construction, bounds, multiplier signs), so the
answer is the exact optimum, not one to a tolerance. If pivoting cycles (never seen), the
solver falls back to an OSQP solve of the same problem.
"""

from __future__ import annotations

import numpy as np

from ibis_pin.static_optimization import QPWeights, WingQP, check_frame

#: KKT tolerance on bound violations and multiplier signs (relative to the gradient scale).
KKT_TOL = 1e-12


class ActiveSetWingQP:
    """Warm-started active-set solver for one wing (same interface as :class:`WingQP`)."""

    def __init__(self, n_joints: int, n_muscles: int, weights: QPWeights, a_min: float, max_pivots: int = 50):
        self.n, self.m = n_joints, n_muscles
        self.weights = weights
        self.a_min = a_min
        self.max_pivots = max_pivots
        self._w = weights.reserve_weight / weights.reserve_reference_N_m**2
        self._at_lower = np.zeros(n_muscles, dtype=bool)
        self._at_upper = np.zeros(n_muscles, dtype=bool)
        self._fallback: WingQP | None = None
        self.last_pivots = 0

    def solve(
        self, moment_arms: np.ndarray, f_active: np.ndarray, f_passive: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, str]:
        """Solve one frame; arguments and returns as :meth:`WingQP.solve`."""
        check_frame(moment_arms, f_active, f_passive, tau)
        B = moment_arms * f_active
        t = tau - moment_arms @ f_passive
        H = self._w * (B.T @ B)
        H[np.diag_indices_from(H)] += 1.0
        g = -self._w * (B.T @ t)
        lo, hi = self.a_min, 1.0
        at_lo, at_hi = self._at_lower.copy(), self._at_upper.copy()
        for pivots in range(self.max_pivots):
            fixed = at_lo | at_hi
            a = np.where(at_hi, hi, lo)
            free = ~fixed
            if free.any():
                rhs = -g[free] - H[np.ix_(free, fixed)] @ a[fixed] if fixed.any() else -g[free]
                a[free] = np.linalg.solve(H[np.ix_(free, free)], rhs)
            grad = H @ a + g  # multipliers of the active bounds (up to sign)
            scale = KKT_TOL * (1.0 + np.abs(g).max())
            go_lo = free & (a < lo - KKT_TOL)
            go_hi = free & (a > hi + KKT_TOL)
            leave_lo = at_lo & (grad < -scale)
            leave_hi = at_hi & (grad > scale)
            if not (go_lo.any() or go_hi.any() or leave_lo.any() or leave_hi.any()):
                self._at_lower, self._at_upper = at_lo, at_hi
                self.last_pivots = pivots
                a = np.clip(a, lo, hi)
                return a, t - B @ a, "solved"
            at_lo = (at_lo & ~leave_lo) | go_lo
            at_hi = (at_hi & ~leave_hi) | go_hi
        if self._fallback is None:
            self._fallback = WingQP(self.n, self.m, self.weights, self.a_min)
        a, r, status = self._fallback.solve(moment_arms, f_active, f_passive, tau)
        self._at_lower = a <= lo + 1e-9
        self._at_upper = a >= hi - 1e-9
        return a, r, f"{status} (osqp fallback)"
