"""The Pinocchio model of the delta: open chains from the URDF plus three loop-closure constraints.

:class:`DeltaModel` owns a ``pinocchio.Model``, its ``Data``, and the three 3-D point
``RigidConstraintModel``\\ s that pin each forearm tip to its platform socket. Closure frames and
actuated joints are found from the URDF (see :mod:`delta_pin.description`), never listed by hand.

DESIGN: no shared mutable state. Every Pinocchio algorithm writes its ``Data`` (and the closures'
``RigidConstraintData``), so two threads computing on one ``Data`` race: one thread's joint
Jacobians are overwritten by another's between two calls. The model and the constraint models are
only read, so one :class:`DeltaModel` holds them once and gives each thread its own ``Data`` and
constraint datas (:attr:`DeltaModel.data`, :attr:`DeltaModel.constraint_datas`, made on a thread's
first use, about 0.15 ms). A model can therefore be cached and shared between threads (as
:func:`delta_pin.dynamics.delta_model` does) as long as nobody edits its ``pin.Model``; code that
edits it (an armature, say) builds its own :class:`DeltaModel`.
"""

from __future__ import annotations

import threading

import numpy as np
import pinocchio as pin

from .description import actuated_joints, check_mass_model, closure_pairs, urdf_text
from .errors import InvalidParametersError
from .kinematics import JointMotion
from .params import DeltaParams

LEG_JOINTS = ("motor", "elbow_a", "elbow_b")
"""Joint suffixes of a leg, in the order of :attr:`JointMotion.q`'s last axis."""
PLATFORM_JOINTS = ("platform_x", "platform_y", "platform_z")


def closure_constraints(model: pin.Model, pairs: list[tuple[str, str]]) -> list[pin.RigidConstraintModel]:
    """3-D point constraints pinning frame ``a`` to frame ``b`` for each pair of frame names.

    The constraint is expressed in the LOCAL frame of ``a``'s placement on its joint.
    """
    constraints = []
    for name_a, name_b in pairs:
        fa, fb = (model.frames[_frame_id(model, n)] for n in (name_a, name_b))
        cm = pin.RigidConstraintModel(
            pin.ContactType.CONTACT_3D, model, fa.parentJoint, fa.placement, fb.parentJoint, fb.placement,
            pin.ReferenceFrame.LOCAL,
        )
        cm.name = name_a[: -len("_a")]
        constraints.append(cm)
    return constraints


def _frame_id(model: pin.Model, name: str) -> int:
    if not model.existFrame(name):
        raise InvalidParametersError(f"frame {name!r} not found in the model", "frame", name)
    return model.getFrameId(name)


