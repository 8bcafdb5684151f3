"""The delta as a MuJoCo model (MJCF text), from the same parameters and mass models as the URDF.

Structure (joint and site names are the URDF's, so code can address both models alike)::

    worldbody
      platform               slide joints platform_x, platform_y, platform_z (one body, three DoFs)
        site leg<i>_loop_b   the socket, at RB·u_i
      leg<i>_arm             at RA·u_i, yawed by φ_i; hinge leg<i>_motor about its y axis (the shaft w_i)
        leg<i>_forearm       at L1 on the arm's x; hinges leg<i>_elbow_a (y) then leg<i>_elbow_b (z of
                             the frame elbow_a has turned), the URDF's two elbow revolutes
          site leg<i>_loop_a the forearm tip, at L2 on x
    actuator  motor<i>       a ``motor`` on leg<i>_motor, gear 1 (ctrl = τ_i [N·m], the project's sign)
    equality  leg<i>_loop    ``connect`` site leg<i>_loop_a to site leg<i>_loop_b
    option    RK4, the given time step, gravity (0, 0, −g), contacts off

MuJoCo applies several joints of one body in order, each about an axis of the frame the previous
ones have turned, so a body with two hinges is exactly the URDF's chain through a massless link.
The rotor inertia of motor i, ``I_motor + dI_motor[i]``, is its motor joint's ``armature``: the arm turns
about a fixed axis, so adding it to the arm's inertia about the shaft (what the URDF does) and to the
joint's diagonal of the mass matrix (what armature does) are the same thing.

**Masses.** MuJoCo rejects a moving body whose mass or any principal moment of inertia is below
``mjMINVAL`` (1e-15); the URDF's ``lumped`` and ``adams`` forearms are massless, and several URDF
bodies have an exactly zero moment (rods about their axis, point masses). Two facts keep the MJCF
exact nonetheless:

* A point mass has only translational kinetic and potential energy, so it may ride on any body that
  carries its point. The elbow point E_i is shared by the arm and the forearm (both elbow hinges
  pass through it); a forearm tip and the platform share P_i when the loop is closed; and the
  platform only translates, so all its points move alike. The ``lumped`` forearm therefore carries
  the thesis's split of its own pair mass, r_mass·2m2 at the elbow end and (1 − r_mass)·2m2 at the
  platform end (which the URDF lumps onto the arm and the platform); the ``adams`` forearm carries
  its pair's m2 at each end (which the URDF's spheres at the elbow and platform joint hold; the
  spheres' rotational inertia stays where the URDF has it). The closed-loop dynamics, hence the
  actuator torques, are unchanged; only the split of the (workless) closure forces differs.
  Such a forearm is a two-point-mass body: mass, centre of mass and the inertia of the two points
  (zero about its own axis). See :func:`body_inertials` and ``mass_placement`` in the result.
* A moment that no motion of the body can excite may be anything: the arm turns only about its
  shaft (y), the platform does not turn at all. The forearm's axial moment is excited (its axis
  spins at (θ̇1 + θ̇2)·cos θ3): there the floor ``INERTIA_FLOOR × (largest moment of the body)``
  adds a torque of order 1e-12 of the peak, which the tests measure.

Every principal moment below the floor is raised to it; a moving body with no mass at all (for
instance a platform with mp = payload = 0 in the ``lumped`` model) is an error, since no exact
representation exists in MuJoCo.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..description import ADAMS_SPHERE_RADIUS, check_mass_model
from ..errors import DeltaPinError, InvalidParametersError, as_real
from ..params import DeltaParams

DEFAULT_TIMESTEP = 1e-4
"""MuJoCo time step [s] written into the MJCF (RK4)."""
INERTIA_FLOOR = 1e-12
"""Smallest principal moment of a body, relative to its largest one [1] (MuJoCo needs > 0)."""
MIN_INERTIA = 1e-13
"""Absolute smallest principal moment [kg·m²], for bodies whose inertia is all zero (point masses)."""
SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
"""Equality impedance (dmin, dmax, width, midpoint, power): as stiff as MuJoCo allows (d < 1)."""
SOLREF_TIMESTEPS = 2.0
"""Equality time constant in time steps: MuJoCo clamps stiffer values to 2·timestep."""
LEGS = (1, 2, 3)
LEG_JOINTS = ("motor", "elbow_a", "elbow_b")
PLATFORM_JOINTS = ("platform_x", "platform_y", "platform_z")


@dataclass(frozen=True)
class BodyInertial:
    """Mass properties of one MJCF body, in its own frame [SI].

    Attributes:
        mass: [kg]; com: (3,) centre of mass [m]; inertia: (3, 3) about the centre of mass [kg·m²]
        before the floor is applied.
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    @staticmethod
    def point(mass: float, x: ArrayLike = (0.0, 0.0, 0.0)) -> BodyInertial:
        return BodyInertial(float(mass), np.asarray(x, dtype=float), np.zeros((3, 3)))

    @staticmethod
    def rod(mass: float, length: float) -> BodyInertial:
        """A thin uniform rod along x from the origin (no moment about its axis)."""
        i = mass * length**2 / 12.0
        return BodyInertial(float(mass), np.array([length / 2.0, 0.0, 0.0]), np.diag([0.0, i, i]))

    @staticmethod
    def sphere(mass: float, x: ArrayLike = (0.0, 0.0, 0.0), radius: float = ADAMS_SPHERE_RADIUS) -> BodyInertial:
        return BodyInertial(float(mass), np.asarray(x, dtype=float), 0.4 * mass * radius**2 * np.eye(3))

    @staticmethod
    def rotor(inertia: np.ndarray) -> BodyInertial:
        """A massless inertia (3, 3) [kg·m²] (its position does not matter)."""
        return BodyInertial(0.0, np.zeros(3), np.asarray(inertia, dtype=float))


