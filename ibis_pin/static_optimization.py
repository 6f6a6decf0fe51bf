"""Static optimisation: joint torques → muscle activations, one QP per wing and time sample.

For one wing with m muscles and n joints, at each sample (SPEC §8):

    min_{a, r}  Σ_i a_i² + w_r Σ_j (r_j / r_ref)²
    s.t.        Σ_i R_ji F_i(a_i) + r_j = τ_j,     a_min ≤ a_i ≤ 1,

with the rigid-tendon Hill force F_i(a) = a·F_act,i + F_pas,i, linear in a:
F_act = F_iso f_l f_v cos α and F_pas = F_iso (f_PE − f_BE) cos α at the fibre state implied
by the motion (as OpenSim's static optimisation). Reserve torques r take what the muscles
cannot produce, at a high price.

Several paths solve the same problem: :class:`WingQP` keeps one persistent OSQP instance per
wing and warm-starts it along the cycle (default); :class:`ibis_pin.box_qp.ActiveSetWingQP`
solves it exactly by a warm-started active set, frame after frame (used by CMC);
:func:`ibis_pin.box_qp.solve_box_qp_batch` runs that active set on all frames at once
(``solve_sequence(..., solver="active-set-batch")``, the fastest offline path);
:func:`solve_frame_qpsolvers` calls ``qpsolvers.solve_qp`` with any installed backend by
name, frame by frame.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np
import osqp
import qpsolvers
import scipy.sparse as sp

from ibis_pin.exceptions import ParameterError

#: OSQP settings: tight tolerances, polishing for exact active sets, quiet.
OSQP_SETTINGS = dict(
    eps_abs=1e-10,
    eps_rel=1e-10,
    max_iter=20000,
    polishing=True,
    verbose=False,
    warm_starting=True,
    adaptive_rho=True,
)


@dataclass(frozen=True)
class QPWeights:
    """Cost weights: reserve weight w_r [-] and reference reserve torque r_ref [N m]."""

    reserve_weight: float
    reserve_reference_N_m: float

    def reserve_diagonal(self, n: int) -> np.ndarray:
        """Hessian diagonal of the reserve terms, w_r / r_ref² [1/(N m)²]."""
        return np.full(n, self.reserve_weight / self.reserve_reference_N_m**2)


def _check_values(moment_arms, f_active, f_passive, tau) -> None:
    for name, arr in (("moment_arms", moment_arms), ("f_active", f_active), ("f_passive", f_passive), ("tau", tau)):
        if not np.all(np.isfinite(arr)):
            raise ParameterError(name, "contains NaN or infinite values")
    if np.any(f_active < 0.0):
        raise ParameterError("f_active", "active force capacity must be >= 0")


def _check_shapes(shapes: dict, f_active, f_passive, tau) -> None:
    for name, arr in (("f_active", f_active), ("f_passive", f_passive), ("tau", tau)):
        if arr.shape != shapes[name]:
            raise ParameterError(name, f"must have shape {shapes[name]}, got {arr.shape}")


def check_frame(moment_arms: np.ndarray, f_active: np.ndarray, f_passive: np.ndarray, tau: np.ndarray) -> None:
    """Raise :class:`ParameterError` unless the frame's arrays have matching shapes and are finite."""
    if np.ndim(moment_arms) != 2:
        raise ParameterError("moment_arms", f"must have shape (n, m), got {np.shape(moment_arms)}")
    n, m = moment_arms.shape
    _check_shapes({"f_active": (m,), "f_passive": (m,), "tau": (n,)}, f_active, f_passive, tau)
    _check_values(moment_arms, f_active, f_passive, tau)


def check_frames(moment_arms: np.ndarray, f_active: np.ndarray, f_passive: np.ndarray, tau: np.ndarray) -> None:
    """:func:`check_frame` for k frames at once: R (k × n × m), forces (k × m), τ (k × n)."""
    if moment_arms.ndim != 3:
        raise ParameterError("moment_arms", f"must have shape (k, n, m), got {moment_arms.shape}")
    k, n, m = moment_arms.shape
    _check_shapes({"f_active": (k, m), "f_passive": (k, m), "tau": (k, n)}, f_active, f_passive, tau)
    _check_values(moment_arms, f_active, f_passive, tau)


