"""Muscle paths: lengths, length rates and moment arms of straight-line muscles (SPEC §5).

Each muscle runs straight from its origin point p_o to its insertion point p_i, both fixed
in a segment (thesis §2.2.1). With u = (p_o − p_i)/l:

    l = ‖p_o − p_i‖,   ∂l/∂q = uᵀ (J_o − J_i),   l̇ = (∂l/∂q) v,

J the translational point Jacobians in ``LOCAL_WORLD_ALIGNED``. The moment-arm matrix is
``R = −(∂l/∂q)ᵀ`` (nv × m), so the generalised forces of muscle tensions F ≥ 0 are
τ = R F (virtual work: τᵀ δq = −Fᵀ δl). Everything is vectorised over muscles: one
Pinocchio kinematics pass, then numpy over the handful of segments and all muscles.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ibis_pin.exceptions import ParameterError

if TYPE_CHECKING:  # pragma: no cover
    from ibis_pin.model import Bird


@dataclass(frozen=True)
class MuscleGeometry:
    """Muscle path state at one configuration.

    ``lengths`` l [m] (m,), ``velocities`` l̇ [m/s] (m,) (zeros when no v was given),
    ``moment_arms`` R = −(∂l/∂q)ᵀ [m or m/rad·rad = m] (nv × m), ``directions`` u unit
    vectors insertion→origin in the world frame (m × 3), ``origins_world`` and
    ``insertions_world`` attachment points [m] (m × 3).
    """

    lengths: np.ndarray
    velocities: np.ndarray
    moment_arms: np.ndarray
    directions: np.ndarray
    origins_world: np.ndarray
    insertions_world: np.ndarray

    def generalized_forces(self, tensions: np.ndarray) -> np.ndarray:
        """τ = R F [N m or N] of muscle tensions F [N] (m,)."""
        return self.moment_arms @ np.asarray(tensions, dtype=float)


@dataclass(frozen=True)
class AttachmentTable:
    """Attachment points of all muscles in their parent joints' frames (from the model).

    ``joints`` unique parent joint ids (k,); ``origin_slot``/``insertion_slot`` index into
    ``joints`` per muscle (m,); ``origin_local``/``insertion_local`` points [m] (m × 3).
    """

    joints: np.ndarray
    origin_slot: np.ndarray
    insertion_slot: np.ndarray
    origin_local: np.ndarray
    insertion_local: np.ndarray

    @classmethod
    def from_frames(cls, model: pin.Model, origin_frames: list[int], insertion_frames: list[int]) -> AttachmentTable:
        """Read the attachment frames' parent joints and local placements from ``model``."""
        o_joint = np.array([model.frames[f].parentJoint for f in origin_frames])
        i_joint = np.array([model.frames[f].parentJoint for f in insertion_frames])
        joints, inverse = np.unique(np.concatenate([o_joint, i_joint]), return_inverse=True)
        m = len(origin_frames)
        return cls(
            joints=joints,
            origin_slot=inverse[:m],
            insertion_slot=inverse[m:],
            origin_local=np.array([model.frames[f].placement.translation for f in origin_frames]),
            insertion_local=np.array([model.frames[f].placement.translation for f in insertion_frames]),
        )


def _skew_apply(r: np.ndarray, j_ang: np.ndarray) -> np.ndarray:
    """[r]× J_ang for stacks: r (m × 3), J_ang (m × 3 × nv) → (m × 3 × nv)."""
    out = np.empty_like(j_ang)
    out[:, 0] = r[:, 1, None] * j_ang[:, 2] - r[:, 2, None] * j_ang[:, 1]
    out[:, 1] = r[:, 2, None] * j_ang[:, 0] - r[:, 0, None] * j_ang[:, 2]
    out[:, 2] = r[:, 0, None] * j_ang[:, 1] - r[:, 1, None] * j_ang[:, 0]
    return out


def attachment_geometry(
    model: pin.Model,
    data: pin.Data,
    table: AttachmentTable,
    q: np.ndarray,
    v: np.ndarray | None = None,
) -> MuscleGeometry:
    """Straight-line muscle geometry at (q, v) for the attachments in ``table``.

    :param q: configuration (nq,) [m, rad].
    :param v: generalised velocity (nv,) [m/s, rad/s]; ``None`` gives zero length rates.
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
        raise ParameterError("q", f"must be a finite vector of length nq = {model.nq}, got shape {q.shape}")
    if v is not None:
        v = np.asarray(v, dtype=float)
        if v.shape != (model.nv,) or not np.all(np.isfinite(v)):
            raise ParameterError("v", f"must be a finite vector of length nv = {model.nv}, got shape {v.shape}")
    pin.computeJointJacobians(model, data, q)  # also runs forward kinematics
    rot = np.array([data.oMi[int(j)].rotation for j in table.joints])  # (k, 3, 3)
    pos = np.array([data.oMi[int(j)].translation for j in table.joints])  # (k, 3)
    jac = np.array(
        [pin.getJointJacobian(model, data, int(j), pin.LOCAL_WORLD_ALIGNED) for j in table.joints]
    )  # (k, 6, nv): linear velocity of the joint origin, angular velocity, world axes

    r_o = np.einsum("mij,mj->mi", rot[table.origin_slot], table.origin_local)  # origin − joint origin
    r_i = np.einsum("mij,mj->mi", rot[table.insertion_slot], table.insertion_local)
    p_o = pos[table.origin_slot] + r_o
    p_i = pos[table.insertion_slot] + r_i
    j_o = jac[table.origin_slot, :3] - _skew_apply(r_o, jac[table.origin_slot, 3:])
    j_i = jac[table.insertion_slot, :3] - _skew_apply(r_i, jac[table.insertion_slot, 3:])

    d = p_o - p_i
    lengths = np.linalg.norm(d, axis=1)
    if np.any(lengths <= 0.0):
        bad = int(np.argmin(lengths))
        raise ParameterError("q", f"muscle {bad} has zero length: origin and insertion coincide")
    u = d / lengths[:, None]
    dl_dq = np.einsum("mi,min->mn", u, j_o - j_i)  # (m, nv), SPEC §5
    velocities = dl_dq @ v if v is not None else np.zeros_like(lengths)
    return MuscleGeometry(
        lengths=lengths,
        velocities=velocities,
        moment_arms=-dl_dq.T,
        directions=u,
        origins_world=p_o,
        insertions_world=p_i,
    )


def muscle_geometry(bird: Bird, q: np.ndarray, v: np.ndarray | None = None) -> MuscleGeometry:
    """Lengths [m], length rates [m/s] and moment arms (nv × m) of all of ``bird``'s muscles.

    Muscle order is ``bird.muscles.names``. Uses ``bird.data`` as scratch space.
    """
    return attachment_geometry(bird.model, bird.data, bird.muscles.attachments, q, v)