def combine(parts: list[BodyInertial]) -> BodyInertial:
    """Mass, centre of mass and inertia about it of rigidly joined parts (parallel-axis theorem)."""
    mass = math.fsum(p.mass for p in parts)
    com = sum((p.mass * p.com for p in parts), np.zeros(3)) / mass if mass > 0.0 else np.zeros(3)
    inertia = np.zeros((3, 3))
    for p in parts:
        d = p.com - com
        inertia += p.inertia + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return BodyInertial(mass, com, inertia)


@dataclass(frozen=True)
class MassPlacement:
    """Where each mass of the URDF's mass model sits in the MJCF (one leg; all legs alike).

    Attributes:
        arm, forearm, platform: the bodies' mass properties (before the inertia floor).
        moved_to_forearm: [(mass [kg], "elbow" | "tip")], the point masses the MJCF moved from the
            arm (elbow) or the platform (tip) onto the forearm; empty for ``distributed``.
    """

    arm: BodyInertial
    forearm: BodyInertial
    platform: BodyInertial
    moved_to_forearm: tuple[tuple[float, str], ...]


def body_inertials(params: DeltaParams, mass_model: str = "lumped", leg: int = 0) -> MassPlacement:
    """Mass properties of leg ``leg``'s (0, 1, 2) arm and forearm bodies and of the platform body of the MJCF
    (see the module docstring), with that leg's own L1, L2 and each platform joint at its own RB_i·u_i.

    Frames: the arm's and the forearm's x along the link from its joint, the platform's world-aligned
    at its centre. The rotor inertia is not included (it is the motor joint's armature).
    """
    check_mass_model(mass_model)
    p = params
    geometry = p.legs[leg]
    l1, l2 = geometry.L1, geometry.L2
    elbow, tip = np.array([l1, 0.0, 0.0]), np.array([l2, 0.0, 0.0])
    u = np.stack([np.cos(p.motor_azimuths), np.sin(p.motor_azimuths), np.zeros(3)], axis=1)
    if mass_model == "lumped":
        near, far = 2.0 * p.r_mass * p.m2, 2.0 * (1.0 - p.r_mass) * p.m2
        arm = combine([BodyInertial.rod(p.m1, l1), BodyInertial.point(p.m_elbow, elbow)])
        forearm = combine([BodyInertial.point(near), BodyInertial.point(far, tip)])
        platform = BodyInertial.point(p.mp + p.payload)
        moved: tuple[tuple[float, str], ...] = ((near, "elbow"), (far, "tip"))
    elif mass_model == "distributed":
        arm = combine([BodyInertial.rod(p.m1, l1), BodyInertial.point(p.m_elbow, elbow)])
        forearm = BodyInertial.rod(2.0 * p.m2, l2)
        rb2 = p.RB**2
        disc = BodyInertial(p.mp, np.zeros(3), np.diag([p.mp * rb2 / 4.0, p.mp * rb2 / 4.0, p.mp * rb2 / 2.0]))
        platform = combine([disc, BodyInertial.point(p.payload)])
        moved = ()
    else:  # adams: spheres m1 at L1/2, m_elbow + m2 at the elbow, mp/3 + m2 at each platform joint
        r = ADAMS_SPHERE_RADIUS
        elbow_sphere = 0.4 * (p.m_elbow + p.m2) * r**2 * np.eye(3)
        arm = combine([BodyInertial.sphere(p.m1, elbow / 2.0), BodyInertial.point(p.m_elbow, elbow),
                       BodyInertial.rotor(elbow_sphere)])
        forearm = combine([BodyInertial.point(p.m2), BodyInertial.point(p.m2, tip)])
        joint_sphere = 0.4 * (p.mp / 3.0 + p.m2) * r**2 * np.eye(3)
        platform = combine([BodyInertial.point(p.mp / 3.0, joint) for joint in p.leg_array("RB")[:, None] * u]
                           + [BodyInertial.rotor(3.0 * joint_sphere), BodyInertial.point(p.payload)])
        moved = ((p.m2, "elbow"), (p.m2, "tip"))
    return MassPlacement(arm=arm, forearm=forearm, platform=platform, moved_to_forearm=moved)


