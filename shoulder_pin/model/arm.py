"""The arm as a URDF model in Pinocchio, in two parameterizations; its inverse dynamics.

(a) ``euler``: the paper's YXY Euler angles as three revolute joints (axes y, x, y) with two
    massless intermediate links; RNEA gives the generalized forces Q = (Q_phi, Q_theta, Q_psi)
    of Eq. 1.
(b) ``spherical``: one spherical joint (quaternion configuration, body-frame angular velocity);
    RNEA gives the muscle moment M about the joint centre in the humerus frame. It has no gimbal
    lock; Q = P M with P = J^T (Eq. 6) links the two.

The rigid arm of the paper is one body; a segmented arm (a parameter file with ``[segments]``)
adds the forearm and the hand with the ``elbow_flexion`` and ``pro_sup`` joints, whose angles come
from the motion. :meth:`ArmModel.dynamics` runs RNEA over the whole chain in both models, with
external forces (``fext``), and returns the shoulder's moment, generalized forces, joint force
(for Eq. 18) and the distal joints' torques.

The fixed frame is y up, so the models' gravity is set to (0, -g, 0) (Pinocchio's default is z up).
A point load in the hand (``load.mass_kg``) is added to the body holding it (see
:func:`load_point_m`) in both models: its mass and its inertia enter the dynamics.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from shoulder_pin.errors import ModelFileError
from shoulder_pin.model.kinematics import (
    body_acceleration,
    body_velocity,
    euler_to_quaternion_xyzw,
    humerus_rotation,
)
from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.model.segments import DISTAL_JOINTS
from shoulder_pin.model.spherical_twin import spherical_twin

EULER_JOINTS: tuple[str, ...] = ("plane_of_elevation", "elevation", "axial_rotation")
"""Joint names of the Euler chain, in the order (phi, theta, psi)."""
_EULER_AXES = (np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
_DISTAL_AXES = (np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0]))

HUMERUS_LENGTH_M = 0.30
"""Length of the humerus shaft drawn by the URDF's visual geometry [m] (display only)."""


def _inertial(mass: float, com: float, inertia: tuple[float, float, float]) -> str:
    ixx, iyy, izz = inertia
    return (
        f'    <inertial>\n      <origin xyz="0 {-com:.12g} 0" rpy="0 0 0"/>\n'
        f'      <mass value="{mass:.12g}"/>\n'
        f'      <inertia ixx="{ixx:.12g}" ixy="0" ixz="0" iyy="{iyy:.12g}" iyz="0"'
        f' izz="{izz:.12g}"/>\n    </inertial>'
    )


def _shaft(name: str, length: float, radius: float) -> str:
    return (
        f'    <visual name="{name}">\n'
        f'      <origin xyz="0 {-length / 2:.6g} 0" rpy="{math.pi / 2:.12g} 0 0"/>\n'
        f'      <geometry><cylinder radius="{radius:g}" length="{length:.6g}"/></geometry>\n'
        '      <material name="bone"><color rgba="0.93 0.89 0.80 1"/></material>\n    </visual>'
    )


def _joint(name: str, axis: np.ndarray, parent: str, child: str, origin_y: float = 0.0) -> str:
    limit = '<limit lower="-6.2832" upper="6.2832" effort="1000" velocity="100"/>'
    return (
        f'  <joint name="{name}" type="revolute">\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    <origin xyz="0 {origin_y:.12g} 0" rpy="0 0 0"/>\n'
        f'    <axis xyz="{axis[0]:g} {axis[1]:g} {axis[2]:g}"/>\n    {limit}\n  </joint>'
    )


