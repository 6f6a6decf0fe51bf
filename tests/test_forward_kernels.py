"""The per-step kernels of the forward simulation (issue 7 §5 speed work) against the muscle
and dynamics functions they fuse: same numbers, to round-off."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ibis_pin.forward import FIBRE_JACOBIAN_STEP, ForwardDynamics, ForwardSetup
from ibis_pin.muscle.curves import (
    buffer_elastic,
    force_length,
    force_velocity,
    parallel_elastic_static,
    static_muscle_force,
    time_scale,
)
from ibis_pin.muscle.mtu import contraction_norm, pennation_cosine


def test_muscle_kernel_matches_muscle_functions(bird):
    # Compliant fibres: thesis Eq. 4.19 via contraction_norm; steady-state muscles: LUT l̃*,
    # pennation Eq. 4.8 and the static force Eq. 4.22; capacity of muscle_capacity's docstring.
    # The kernel does the same operations on precomputed constants: equal to 1e-12 relative.
    dyn = ForwardDynamics(bird, ForwardSetup(aerodynamics=False))
    mm, mtu = dyn.mm, dyn.mtu
    rng = np.random.default_rng(3)
    c, s_ = dyn.idx_c, dyn.idx_s
    for _ in range(20):
        l_mtu = mtu.reference_mtu_length() * rng.uniform(0.9, 1.1, dyn.m)
        a = rng.uniform(0.0, 1.0, dyn.m)
        lce_c = rng.uniform(0.6, 1.4, dyn.m_c)
        force, lce_norm, rate, parts = dyn._muscle_forces(l_mtu, np.zeros(dyn.m), a, lce_c)

        st = contraction_norm(l_mtu[c] / mtu.l_opt[c], lce_c, a[c], mtu.l_slack_norm[c], mtu.alpha0[c], mm)
        shifted = contraction_norm(
            l_mtu[c] / mtu.l_opt[c], lce_c + FIBRE_JACOBIAN_STEP, a[c], mtu.l_slack_norm[c], mtu.alpha0[c], mm
        )
        rate_ref = -st.u / time_scale(mm)
        np.testing.assert_allclose(rate, rate_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(force[c], mtu.f_iso[c] * st.f_se, rtol=1e-12, atol=1e-12)
        jac_ref = (-shifted.u / time_scale(mm) - rate_ref) / FIBRE_JACOBIAN_STEP
        np.testing.assert_allclose(parts["fibre_jacobian"], jac_ref, rtol=1e-9, atol=1e-6)

        ln = dyn.lut.fibre_length_norm(l_mtu[s_], a[s_])
        cos_alpha = pennation_cosine(ln, mtu.alpha0[s_], mm)
        force_ref = np.maximum(mtu.f_iso[s_] * static_muscle_force(ln, a[s_], mm) * cos_alpha, 0.0)
        np.testing.assert_allclose(lce_norm[s_], ln, rtol=1e-14)
        np.testing.assert_allclose(force[s_], force_ref, rtol=1e-12, atol=1e-12)

        ev = dyn.evaluate(0.0, dyn.initial_state(bird.q_ref.copy(), np.zeros(bird.nv), 0.3))
        ev.parts, ev.capacity, ev.fibre_length_norm = parts, None, lce_norm
        f_act, f_pas = dyn.muscle_capacity(ev)
        f_v = force_velocity(st.u, mm)
        np.testing.assert_allclose(f_act[c], np.maximum(mtu.f_iso[c] * force_length(lce_c, mm) * f_v * st.cos_alpha, 0))
        np.testing.assert_allclose(f_pas[c], mtu.f_iso[c] * (st.f_pe - st.f_be) * st.cos_alpha, rtol=1e-12, atol=1e-12)
        f_pas_ref = mtu.f_iso[s_] * (parallel_elastic_static(ln, mm) - buffer_elastic(ln, mm)) * cos_alpha
        np.testing.assert_allclose(f_act[s_], mtu.f_iso[s_] * force_length(ln, mm) * cos_alpha, rtol=1e-12)
        np.testing.assert_allclose(f_pas[s_], f_pas_ref, rtol=1e-12, atol=1e-12)


def test_cmc_required_torques_match_rnea(bird, trimmed_15):
    # CMC's torques use RNEA's affinity in q̈, b + M q̈ with b and M of the evaluation, in place
    # of two RNEA calls: against pin.rnea with the aerodynamic fext and the free-DOF partition.
    from ibis_pin.control import ComputedMuscleControl
    from ibis_pin.simulate_job import initial_configuration

    tr, _ = trimmed_15
    dyn = ForwardDynamics(bird, ForwardSetup(free_dofs=tr.setup.free_dofs))
    ctrl = ComputedMuscleControl(dyn, tr.gait)
    q0, v0 = initial_configuration(bird, tr)
    state = dyn.state(dyn.evaluate(0.0, dyn.initial_state(q0, v0, 0.2)))
    ev = state.evaluation
    acc = np.random.default_rng(5).normal(0.0, 300.0, (14, 2))  # rad/s²
    tau = ctrl.required_torques(state, acc)
    f = ctrl.idx_free
    for k in range(2):
        a = np.zeros(bird.nv)
        a[dyn.idx_wing] = acc[:, k]
        ref = np.array(pin.rnea(dyn.model, dyn.model.createData(), ev.q, ev.v, a, ev.loads.fext))
        cols = ev.mass_matrix[:, f]
        ref += cols @ np.linalg.solve(cols[f], -ref[f])
        np.testing.assert_allclose(tau[:, k], ref[dyn.idx_wing], rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(ctrl.required_torques(state, acc[:, k]), tau[:, k], rtol=1e-13, atol=1e-13)