def floored_inertia(inertia: np.ndarray) -> np.ndarray:
    """The inertia tensor (3, 3) [kg·m²] the MJCF writes: ``inertia`` with its small principal moments floored.

    A diagonal tensor is floored entry by entry (no eigen-decomposition, so no rounding).
    """
    inertia = 0.5 * (inertia + inertia.T)
    if np.count_nonzero(inertia - np.diag(np.diag(inertia))) == 0:
        moments, axes = np.diag(inertia).copy(), np.eye(3)
    else:
        moments, axes = np.linalg.eigh(inertia)
    floor = max(INERTIA_FLOOR * float(np.max(moments)), MIN_INERTIA)
    if np.all(moments >= floor):
        return inertia
    return axes @ np.diag(np.maximum(moments, floor)) @ axes.T


def _num(x: float) -> str:
    return repr(float(x))


def _vec(xs: Iterable[float]) -> str:
    return " ".join(_num(x) for x in xs)


_MASS_SOURCES = {"arm": "m1 + m_elbow", "forearm": "2·m2", "platform": "mp + payload"}
"""The parameters whose sum is each MJCF body's mass (every mass model)."""


def _inertial(body: BodyInertial, name: str, kind: str) -> str:
    if not body.mass > 0.0:
        source = _MASS_SOURCES[kind]
        raise InvalidParametersError(
            f"the MJCF body {name} would be massless ({source} = {body.mass} kg): MuJoCo needs a mass > 0 on every "
            f"moving body; make {source} positive", None, body.mass)
    tensor = floored_inertia(body.inertia)
    if np.count_nonzero(tensor - np.diag(np.diag(tensor))) == 0:
        return (f'<inertial pos="{_vec(body.com)}" mass="{_num(body.mass)}" '
                f'diaginertia="{_vec(np.diag(tensor))}"/>')
    full = (tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2])
    return f'<inertial pos="{_vec(body.com)}" mass="{_num(body.mass)}" fullinertia="{_vec(full)}"/>'