def urdf_string(params: ModelParameters) -> str:
    """The URDF of the arm (Euler chain) for these parameters.

    The rigid arm (no ``[segments]``): the humerus link carries the arm's mass at (0, -d, 0) with
    I = diag(I_t, I_l, I_t) at the centre of mass. The segmented arm: the humerus, forearm and
    hand links carry their segments (:mod:`shoulder_pin.model.segments`), with the revolute joints
    ``elbow_flexion`` (about z, at the elbow) and ``pro_sup`` (about the forearm's long axis y, at
    the wrist). Simple visual geometry (cylinders and a head sphere).
    """
    seg = params.segments
    parents = ["scapula", "plane_link", "elevation_link"]
    children = ["plane_link", "elevation_link", "humerus"]
    chain = zip(EULER_JOINTS, _EULER_AXES, parents, children, strict=True)
    joints = [_joint(name, axis, parent, child) for name, axis, parent, child in chain]
    if seg is None:
        it, il = params.inertia_transverse_kgm2, params.inertia_longitudinal_kgm2
        humerus = _inertial(params.arm_mass_kg, params.com_distance_m, (it, il, it))
        shaft, distal_links = HUMERUS_LENGTH_M, ""
        source = "shoulder_pin/data/default.toml"
    else:
        upper, fore, hand = seg.segments
        humerus = _inertial(upper.mass_kg, upper.com_m, upper.inertia_com_kgm2)
        shaft = upper.length_m
        distal_links = "".join(
            f'  <link name="{s.name}">\n{_inertial(s.mass_kg, s.com_m, s.inertia_com_kgm2)}\n'
            f"{_shaft(s.name + '_shaft', s.length_m, radius)}\n  </link>\n"
            for s, radius in ((fore, 0.009), (hand, 0.02))
        )
        joints.append(_joint(DISTAL_JOINTS[0], _DISTAL_AXES[0], "humerus", "forearm", -shaft))
        joints.append(_joint(DISTAL_JOINTS[1], _DISTAL_AXES[1], "forearm", "hand", -fore.length_m))
        source = f"the [segments] of {params.source} ({seg.table})"
    joint_text = "\n".join(joints)
    return f"""<?xml version="1.0"?>
<!-- Arm of the shoulder_pin model (Terrier et al. 2010), generated by
     shoulder_pin.model.arm.urdf_string from {source}. Frame: x anterior,
     y superior, z lateral, origin at the glenohumeral centre; the humeral long axis is -y. -->
<robot name="shoulder_arm">
  <link name="scapula"/>
  <link name="plane_link"/>
  <link name="elevation_link"/>
  <link name="humerus">
{humerus}
    <visual name="humeral_head">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.024"/></geometry>
      <material name="bone"><color rgba="0.93 0.89 0.80 1"/></material>
    </visual>
{_shaft("humeral_shaft", shaft, 0.011)}
  </link>
{distal_links}{joint_text}
</robot>
"""


def _check_euler_model(model: pin.Model, source: str) -> None:
    names = tuple(model.names)[1:]
    if names not in (EULER_JOINTS, EULER_JOINTS + DISTAL_JOINTS):
        raise ModelFileError(
            f"{source}: expected the revolute joints {', '.join(EULER_JOINTS)} in this order"
            f" (then optionally {', '.join(DISTAL_JOINTS)}), found {', '.join(names) or 'none'}"
        )
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    axes = (_EULER_AXES + _DISTAL_AXES)[: len(names)]
    for jid, (name, axis) in enumerate(zip(names, axes, strict=True), start=1):
        jmodel = model.joints[jid]
        if jmodel.nq != 1 or jmodel.nv != 1 or model.parents[jid] != jid - 1:
            raise ModelFileError(
                f"{source}: joint {name!r} must be revolute (nq = nv = 1), child of the one before"
            )
        if jid <= len(EULER_JOINTS) and not model.jointPlacements[jid].isIdentity(1e-12):
            raise ModelFileError(
                f"{source}: joint {name!r} must sit at the joint centre (identity origin)"
            )
        local = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.LOCAL)[3:, jid - 1]
        if not np.allclose(local, axis, atol=1e-12):
            raise ModelFileError(f"{source}: joint {name!r} must turn about {axis}, found {local}")


def load_point_m(params: ModelParameters) -> np.ndarray:
    """Where the load (``load.mass_kg``) sits, in its body's frame, shape (3,) [m].

    The rigid arm: ``load.distance_m`` down the humeral axis (humerus frame). The segmented arm:
    the hand's centre of mass (hand frame, origin at the wrist).
    """
    if params.segments is None:
        return np.array([0.0, -params.load_distance_m, 0.0])
    return np.array([0.0, -params.segments.segment("hand").com_m, 0.0])