class WingQP:
    """Persistent, warm-started OSQP instance for one wing (n joints, m muscles).

    Variables x = (a, r). Constraint rows: n torque equalities, then m activation bounds.
    The sparsity pattern is fixed (dense R block), so each frame only updates values.
    """

    def __init__(self, n_joints: int, n_muscles: int, weights: QPWeights, a_min: float):
        if not 0.0 <= a_min < 1.0:
            raise ParameterError("a_min", f"must lie in [0, 1), got {a_min}")
        self.n, self.m = n_joints, n_muscles
        self.weights = weights
        self.a_min = a_min
        n, m = self.n, self.m
        # reserves scaled to ρ = r √w_r / r_ref, so the Hessian is 2 I (well conditioned for ADMM)
        self._reserve_scale = weights.reserve_reference_N_m / np.sqrt(weights.reserve_weight)
        self._P = sp.diags(np.full(m + n, 2.0)).tocsc()
        # A = [[B, s I_n], [I_m, 0]] with B = R diag(F_act) dense (n × m): CSC column by column
        ones = np.ones((n, m))
        A0 = sp.bmat(
            [[sp.csc_matrix(ones), self._reserve_scale * sp.eye(n)], [sp.eye(m), None]], format="csc"
        )
        A0.sort_indices()
        self._A_pattern = A0
        # positions of the B block inside A.data: rows 0..n-1 come first in each of the first
        # m columns (sorted indices), column-major
        self._b_slots = np.array([A0.indptr[c] + k for c in range(m) for k in range(n)], dtype=int)
        self._A_data = A0.data.copy()
        self._lower = np.concatenate([np.zeros(n), np.full(m, a_min)])
        self._upper = np.concatenate([np.zeros(n), np.ones(m)])
        self._solver: osqp.OSQP | None = None
        self._x: np.ndarray | None = None
        self._y: np.ndarray | None = None

    def _setup(self) -> None:
        A = self._A_pattern.copy()
        A.data = self._A_data.copy()
        solver = osqp.OSQP()
        solver.setup(P=self._P, q=np.zeros(self.m + self.n), A=A, l=self._lower, u=self._upper, **OSQP_SETTINGS)
        self._solver = solver

    def solve(
        self, moment_arms: np.ndarray, f_active: np.ndarray, f_passive: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, str]:
        """Solve one frame.

        :param moment_arms: R of this wing (n × m) [m].
        :param f_active: active force capacity F_act = F_iso f_l f_v cos α (m,) [N].
        :param f_passive: passive force F_pas (m,) [N].
        :param tau: joint torques to produce (n,) [N m].
        :returns: activations a (m,), reserves r (n,) [N m], solver status string.
        """
        check_frame(moment_arms, f_active, f_passive, tau)
        target = tau - moment_arms @ f_passive
        self._A_data[self._b_slots] = (moment_arms * f_active[None, :]).T.ravel()
        self._lower[: self.n] = target
        self._upper[: self.n] = target
        if self._solver is None:
            self._setup()
        else:
            self._solver.update(Ax=self._A_data, l=self._lower, u=self._upper)
            if self._x is not None:
                self._solver.warm_start(x=self._x, y=self._y)
        res = self._solver.solve(raise_error=False)
        status = str(res.info.status)
        x = res.x
        if x is None or not np.all(np.isfinite(x)):
            return _fallback(moment_arms, f_active, f_passive, tau, self.a_min, self.weights) + ("fallback",)
        self._x, self._y = x.copy(), res.y.copy()
        a = np.clip(x[: self.m], self.a_min, 1.0)
        r = target - (moment_arms * f_active[None, :]) @ a  # exact equality after clipping
        return a, r, status


def _fallback(moment_arms, f_active, f_passive, tau, a_min, weights) -> tuple[np.ndarray, np.ndarray]:
    """Muscles at a_min, every torque to the reserves (used only if the solver fails)."""
    a = np.full(moment_arms.shape[1], a_min)
    r = tau - moment_arms @ (f_passive + a * f_active)
    return a, r


def solve_frame_qpsolvers(
    moment_arms: np.ndarray,
    f_active: np.ndarray,
    f_passive: np.ndarray,
    tau: np.ndarray,
    weights: QPWeights,
    a_min: float,
    solver: str = "osqp",
) -> tuple[np.ndarray, np.ndarray, str]:
    """The same QP as :class:`WingQP`, solved from scratch with ``qpsolvers.solve_qp``.

    :param solver: any backend in ``qpsolvers.available_solvers``.
    """
    if solver not in qpsolvers.available_solvers:
        raise ParameterError("solver", f"{solver!r} is not installed; available: {qpsolvers.available_solvers}")
    check_frame(moment_arms, f_active, f_passive, tau)
    n, m = moment_arms.shape
    scale = weights.reserve_reference_N_m / np.sqrt(weights.reserve_weight)  # r = scale · ρ, as WingQP
    P = sp.diags(np.full(m + n, 2.0)).tocsc()
    A = sp.hstack([sp.csc_matrix(moment_arms * f_active[None, :]), scale * sp.eye(n)]).tocsc()
    b = tau - moment_arms @ f_passive
    lb = np.concatenate([np.full(m, a_min), np.full(n, -np.inf)])
    ub = np.concatenate([np.ones(m), np.full(n, np.inf)])
    kwargs = dict(eps_abs=1e-10, eps_rel=1e-10, polishing=True, max_iter=100000) if solver == "osqp" else {}
    with warnings.catch_warnings():  # qpsolvers calls OSQP.solve() without raise_error
        warnings.filterwarnings("ignore", "The default value of raise_error", PendingDeprecationWarning)
        x = qpsolvers.solve_qp(P, np.zeros(m + n), A=A, b=b, lb=lb, ub=ub, solver=solver, **kwargs)
    if x is None or not np.all(np.isfinite(x)):
        return _fallback(moment_arms, f_active, f_passive, tau, a_min, weights) + ("fallback",)
    a = np.clip(x[:m], a_min, 1.0)
    r = b - (moment_arms * f_active[None, :]) @ a
    return a, r, "solved"