def mjcf_text(params: DeltaParams | None = None, mass_model: str = "lumped", *,
              timestep: float = DEFAULT_TIMESTEP) -> str:
    """The MJCF of ``params`` (default: the thesis robot) with the given mass model.

    Args:
        timestep: MuJoCo time step [s]; the equalities' ``solref`` time constant is 2·timestep.

    Raises:
        InvalidParametersError: unknown mass model, bad time step, or a body left without mass.
    """
    params = DeltaParams() if params is None else params
    check_mass_model(mass_model)
    timestep = as_real(timestep, "timestep", "s")
    if not (math.isfinite(timestep) and timestep > 0.0):
        raise InvalidParametersError(f"timestep must be > 0 s, got {timestep}", "timestep", timestep)
    bodies = body_inertials(params, mass_model)
    lines = [
        *_preamble(params, mass_model, timestep),
        "  <worldbody>",
        *_platform_body(params, bodies),
        *(line for i, phi in zip(LEGS, params.motor_azimuths, strict=True)
          for line in _leg_bodies(params, body_inertials(params, mass_model, i - 1), i, phi, timestep)),
        "  </worldbody>",
        *_actuators_and_closures(timestep),
        *_home_keyframe_lines(params),
        "</mujoco>",
    ]
    return "\n".join(lines) + "\n"


def _preamble(p: DeltaParams, mass_model: str, timestep: float) -> list[str]:
    """The XML declaration, the provenance comment, and the compiler, option and default elements."""
    return [
        "<?xml version=\"1.0\"?>",
        "<!-- Generated by delta_pin (delta_pin.export.mjcf) from DeltaParams; do not edit by hand. "
        f"mass_model={mass_model}. "
        "Joint and site names are the URDF's; every leg<i>_loop_a site is connected to leg<i>_loop_b. "
        "Masses the URDF puts at the elbow or platform joints may ride on the forearm here (same "
        "closed-loop dynamics); see the delta_pin.export.mjcf docstring. -->",
        f'<mujoco model="delta_{mass_model}">',
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f'  <option timestep="{_num(timestep)}" integrator="RK4" gravity="0 0 {_num(-p.g)}">',
        '    <flag contact="disable"/>',
        "  </option>",
        "  <default>",
        '    <geom contype="0" conaffinity="0" group="1"/>',
        '    <site size="0.015"/>',
        "  </default>",
    ]


def _platform_body(p: DeltaParams, bodies: MassPlacement) -> list[str]:
    """The base geom and the platform body: three slides, its inertial, its geom and the three sockets."""
    lines = [
        f'    <geom name="base" type="cylinder" size="{_num(p.RA + 0.04)} 0.01" pos="0 0 0.01" '
        'rgba="0.55 0.57 0.6 1"/>',
        '    <body name="platform">',
        # Workspace limits are recorded, not enforced: limit constraints would add forces.
        f'      <joint name="platform_x" type="slide" axis="1 0 0" range="{_num(p.x_min)} {_num(p.x_max)}" '
        'limited="false"/>',
        f'      <joint name="platform_y" type="slide" axis="0 1 0" range="{_num(p.y_min)} {_num(p.y_max)}" '
        'limited="false"/>',
        f'      <joint name="platform_z" type="slide" axis="0 0 1" range="{_num(p.z_min)} {_num(p.z_max)}" '
        'limited="false"/>',
        "      " + _inertial(bodies.platform, "platform", "platform"),
        f'      <geom name="platform" type="cylinder" size="{_num(p.RB + 0.02)} 0.01" rgba="0.15 0.4 0.8 1"/>',
    ]
    for i, phi, rb in zip(LEGS, p.motor_azimuths, p.leg_array("RB").tolist(), strict=True):
        socket = (rb * math.cos(phi), rb * math.sin(phi), 0.0)
        lines.append(f'      <site name="leg{i}_loop_b" pos="{_vec(socket)}"/>')
    lines.append("    </body>")
    return lines


def _motor_friction(p: DeltaParams, i: int, timestep: float) -> str:
    """Motor i's friction attributes (none without friction): ``damping`` b [N·m·s/rad] and ``frictionloss``
    c [N·m], MuJoCo's dry-friction constraint, as stiff as the closures (``solreffriction``/``solimpfriction``)."""
    b, c = p.viscous_friction[i - 1], p.coulomb_friction[i - 1]
    out = f' damping="{_num(b)}"' if b else ""
    if c:
        out += (f' frictionloss="{_num(c)}" solreffriction="{_num(SOLREF_TIMESTEPS * timestep)} 1" '
                f'solimpfriction="{_vec(SOLIMP)}"')
    return out


