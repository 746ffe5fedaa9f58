"""The spherical-joint twin of any chain whose first three revolute joints form a shoulder.

A Pinocchio model whose root joints j1 -> j2 -> j3 are revolute, with axes through one point c and
massless links between them (the paper's YXY Euler chain, or a robot's or a human model's
shoulder), moves its distal body exactly as one spherical joint at c would. :func:`spherical_twin`
builds that twin: a spherical joint at c whose frame has the orientation of j3's frame at the
neutral configuration, carrying j3's body and, unchanged, every joint distal to it (an elbow, a
wrist). Then, with J(q) the angular part of j3's LOCAL Jacobian in the shoulder columns:

* the twin's velocity is w = J qdot and its acceleration J qddot + Jdot qdot (j3's LOCAL angular
  velocity and acceleration), the distal joints' coordinates are copied;
* RNEA gives on the twin the moment M about c in j3's frame, and on the chain the generalized
  forces Q = J^T M (the paper's P = J^T, Eq. 6); the distal joints' torques are equal;
* an external force on j3's body or on a distal body acts the same on both.

Nothing here knows the shoulder's axes: the tests check it on the arm of example-robot-data's
human model as well as on ours.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from shoulder_pin.errors import ModelFileError

_MASSLESS_KG = 1e-12


@dataclasses.dataclass(frozen=True, eq=False)
class SphericalTwin:
    """A chain with a three-revolute shoulder and its spherical twin.

    Attributes:
        chain: the source model (not modified).
        model: the twin: joint 1 spherical, then the chain's distal joints.
        shoulder: the chain's shoulder joint ids (j1, j2, j3).
        joint_map: chain joint id -> twin joint id, for j3 (-> 1) and every distal joint.
        centre_m: the shoulder centre c in the world frame, shape (3,) [m].
        j3_offset_m: origin of j3's frame in the twin's spherical frame, shape (3,) [m].
    """

    chain: pin.Model
    model: pin.Model
    shoulder: tuple[int, int, int]
    joint_map: dict[int, int]
    centre_m: np.ndarray
    j3_offset_m: np.ndarray

    def shoulder_jacobian(self, q: np.ndarray) -> np.ndarray:
        """J(q): the chain's shoulder rates -> j3's LOCAL angular velocity, shape (3, 3)."""
        data = self.chain.createData()
        pin.computeJointJacobians(self.chain, data, q)
        J = pin.getJointJacobian(self.chain, data, self.shoulder[2], pin.ReferenceFrame.LOCAL)
        return J[3:, [self.chain.joints[j].idx_v for j in self.shoulder]]

    def twin_state(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The twin's (q, v, a) for the chain's (q, v, a) (one configuration).

        The spherical joint's quaternion is the rotation of j3's frame from the neutral
        configuration; its velocity and acceleration are j3's LOCAL angular ones.
        """
        chain, twin = self.chain, self.model
        data = chain.createData()
        pin.forwardKinematics(chain, data, pin.neutral(chain))
        R0 = data.oMi[self.shoulder[2]].rotation.copy()
        pin.forwardKinematics(chain, data, q, v, a)
        j3 = self.shoulder[2]
        qt, vt, at = pin.neutral(twin), np.zeros(twin.nv), np.zeros(twin.nv)
        quat = pin.Quaternion(R0.T @ data.oMi[j3].rotation)
        qt[:4] = quat.coeffs()
        vt[:3] = data.v[j3].angular
        at[:3] = data.a[j3].angular
        for src, dst in self.joint_map.items():
            if src == j3:
                continue
            js, jd = chain.joints[src], twin.joints[dst]
            qt[jd.idx_q : jd.idx_q + jd.nq] = q[js.idx_q : js.idx_q + js.nq]
            vt[jd.idx_v : jd.idx_v + jd.nv] = v[js.idx_v : js.idx_v + js.nv]
            at[jd.idx_v : jd.idx_v + jd.nv] = a[js.idx_v : js.idx_v + js.nv]
        return qt, vt, at

    def chain_forces(self, q: np.ndarray, tau_twin: np.ndarray) -> np.ndarray:
        """The chain's generalized forces from the twin's: Q = J^T M, distal torques copied."""
        chain, twin = self.chain, self.model
        tau = np.zeros(chain.nv)
        shoulder_v = [chain.joints[j].idx_v for j in self.shoulder]
        tau[shoulder_v] = self.shoulder_jacobian(q).T @ tau_twin[:3]
        for src, dst in self.joint_map.items():
            if src == self.shoulder[2]:
                continue
            js, jd = chain.joints[src], twin.joints[dst]
            tau[js.idx_v : js.idx_v + js.nv] = tau_twin[jd.idx_v : jd.idx_v + jd.nv]
        return tau

    def twin_forces(self, fext: list[pin.Force]) -> list[pin.Force]:
        """External forces per chain joint (LOCAL frames) -> per twin joint (LOCAL frames).

        Raises:
            ModelFileError: a force on one of the massless links between the shoulder joints,
                which the twin does not have.
        """
        out = [pin.Force.Zero() for _ in range(self.model.njoints)]
        j3_in_twin = pin.SE3(np.eye(3), self.j3_offset_m)
        for j, f in enumerate(fext):
            if j in self.joint_map:
                out[self.joint_map[j]] = j3_in_twin.act(f) if j == self.shoulder[2] else f
            elif np.any(f.vector != 0.0):
                raise ModelFileError(
                    f"an external force on joint {self.chain.names[j]!r}: the spherical twin has"
                    " no body there (apply it to the segment beyond the shoulder)"
                )
        return out