class DeltaModel:
    """Pinocchio open-chain model of a delta robot with its closure constraints.

    Attributes:
        params: the robot parameters it was built from.
        mass_model: ``"lumped"``, ``"distributed"`` or ``"adams"``.
        urdf: the URDF text it was built from.
        model: the Pinocchio model (read by every computation, written by none).
        data: the calling thread's Pinocchio data (each thread its own, see the module's DESIGN note).
        constraint_models: the three closures (a ``StdVec_RigidConstraintModel``, read only).
        constraint_datas: the calling thread's data of the three closures (``StdVec_RigidConstraintData``).
        actuated_v: (3,) velocity indices of the motor joints, leg order.
        leg_q: (3, 3) configuration indices of the leg joints, (leg, joint) as in :data:`LEG_JOINTS`.
        platform_q: (3,) configuration indices of the platform's x, y, z slides.
        platform_joint: id of the joint carrying the platform body (its frame is world-aligned).
    """

    def __init__(self, params: DeltaParams | None = None, mass_model: str = "lumped"):
        self.params = DeltaParams() if params is None else params
        self.mass_model = check_mass_model(mass_model)
        self.urdf = urdf_text(self.params, mass_model)
        self.model = pin.buildModelFromXML(self.urdf)
        self.model.gravity.linear = np.array([0.0, 0.0, -self.params.g])
        pairs = closure_pairs(self.urdf)
        self.closure_frames = [(_frame_id(self.model, a), _frame_id(self.model, b)) for a, b in pairs]
        self.constraint_models = pin.StdVec_RigidConstraintModel()
        for cm in closure_constraints(self.model, pairs):
            self.constraint_models.append(cm)
        self._per_thread = threading.local()
        self.actuated_joint_names = actuated_joints(self.urdf)
        self.actuated_v = np.array([self.model.idx_vs[self.model.getJointId(n)] for n in self.actuated_joint_names])
        self.leg_q = np.array(
            [[self.model.idx_qs[self.model.getJointId(f"leg{i}_{j}")] for j in LEG_JOINTS] for i in (1, 2, 3)]
        )
        self.platform_q = np.array([self.model.idx_qs[self.model.getJointId(n)] for n in PLATFORM_JOINTS])
        self.platform_joint = self.model.getJointId(PLATFORM_JOINTS[-1])  # carries the platform body
        # Every joint here is 1-DoF, so configuration and velocity indices coincide.
        assert self.model.nq == self.model.nv

    # ------------------------------------------------------------------ per-thread data
    @property
    def data(self) -> pin.Data:
        """The calling thread's ``pin.Data`` of :attr:`model` (made on its first use, then kept)."""
        return self._thread_datas()[0]

    @property
    def constraint_datas(self) -> pin.StdVec_RigidConstraintData:
        """The calling thread's data of the three closures, in the order of :attr:`constraint_models`."""
        return self._thread_datas()[1]

    def _thread_datas(self) -> tuple[pin.Data, pin.StdVec_RigidConstraintData]:
        datas: tuple[pin.Data, pin.StdVec_RigidConstraintData] | None = getattr(self._per_thread, "datas", None)
        if datas is None:  # only this thread reads or writes its slot, so making it needs no lock
            constraint_datas = pin.StdVec_RigidConstraintData()
            for cm in self.constraint_models:
                constraint_datas.append(cm.createData())
            datas = self._per_thread.datas = (self.model.createData(), constraint_datas)
        return datas

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def constraint_dim(self) -> int:
        """Number of scalar closure equations (3 per loop)."""
        return sum(cm.residualSize() for cm in self.constraint_models)

    # ------------------------------------------------------------------ state mapping
    def to_generalized(self, motion: JointMotion) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, v, a of the Pinocchio model for a :class:`JointMotion`, each (N, nq)."""
        out = []
        for leg, plat in ((motion.q, motion.p), (motion.qd, motion.v), (motion.qdd, motion.a)):
            x = np.empty((len(motion), self.nq))
            x[:, self.leg_q] = leg
            x[:, self.platform_q] = plat
            out.append(x)
        q, v, a = out
        return q, v, a

    # ------------------------------------------------------------------ constraint quantities (one sample)
    def _update(self, q: np.ndarray,
                v: np.ndarray | None = None) -> tuple[pin.Data, pin.StdVec_RigidConstraintData]:
        """Kinematics, joint Jacobians and closures at q (and v) in this thread's data, which it returns."""
        data, constraint_datas = self._thread_datas()
        v = np.zeros(self.nq) if v is None else v
        pin.forwardKinematics(self.model, data, q, v, np.zeros(self.nq))
        pin.updateFramePlacements(self.model, data)
        pin.computeJointJacobians(self.model, data, q)
        for cm, cd in zip(self.constraint_models, constraint_datas, strict=True):
            cm.calc(self.model, data, cd)
        return data, constraint_datas

    def constraint_residual(self, q: np.ndarray) -> np.ndarray:
        """Closure position errors ``oMc1 − oMc2`` (forearm tip minus socket) [m], world axes, (9,)."""
        _, constraint_datas = self._update(q)
        return np.concatenate(
            [cd.oMc1.translation - cd.oMc2.translation for cd in constraint_datas]
        )

    def constraint_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Constraint Jacobian J_c (9, nv): ∂(tip − socket)/∂q in each closure's LOCAL frame (Pinocchio's sign)."""
        data, constraint_datas = self._update(q)
        return pin.getConstraintsJacobian(self.model, data, self.constraint_models, constraint_datas)

    def constraint_drift(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The term ``J̇_c·v``: relative classical acceleration (tip − socket) at zero joint acceleration, (9,).

        With it, the acceleration constraint reads ``J_c·a + drift = 0`` (rows in the LOCAL frame
        of each closure's first frame, like :meth:`constraint_jacobian`). Classical, not spatial,
        accelerations: the spatial one of a point is not the second derivative of its position.
        """
        data, constraint_datas = self._update(q, v)
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        drifts = []
        for (fa, fb), cd in zip(self.closure_frames, constraint_datas, strict=True):
            a1 = pin.getFrameClassicalAcceleration(self.model, data, fa, world).linear
            a2 = pin.getFrameClassicalAcceleration(self.model, data, fb, world).linear
            drifts.append(cd.oMc1.rotation.T @ (a1 - a2))
        return np.concatenate(drifts)