def _leg_bodies(p: DeltaParams, bodies: MassPlacement, i: int, phi: float, timestep: float) -> list[str]:
    """Leg i at azimuth φ [rad] with its own lengths: the arm on its motor hinge, the forearm on the two elbow
    hinges, the tip site."""
    beta_lo, beta_hi = 0.5 * math.pi - p.theta3_max, 0.5 * math.pi - p.theta3_min
    quat = (math.cos(phi / 2.0), 0.0, 0.0, math.sin(phi / 2.0))
    leg = p.legs[i - 1]
    return [
        f'    <body name="leg{i}_arm" pos="{_vec((leg.RA * math.cos(phi), leg.RA * math.sin(phi), 0.0))}" '
        f'quat="{_vec(quat)}">',
        f'      <joint name="leg{i}_motor" type="hinge" axis="0 1 0" armature="{_num(float(p.motor_inertias[i - 1]))}" '
        f'range="{_num(p.theta1_min)} {_num(p.theta1_max)}" limited="false"{_motor_friction(p, i, timestep)}/>',
        "      " + _inertial(bodies.arm, f"leg{i}_arm", "arm"),
        f'      <geom name="leg{i}_arm" type="capsule" size="0.02" fromto="0 0 0 {_num(leg.L1)} 0 0" '
        'rgba="0.93 0.46 0.1 1"/>',
        f'      <body name="leg{i}_forearm" pos="{_num(leg.L1)} 0 0">',
        f'        <joint name="leg{i}_elbow_a" type="hinge" axis="0 1 0" '
        f'range="{_num(p.theta2_min)} {_num(p.theta2_max)}" limited="false"/>',
        f'        <joint name="leg{i}_elbow_b" type="hinge" axis="0 0 1" range="{_num(beta_lo)} {_num(beta_hi)}" '
        'limited="false"/>',
        "        " + _inertial(bodies.forearm, f"leg{i}_forearm", "forearm"),
        f'        <geom name="leg{i}_forearm" type="capsule" size="0.012" fromto="0 0 0 {_num(leg.L2)} 0 0" '
        'rgba="0.75 0.78 0.82 1"/>',
        f'        <site name="leg{i}_loop_a" pos="{_num(leg.L2)} 0 0"/>',
        "      </body>",
        "    </body>",
    ]


def _actuators_and_closures(timestep: float) -> list[str]:
    """The three motors and the three loop closures (``connect`` equalities, stiff as MuJoCo allows)."""
    solref = f'{_num(SOLREF_TIMESTEPS * timestep)} 1'
    solimp = _vec(SOLIMP)
    return [
        "  <actuator>",
        *(f'    <motor name="motor{i}" joint="leg{i}_motor" gear="1"/>' for i in LEGS),
        "  </actuator>",
        "  <equality>",
        *(f'    <connect name="leg{i}_loop" site1="leg{i}_loop_a" site2="leg{i}_loop_b" solref="{solref}" '
          f'solimp="{solimp}"/>' for i in LEGS),
        "  </equality>",
    ]


def _home_keyframe_lines(p: DeltaParams) -> list[str]:
    """The ``home`` keyframe, or nothing when the centre of the workspace box is out of reach."""
    home = _home_keyframe(p)
    if home is None:
        return []
    return ["  <keyframe>", f'    <key name="home" qpos="{_vec(home)}"/>', "  </keyframe>"]


def qpos_order() -> list[str]:
    """Joint names in MuJoCo's qpos order for :func:`mjcf_text` (bodies in document order)."""
    return list(PLATFORM_JOINTS) + [f"leg{i}_{j}" for i in LEGS for j in LEG_JOINTS]


def _home_keyframe(params: DeltaParams) -> np.ndarray | None:
    """qpos of the assembled robot with the platform at the centre of the workspace box (None if unreachable)."""
    from ..kinematics import joint_motion

    centre = [0.5 * (params.x_min + params.x_max), 0.5 * (params.y_min + params.y_max),
              0.5 * (params.z_min + params.z_max)]
    try:
        motion = joint_motion(params, [centre])
    except DeltaPinError:
        return None
    return np.concatenate([motion.p[0], motion.q[0].reshape(-1)])