def torque_capacity(
    moment_arms: np.ndarray, f_active: np.ndarray, f_passive: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Largest positive and negative torque each joint could get from the muscles alone,
    every muscle free to choose a ∈ [0, 1] for that joint only (coupling ignored) [N m].

    :param moment_arms: (k × n × m) [m]; ``f_active``, ``f_passive`` (k × m) [N].
    :returns: ``(tau_max, tau_min)``, each (k × n). A torque outside this band can only
        come from the reserves, whatever their weight.
    """
    passive = np.einsum("knm,km->kn", moment_arms, f_passive)
    push = np.einsum("knm,km->kn", np.maximum(moment_arms, 0.0), f_active)
    pull = np.einsum("knm,km->kn", np.minimum(moment_arms, 0.0), f_active)
    return passive + push, passive + pull


@dataclass
class StaticOptimizationResult:
    """Static optimisation over a sequence of frames for one or both wings.

    Arrays are per frame (k frames): ``activations`` (k × m), ``forces`` (k × m) [N],
    ``reserves`` (k × n) [N m], ``tau`` (k × n) [N m] the torques to produce,
    ``moment_arms`` (k × n × m) [m], ``status`` (k × wings) solver status strings,
    ``solve_time_s`` (k × wings) wall time per QP [s]. ``joints`` and ``muscles`` name the
    columns; ``a_min`` is the activation floor.
    """

    joints: list[str]
    muscles: list[str]
    activations: np.ndarray
    forces: np.ndarray
    reserves: np.ndarray
    tau: np.ndarray
    moment_arms: np.ndarray
    status: np.ndarray
    solve_time_s: np.ndarray
    a_min: float
    solver: str = "osqp"
    warnings: list[str] = field(default_factory=list)
    _wing_columns: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list, repr=False)

    def torque_residual(self) -> np.ndarray:
        """|R F + r − τ| per frame and joint (k × n) [N m]: 0 up to round-off."""
        produced = np.einsum("knm,km->kn", self.moment_arms, self.forces) + self.reserves
        return np.abs(produced - self.tau)

    def reserve_ratio(self) -> dict[str, float]:
        """Per joint: peak |reserve| / peak |τ| over the frames [-] (0 where τ ≡ 0)."""
        peak_tau = np.abs(self.tau).max(axis=0)
        peak_r = np.abs(self.reserves).max(axis=0)
        ratio = np.divide(peak_r, peak_tau, out=np.zeros_like(peak_r), where=peak_tau > 0)
        return dict(zip(self.joints, ratio.tolist(), strict=True))

    def reserve_share(self) -> dict[str, float]:
        """Per joint: RMS reserve / RMS τ over the frames [-]."""
        rms_tau = np.sqrt(np.mean(self.tau**2, axis=0))
        rms_r = np.sqrt(np.mean(self.reserves**2, axis=0))
        share = np.divide(rms_r, rms_tau, out=np.zeros_like(rms_r), where=rms_tau > 0)
        return dict(zip(self.joints, share.tolist(), strict=True))

    def flagged_joints(self, ratio: float) -> list[str]:
        """Joints whose reserve ratio exceeds ``ratio`` (SPEC §8: 0.05)."""
        return [j for j, x in self.reserve_ratio().items() if x > ratio]

    def bound_hits(self, tol: float = 1e-6) -> dict[str, dict[str, int]]:
        """Per muscle: number of frames at the lower (a_min) and upper (1) activation bound."""
        lower = (self.activations <= self.a_min + tol).sum(axis=0)
        upper = (self.activations >= 1.0 - tol).sum(axis=0)
        return {
            name: {"lower": int(lo), "upper": int(up)}
            for name, lo, up in zip(self.muscles, lower, upper, strict=True)
        }

    def infeasible_fraction(self, f_active: np.ndarray, f_passive: np.ndarray) -> dict[str, float]:
        """Per joint: fraction of frames whose τ lies outside :func:`torque_capacity` [-]."""
        hi, lo = [], []
        for rows, cols in self._wing_columns:
            h, l = torque_capacity(self.moment_arms[:, rows][:, :, cols], f_active[:, cols], f_passive[:, cols])
            hi.append((rows, h))
            lo.append((rows, l))
        outside = np.zeros(self.tau.shape, dtype=bool)
        for (rows, h), (_, l) in zip(hi, lo, strict=True):
            outside[:, rows] = (self.tau[:, rows] > h + 1e-12) | (self.tau[:, rows] < l - 1e-12)
        return dict(zip(self.joints, outside.mean(axis=0).tolist(), strict=True))

    def failures(self) -> int:
        """Number of QPs that did not end solved."""
        ok = np.array([str(s).startswith("solved") for s in self.status.ravel()])
        return int((~ok).sum())

    def mean_solve_us(self) -> float:
        """Mean wall time of one wing QP [µs]."""
        return float(self.solve_time_s.mean() * 1e6)


def solve_sequence(
    moment_arms: np.ndarray,
    f_active: np.ndarray,
    f_passive: np.ndarray,
    tau: np.ndarray,
    weights: QPWeights,
    a_min: float,
    joints: list[str],
    muscles: list[str],
    wing_columns: list[tuple[np.ndarray, np.ndarray]],
    solver: str = "osqp-persistent",
) -> StaticOptimizationResult:
    """Solve the per-wing QPs over k frames.

    :param moment_arms: (k × n × m) [m]; ``f_active``, ``f_passive`` (k × m) [N];
        ``tau`` (k × n) [N m].
    :param wing_columns: per wing, (joint rows, muscle columns) into n and m.
    :param solver: ``"osqp-persistent"`` (default: one warm-started OSQP per wing),
        ``"active-set"`` (exact warm-started active set, :mod:`ibis_pin.box_qp`, frame after
        frame), ``"active-set-batch"`` (the same exact active set on all k frames at once,
        :func:`ibis_pin.box_qp.solve_box_qp_batch`: for offline analysis, where every frame
        is known up front; ``solve_time_s`` is then the batch time shared equally by its
        frames), or the name of any ``qpsolvers`` backend, solved from scratch each frame.
    """
    k, n, m = moment_arms.shape
    acts = np.empty((k, m))
    res = np.zeros((k, n))
    status = np.empty((k, len(wing_columns)), dtype=object)
    times = np.empty((k, len(wing_columns)))
    persistent = {"osqp-persistent": WingQP}
    if solver in ("active-set", "active-set-batch"):
        from ibis_pin.box_qp import ActiveSetWingQP, solve_box_qp_batch

        persistent["active-set"] = ActiveSetWingQP
    elif solver not in persistent and solver not in qpsolvers.available_solvers:
        raise ParameterError(
            "solver",
            f"{solver!r} is neither 'osqp-persistent', 'active-set', 'active-set-batch' nor an installed "
            f"qpsolvers backend {qpsolvers.available_solvers}",
        )
    if solver == "active-set-batch":
        for w, (rows, cols) in enumerate(wing_columns):
            t0 = time.perf_counter()
            a, r, st, _ = solve_box_qp_batch(
                moment_arms[:, rows][:, :, cols], f_active[:, cols], f_passive[:, cols], tau[:, rows], weights, a_min
            )
            times[:, w] = (time.perf_counter() - t0) / k  # the batch's wall time shared by its frames
            acts[:, cols], res[:, rows], status[:, w] = a, r, st
    else:
        wings = []
        if solver in persistent:
            wings = [persistent[solver](len(rows), len(cols), weights, a_min) for rows, cols in wing_columns]
        for f in range(k):
            for w, (rows, cols) in enumerate(wing_columns):
                R = moment_arms[f][np.ix_(rows, cols)]
                t0 = time.perf_counter()
                if wings:
                    a, r, st = wings[w].solve(R, f_active[f, cols], f_passive[f, cols], tau[f, rows])
                else:
                    a, r, st = solve_frame_qpsolvers(
                        R, f_active[f, cols], f_passive[f, cols], tau[f, rows], weights, a_min, solver
                    )
                times[f, w] = time.perf_counter() - t0
                acts[f, cols], res[f, rows], status[f, w] = a, r, st
    forces = acts * f_active + f_passive
    out = StaticOptimizationResult(
        joints=list(joints),
        muscles=list(muscles),
        activations=acts,
        forces=forces,
        reserves=res,
        tau=np.array(tau, dtype=float),
        moment_arms=np.array(moment_arms, dtype=float),
        status=status,
        solve_time_s=times,
        a_min=a_min,
        solver=solver,
        _wing_columns=[(np.asarray(r), np.asarray(c)) for r, c in wing_columns],
    )
    if out.failures():
        out.warnings.append(f"{out.failures()} QP(s) did not solve; muscles set to a_min, torque to reserves")
    return out
