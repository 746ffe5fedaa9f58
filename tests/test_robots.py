"""example-robot-data as a third-party check of the spherical twin (the ``robots`` extra).

The arm of example-robot-data's ``human`` model (shoulder Z, X, Y revolute joints meeting in one
point with massless links between them, elbow Z and Y, wrist Z and X) is a chain we did not
write. :func:`shoulder_pin.model.spherical_twin.spherical_twin` builds its spherical twin with the
same code that builds ours; RNEA on both, the projection P = J^T and external forces must agree.
Under CI=true the extra must be installed (the tests fail rather than skip).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

if os.environ.get("CI"):
    import example_robot_data
else:
    example_robot_data = pytest.importorskip(
        "example_robot_data", reason="needs the robots extra: pip install '.[robots]'"
    )
import pinocchio as pin

from shoulder_pin.errors import ModelFileError
from shoulder_pin.model.spherical_twin import spherical_twin

ARM_PREFIXES = ("right_shoulder", "right_elbow", "right_wrist")


def _reduced(model: pin.Model, keep_prefixes: tuple[str, ...]) -> pin.Model:
    """The model with every joint but those named ``keep_prefixes*`` locked at neutral."""
    lock = [
        model.getJointId(name) for name in model.names[1:] if not name.startswith(keep_prefixes)
    ]
    return pin.buildReducedModel(model, lock, pin.neutral(model))


@pytest.fixture(scope="module")
def human_arm() -> pin.Model:
    model = example_robot_data.load("human").model
    return _reduced(model, ARM_PREFIXES)


@pytest.fixture(scope="module")
def twin(human_arm):
    return spherical_twin(human_arm, (1, 2, 3))


def _states(model: pin.Model, n: int = 8):
    rng = np.random.default_rng(20101)  # fixed: the check is deterministic
    for _ in range(n):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        yield q, rng.normal(size=model.nv), rng.normal(size=model.nv)


def test_the_human_arm_is_the_chain_we_expect(human_arm, twin):
    """The reduced model is the right arm: three shoulder joints, elbow and wrist (7 joints)."""
    names = tuple(human_arm.names)[1:]
    assert names[:3] == ("right_shoulder_Z", "right_shoulder_X", "right_shoulder_Y")
    assert human_arm.nv == 7 and twin.model.nv == 7 and twin.model.nq == 8
    assert human_arm.inertias[1].mass == 0 and human_arm.inertias[3].mass > 1.0


def test_rnea_on_the_twin_equals_rnea_on_the_chain(human_arm, twin):
    """RNEA: the chain's torques are J^T M of the twin's shoulder moment; distal torques equal."""
    chain_data, twin_data = human_arm.createData(), twin.model.createData()
    for q, v, a in _states(human_arm):
        tau_chain = pin.rnea(human_arm, chain_data, q, v, a)
        qt, vt, at = twin.twin_state(q, v, a)
        tau_twin = pin.rnea(twin.model, twin_data, qt, vt, at)
        scale = max(1.0, float(np.abs(tau_chain).max()))
        assert np.abs(twin.chain_forces(q, tau_twin) - tau_chain).max() < 1e-9 * scale


def test_projection_is_the_jacobian_transpose(human_arm, twin):
    """P = J^T: J maps the shoulder rates to the angular velocity (central differences of R)."""
    data = human_arm.createData()
    h = 1e-6
    for q, v, _ in _states(human_arm):
        dq = np.zeros(human_arm.nv)
        dq[:3] = v[:3]
        rotations = []
        for sign in (-1.0, 1.0):
            pin.forwardKinematics(human_arm, data, pin.integrate(human_arm, q, sign * h * dq))
            rotations.append(data.oMi[3].rotation.copy())
        w_fd = pin.log3(rotations[0].T @ rotations[1]) / (2 * h)
        J = twin.shoulder_jacobian(q)
        assert np.abs(J @ v[:3] - w_fd).max() < 1e-8 * max(1.0, np.abs(w_fd).max())
        # Virtual power: Q . qdot = M . w for any moment M, which is Q = J^T M.
        M = np.array([0.3, -1.2, 0.7])
        tau = twin.chain_forces(q, np.concatenate([M, np.zeros(4)]))
        assert tau[:3] @ v[:3] == pytest.approx(M @ (J @ v[:3]), rel=1e-12, abs=1e-12)


def test_external_forces_agree_on_twin_and_chain(human_arm, twin):
    """External forces on the upper arm, forearm and hand: twin and chain agree; RNEA is linear."""
    rng = np.random.default_rng(7)
    chain_data, twin_data = human_arm.createData(), twin.model.createData()
    for q, v, a in _states(human_arm, 4):
        fext = [pin.Force.Zero() for _ in range(human_arm.njoints)]
        for j in (3, 5, 7):  # upper arm (shoulder_Y's body), forearm (elbow_Y), hand (wrist_X)
            fext[j] = pin.Force(rng.normal(size=6))
        tau_chain = pin.rnea(human_arm, chain_data, q, v, a, fext)
        qt, vt, at = twin.twin_state(q, v, a)
        tau_twin = pin.rnea(twin.model, twin_data, qt, vt, at, twin.twin_forces(fext))
        scale = max(1.0, float(np.abs(tau_chain).max()))
        assert np.abs(twin.chain_forces(q, tau_twin) - tau_chain).max() < 1e-9 * scale
        # Linearity: tau(fext) = tau(0) - sum_j J_j^T f_j (J_j: LOCAL Jacobian of joint j).
        tau_free = pin.rnea(human_arm, chain_data, q, v, a)
        pin.computeJointJacobians(human_arm, chain_data, q)
        jt_f = sum(
            pin.getJointJacobian(human_arm, chain_data, j, pin.ReferenceFrame.LOCAL).T
            @ fext[j].vector
            for j in (3, 5, 7)
        )
        assert np.abs(tau_free - jt_f - tau_chain).max() < 1e-9 * scale


def test_a_force_on_a_massless_shoulder_link_is_refused(human_arm, twin):
    """A force on a link between the shoulder joints has no body in the twin: a named error."""
    fext = [pin.Force.Zero() for _ in range(human_arm.njoints)]
    fext[2] = pin.Force(np.ones(6))
    with pytest.raises(ModelFileError, match="right_shoulder_X"):
        twin.twin_forces(fext)


def test_a_shoulder_with_massive_links_has_no_twin():
    """The iCub shoulder links carry mass: the twin is refused, naming the joint."""
    model = _reduced(example_robot_data.load("icub_reduced").model, ("r_shoulder", "r_elbow"))
    with pytest.raises(ModelFileError, match="r_shoulder_pitch"):
        spherical_twin(model, (1, 2, 3))