def _subtree(model: pin.Model, root: int) -> list[int]:
    """Joint ids of the subtree of ``root`` (root first), in the model's (topological) order."""
    inside = {root}
    for j in range(root + 1, model.njoints):
        if model.parents[j] in inside:
            inside.add(j)
    return sorted(inside)


def spherical_twin(model: pin.Model, shoulder: tuple[int, int, int] = (1, 2, 3)) -> SphericalTwin:
    """Build the spherical twin of a chain (see the module docstring).

    Args:
        model: a Pinocchio model whose joints are j1 (child of the universe), j2 (child of j1),
            j3 (child of j2), all revolute, then only joints distal to j3.
        shoulder: the ids (j1, j2, j3).

    Returns:
        The twin, with the same gravity; the source model is not modified.

    Raises:
        ModelFileError: the model is not such a chain (names the joint at fault): a joint that is
            not revolute, axes that do not meet in one point, a link with mass between j1 and j3,
            or a joint outside j3's subtree.
    """
    j1, j2, j3 = shoulder
    names = model.names
    if model.parents[j1] != 0 or model.parents[j2] != j1 or model.parents[j3] != j2:
        raise ModelFileError(
            f"joints {[names[j] for j in shoulder]}: not a chain from the root (parents"
            f" {[names[model.parents[j]] for j in shoulder]})"
        )
    for j in shoulder:
        if model.joints[j].nq != 1 or model.joints[j].nv != 1:
            raise ModelFileError(f"joint {names[j]!r} must be revolute (nq = nv = 1)")
    for j in (j1, j2):
        if model.inertias[j].mass > _MASSLESS_KG or np.abs(model.inertias[j].inertia).max() > 0:
            raise ModelFileError(
                f"joint {names[j]!r} carries a body of {model.inertias[j].mass:g} kg: the links"
                " between the shoulder joints must be massless for a spherical twin"
            )
    distal = _subtree(model, j3)
    outside = sorted(set(range(1, model.njoints)) - set(distal) - {j1, j2})
    if outside:
        raise ModelFileError(
            f"joint(s) {[names[j] for j in outside]} are not distal to {names[j3]!r}: reduce the"
            " model to the arm first (pinocchio.buildReducedModel)"
        )
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)
    points = [data.oMi[j].translation for j in shoulder]
    axes = [
        pin.getJointJacobian(model, data, j, pin.ReferenceFrame.WORLD)[3:, model.joints[j].idx_v]
        for j in shoulder
    ]
    A = sum(np.eye(3) - np.outer(u, u) for u in axes)
    b = sum((np.eye(3) - np.outer(u, u)) @ p for u, p in zip(axes, points, strict=True))
    try:
        centre = np.linalg.solve(A, b)
    except np.linalg.LinAlgError:
        raise ModelFileError(
            f"the axes of {[names[j] for j in shoulder]} are parallel: not a shoulder"
        ) from None
    scale = max(1.0, *(float(np.linalg.norm(p)) for p in points))
    for j, u, p in zip(shoulder, axes, points, strict=True):
        miss = float(np.linalg.norm((np.eye(3) - np.outer(u, u)) @ (centre - p)))
        if miss > 1e-9 * scale:
            raise ModelFileError(
                f"the axis of joint {names[j]!r} passes {miss:.3g} m from the other shoulder"
                " axes' common point: the three axes must meet in one point"
            )
    oM3 = data.oMi[j3]
    offset = oM3.rotation.T @ (oM3.translation - centre)
    j3_in_twin = pin.SE3(np.eye(3), offset)

    twin = pin.Model()
    twin.name = f"{model.name}_spherical"
    twin.gravity = model.gravity
    jid = twin.addJoint(0, pin.JointModelSpherical(), pin.SE3(oM3.rotation, centre), names[j3])
    twin.appendBodyToJoint(jid, j3_in_twin.act(model.inertias[j3]), pin.SE3.Identity())
    joint_map = {j3: jid}
    for j in distal[1:]:
        parent = joint_map[model.parents[j]]
        placement = model.jointPlacements[j]
        if model.parents[j] == j3:
            placement = j3_in_twin * placement
        new = twin.addJoint(parent, model.joints[j], placement, names[j])
        twin.appendBodyToJoint(new, model.inertias[j], pin.SE3.Identity())
        joint_map[j] = new
    return SphericalTwin(
        chain=model,
        model=twin,
        shoulder=(j1, j2, j3),
        joint_map=joint_map,
        centre_m=centre,
        j3_offset_m=offset,
    )