@dataclasses.dataclass(frozen=True)
class ArmDynamics:
    """Inverse dynamics of the arm along a motion (RNEA over the whole chain).

    Attributes:
        M: shoulder moment about the joint centre, humerus frame (spherical twin), (n, 3) [N m].
        Q: the shoulder's generalized forces (Euler chain), (n, 3) [N m]; None if not asked.
        tau_distal: torques of the joints beyond the shoulder (``elbow_flexion``, ``pro_sup``),
            shape (n, 0) for the rigid arm or (n, 2) [N m].
        joint_force_N: force the scapula must exert on the arm before the muscles pull, fixed
            frame, (n, 3) [N]: the linear part of the shoulder's joint wrench, sum m_i a_i - m g
            minus the external forces; Eq. 18's R is this minus the muscle forces.
    """

    M: np.ndarray
    Q: np.ndarray | None
    tau_distal: np.ndarray
    joint_force_N: np.ndarray


class ArmModel:
    """The arm in Pinocchio: Euler-chain and spherical models built from one URDF.

    Args:
        params: the model parameters (gravity, load, and the arm when no URDF is given).
        urdf_path: a URDF of the Euler chain; None builds it from ``params`` (:func:`urdf_string`).

    Attributes:
        euler_model: Pinocchio model with joints (phi, theta, psi) and, for a segmented arm,
            ``elbow_flexion`` and ``pro_sup``.
        spherical_model: its spherical twin (:mod:`shoulder_pin.model.spherical_twin`): one
            spherical joint, then the same distal joints.
        urdf_xml: the URDF text in use.
        n_distal: number of joints beyond the shoulder (0, or 2 for a segmented arm).
    """

    def __init__(self, params: ModelParameters, urdf_path: str | Path | None = None) -> None:
        self.params = params
        if urdf_path is None:
            xml, source = urdf_string(params), "<generated URDF>"
        else:
            try:
                xml = Path(urdf_path).read_text(encoding="utf-8")
            except OSError as exc:
                raise ModelFileError(f"{urdf_path}: cannot read URDF: {exc.strerror}") from exc
            source = str(urdf_path)
        try:
            model = pin.buildModelFromXML(xml)
        except (RuntimeError, ValueError) as exc:
            raise ModelFileError(f"{source}: Pinocchio cannot parse the URDF: {exc}") from exc
        _check_euler_model(model, source)
        self.urdf_xml = xml
        self.n_distal = model.njoints - 1 - len(EULER_JOINTS)
        if (params.segments is not None) != (self.n_distal > 0):
            raise ModelFileError(
                f"{source}: the URDF has {self.n_distal} joints beyond the shoulder but the"
                f" parameters describe a {'segmented' if params.segments else 'rigid'} arm"
            )
        load = pin.Inertia(params.load_mass_kg, load_point_m(params), np.zeros((3, 3)))
        self.load_joint = model.njoints - 1
        model.inertias[self.load_joint] = model.inertias[self.load_joint] + load
        model.gravity = pin.Motion(np.array([0.0, -params.gravity_mps2, 0.0]), np.zeros(3))
        self.euler_model = model
        self.euler_data = model.createData()
        self.twin = spherical_twin(model, (1, 2, 3))
        self.spherical_model = self.twin.model
        self.spherical_model.name = "shoulder_arm_spherical"
        self.spherical_data = self.spherical_model.createData()

    @property
    def mass_kg(self) -> float:
        """Total moving mass, arm + load [kg]."""
        return float(sum(Y.mass for Y in self.euler_model.inertias))

    @property
    def com_humerus_m(self) -> np.ndarray:
        """Centre of mass of arm + load in the humerus frame, shape (3,) [m] (rigid arm only)."""
        self._require_rigid("com_humerus_m")
        return np.array(self.euler_model.inertias[self.euler_model.njoints - 1].lever)

    def generalized_forces(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Q(q, qdot, qddot) by RNEA on the Euler chain (Eq. 1; gravity included).

        Args:
            q, qd, qdd: YXY angles and derivatives, shape (n, 3) or (3,) [rad, rad/s, rad/s^2].

        Returns:
            Q, same shape [N m]: (Q_phi, Q_theta, Q_psi).
        """
        self._require_rigid("generalized_forces")
        q, qd, qdd = (np.asarray(a, dtype=float) for a in (q, qd, qdd))
        single = q.ndim == 1
        q2, qd2, qdd2 = (np.atleast_2d(a) for a in (q, qd, qdd))
        out = _rnea_batch(self, self.euler_model, q2, qd2, qdd2)
        return out[0] if single else out

    def __getstate__(self) -> dict:
        """Pickle without the RNEA model pools (rebuilt on first use)."""
        state = self.__dict__.copy()
        state.pop("_rnea_pools", None)
        return state

    def body_moments(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Muscle moment M about the joint centre, humerus frame, by RNEA on the spherical joint.

        The Euler-angle motion is converted to the spherical joint's quaternion, body angular
        velocity w = J qdot and acceleration J qddot + Jdot qdot; no singularity at theta = 0.

        Args:
            q, qd, qdd: YXY angles and derivatives, shape (n, 3) or (3,).

        Returns:
            M, same shape [N m], humerus frame: Q = P M.
        """
        q, qd, qdd = (np.asarray(a, dtype=float) for a in (q, qd, qdd))
        single = q.ndim == 1
        q2, qd2, qdd2 = (np.atleast_2d(a) for a in (q, qd, qdd))
        return self.spherical_moments(
            euler_to_quaternion_xyzw(q2),
            body_velocity(q2, qd2),
            body_acceleration(q2, qd2, qdd2),
            single=single,
        )

    def spherical_moments(
        self, quat_xyzw: np.ndarray, w_body: np.ndarray, dw_body: np.ndarray, single: bool = False
    ) -> np.ndarray:
        """RNEA of the spherical model: quaternions (n, 4), body velocity, acceleration (n, 3).

        One batched call (``pin.rneaInParallel`` on one thread: the same numbers as a loop of
        ``pin.rnea``, without the per-frame Python call).
        """
        self._require_rigid("spherical_moments")
        out = _rnea_batch(self, self.spherical_model, quat_xyzw, w_body, dw_body)
        return out[0] if single else out

    def com_acceleration(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Acceleration of the centre of mass of arm + load in the fixed frame, (n, 3) [m/s^2].

        Closed form of the rigid body about the fixed joint centre (vectorized):
        a = R (dw x c + w x (w x c)), with w, dw the body angular velocity and acceleration and c
        the centre of mass in the humerus frame; it equals Pinocchio's ``centerOfMass`` (see
        :meth:`com_acceleration_pinocchio`).
        """
        q2, qd2, qdd2 = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qd, qdd))
        return self.com_acceleration_body(
            humerus_rotation(q2), body_velocity(q2, qd2), body_acceleration(q2, qd2, qdd2)
        )

    def com_acceleration_body(
        self, R_humerus: np.ndarray, w_body: np.ndarray, dw_body: np.ndarray
    ) -> np.ndarray:
        """COM acceleration R (dw x c + w x (w x c)); R (n, 3, 3), w, dw (n, 3) [m/s^2]."""
        c = self.com_humerus_m
        wx, wy, wz = w_body[:, 0], w_body[:, 1], w_body[:, 2]
        ux, uy, uz = wy * c[2] - wz * c[1], wz * c[0] - wx * c[2], wx * c[1] - wy * c[0]  # w x c
        ax = dw_body[:, 1] * c[2] - dw_body[:, 2] * c[1] + wy * uz - wz * uy
        ay = dw_body[:, 2] * c[0] - dw_body[:, 0] * c[2] + wz * ux - wx * uz
        az = dw_body[:, 0] * c[1] - dw_body[:, 1] * c[0] + wx * uy - wy * ux
        out = np.empty((R_humerus.shape[0], 3))
        for i in range(3):
            out[:, i] = R_humerus[:, i, 0] * ax + R_humerus[:, i, 1] * ay + R_humerus[:, i, 2] * az
        return out

    def com_acceleration_pinocchio(
        self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
    ) -> np.ndarray:
        """The same acceleration by ``pin.centerOfMass`` on the Euler chain, frame by frame."""
        q2, qd2, qdd2 = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qd, qdd))
        model, data = self.euler_model, self.euler_data
        out = np.empty_like(q2)
        for k in range(q2.shape[0]):
            pin.centerOfMass(model, data, q2[k], qd2[k], qdd2[k])
            out[k] = data.acom[0]
        return out

    def _require_rigid(self, what: str) -> None:
        if self.n_distal:
            raise ModelFileError(
                f"ArmModel.{what} is for the rigid arm; the segmented arm's dynamics need the"
                " elbow's angles: use ArmModel.dynamics"
            )

    def dynamics(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        qdd: np.ndarray,
        distal: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
        fext: np.ndarray | None = None,
        euler: bool = False,
    ) -> ArmDynamics:
        """RNEA over the whole chain, frame by frame, with external forces.

        Args:
            q, qd, qdd: the shoulder's YXY angles and derivatives, shape (n, 3)
                [rad, rad/s, rad/s^2].
            distal: angles, velocities, accelerations of the joints beyond the shoulder, each
                shape (n, n_distal) [rad, rad/s, rad/s^2]; None: all 0 (elbow straight, still).
            fext: external spatial forces (force, moment about the joint origin) on the bodies of
                the spherical model's joints, in their LOCAL frames, shape (n, njoints, 6)
                [N, N m] (index 0, the universe, unused); None: none.
            euler: also run RNEA on the Euler chain (the paper's Q; otherwise Q is None).

        Returns:
            M, Q, the distal torques and the shoulder's joint force (:class:`ArmDynamics`).
        """
        q, qd, qdd = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qd, qdd))
        n, k = q.shape[0], self.n_distal
        dq, dqd, dqdd = (
            (np.zeros((n, k)),) * 3
            if distal is None
            else tuple(np.asarray(a, dtype=float).reshape(n, k) for a in distal)
        )
        qt = np.concatenate([euler_to_quaternion_xyzw(q), dq], axis=1)
        vt = np.concatenate([body_velocity(q, qd), dqd], axis=1)
        at = np.concatenate([body_acceleration(q, qd, qdd), dqdd], axis=1)
        twin, data = self.spherical_model, self.spherical_data
        tau = np.empty((n, twin.nv))
        force_local = np.empty((n, 3))
        zero = [pin.Force.Zero() for _ in range(twin.njoints)]
        for i in range(n):
            forces = zero if fext is None else [pin.Force(f) for f in fext[i]]
            tau[i] = pin.rnea(twin, data, qt[i], vt[i], at[i], forces)
            force_local[i] = data.f[1].linear
        joint_force = np.einsum("nij,nj->ni", humerus_rotation(q), force_local)
        Q = None
        if euler:
            chain, cdata = self.euler_model, self.euler_data
            to_chain = {dst: src for src, dst in self.twin.joint_map.items()}
            qe = np.concatenate([q, dq], axis=1)
            ve, ae = np.concatenate([qd, dqd], axis=1), np.concatenate([qdd, dqdd], axis=1)
            Q = np.empty((n, 3))
            chain_zero = [pin.Force.Zero() for _ in range(chain.njoints)]
            for i in range(n):
                forces = list(chain_zero)
                if fext is not None:
                    for j, f in enumerate(fext[i][1:], start=1):
                        forces[to_chain[j]] = pin.Force(f)
                Q[i] = pin.rnea(chain, cdata, qe[i], ve[i], ae[i], forces)[:3]
        return ArmDynamics(M=tau[:, :3], Q=Q, tau_distal=tau[:, 3:], joint_force_N=joint_force)


def _rnea_batch(
    owner: object, model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray
) -> np.ndarray:
    """RNEA of frames (n, nq), (n, nv), (n, nv) in one ``pin.rneaInParallel`` call: (n, nv).

    The model pool is built once per model and kept on ``owner`` (its ArmModel).
    """
    pools = owner.__dict__.setdefault("_rnea_pools", {})
    pool = pools.get(id(model))
    if pool is None:
        pool = pools[id(model)] = pin.ModelPool(model, 1)
    n = q.shape[0]
    tau = np.empty((model.nv, n), order="F")
    if n:
        pin.rneaInParallel(
            1,
            pool,
            np.asfortranarray(q.T, dtype=float),
            np.asfortranarray(v.T, dtype=float),
            np.asfortranarray(a.T, dtype=float),
            tau,
        )
    return tau.T
