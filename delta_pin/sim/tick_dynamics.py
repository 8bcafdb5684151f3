"""The closed-loop inverse dynamics of one measured motor state, in plain floats: a controller's tick.

A computed-torque controller needs, every tick, the motor torques τ = ID(θ, θ̇, θ̈*) of the delta
at the *measured* motor state (θ, θ̇) and a commanded motor acceleration θ̈*. The library's
vectorized path (:func:`~delta_pin.kinematics.forward_kinematics`, :func:`~delta_pin.kinematics.joint_motion`,
:func:`~delta_pin.dynamics.leg_solver.forces`) is built for thousands of samples; on one sample its
hundreds of numpy calls cost about a millisecond. :class:`TickDynamics` computes the same thing for
one sample in Python floats (no numpy call but the arrays for Pinocchio) and one ``pin.rnea``:

1. **forward kinematics**: the platform centre p on the three spheres |p − C_i| = L2 about
   C_i = E_i − RB·u_i, as the point p0 + t·n of the line the differences of the sphere equations
   leave (n = (C_2 − C_1) × (C_3 − C_1)) with the lower root of the remaining quadratic;
2. **joint state**: each forearm vector s_i = p − C_i gives the passive angles (ψ = θ1 + θ2 and β
   of :class:`~delta_pin.kinematics.JointMotion`); the closures s_i·(v − E′_i·θ̇_i) = 0 give the
   platform velocity v (a 3 × 3 system with rows s_i, by Cramer's rule) and their derivative
   s_i·(a − Ë_i) + |ṡ_i|² = 0 its acceleration a; then each leg's passive rates and accelerations in
   closed form from ṡ_i = L2·ḟ_i and s̈_i = L2·f̈_i in the leg frame (u_i, w_i, ẑ);
3. **rnea** of the open chains at those q, q̇, q̈ (one ``pin.rnea`` call, the only Pinocchio call);
4. **solve**: the motor torques from the rnea forces b, exploiting the delta's per-leg structure like
   :mod:`delta_pin.dynamics.leg_solver`; where that solves for the closure forces too, here they are
   projected out by virtual work, τ = Tᵀ·b with T the closed-form joint rates per unit motor rate
   (:meth:`TickDynamics.project`), a fifth of the operations.

**Per-leg geometry and friction.** Every step is written leg by leg, so each leg has its own L1_i, L2_i,
RA_i − RB_i and azimuth (the three spheres' radii then differ, which only adds (L2_1² − L2_j²)/2 to the
planes of step 1). The tick takes arm angles, like the rest of the library: the encoder offsets are the
caller's conversion (the loop's encoders read the arm, :mod:`delta_pin.sim.sampled_loop`). Motor friction
b·θ̇ + c·sign θ̇ is added at the rates the caller gives — for computed torque the *measured* rate estimate, as a
real drive's law would: from rest the estimate is zero and the Coulomb part is not compensated until the
motor has been seen to move (sign 0 = 0), and at rest (:meth:`TickDynamics.gravity`) it adds nothing.

Tests check it against the vectorized path (:func:`~delta_pin.dynamics.leg_solver.forces`) to 1e-12
of the peak torque on random states, geometries and mass models. The singularity tests are the
package's (:mod:`delta_pin.kinematics`'s tolerances): collinear sphere centres, spheres that do not
meet and a singular forearm system (det J_x) raise the package's errors, as does a forearm along its
shaft (cos β = 0, where the passive rates are undetermined; far outside any workspace).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..errors import SingularConfigurationError, UnreachableError, format_point
from ..kinematics import COLLINEAR_TOL, DET_JX_TOL
from ..pinocchio_model import DeltaModel

_COS_BETA_TOL = 1e-12
"""|cos β| ≤ this is a forearm along its shaft: its passive rates are undetermined (far outside any workspace)."""


class TickDynamics:
    """τ = ID(θ, θ̇, θ̈) (+ the motors' friction at θ̇) of one motor state for a
    :class:`~delta_pin.pinocchio_model.DeltaModel`, in plain floats.

    Not thread-safe: one object per controller (it keeps the arrays it hands to Pinocchio and the
    Pinocchio ``Data`` of the thread that made it).

    Attributes:
        model: the Pinocchio model of the delta (the controller's robot and mass model).
        q, v, a: (nq,) the open-chain state of the last :meth:`state` call (Pinocchio's order).
        p: the platform position (x, y, z) [m] of the last call.
    """

    def __init__(self, model: DeltaModel):
        prm = model.params
        self.model = model
        self._pin_model = model.model
        self._data = model.model.createData()
        self.L1, self.L2, self.RA, self.RB = float(prm.L1), float(prm.L2), float(prm.RA), float(prm.RB)
        # each leg's own L1_i, L2_i and RA_i − RB_i (the scalars for a symmetric robot: the same floats)
        l1, l2, ra, rb = (prm.leg_array(name).tolist() for name in ("L1", "L2", "RA", "RB"))
        self._l1, self._l2 = [float(v) for v in l1], [float(v) for v in l2]
        self._rho0 = [float(a) - float(b) for a, b in zip(ra, rb, strict=True)]
        # u_i = (cos φ_i, sin φ_i, 0), w_i = (−sin φ_i, cos φ_i, 0)
        self._axes = [(math.cos(float(phi)), math.sin(float(phi))) for phi in prm.motor_azimuths]
        # motor friction b·θ̇ + c·sign θ̇ at the rates the controller gives (its measured estimate), or None
        self._friction = (list(map(float, prm.viscous_friction)), list(map(float, prm.coulomb_friction))) \
            if any(prm.viscous_friction) or any(prm.coulomb_friction) else None
        # the order :meth:`state` writes (legs' motor, elbow_a, elbow_b, then the platform's x, y, z) in
        # Pinocchio's configuration vector: the URDF's order today, a permutation otherwise
        natural = [int(i) for i in model.leg_q.ravel()] + [int(i) for i in model.platform_q]
        self._perm = None if natural == list(range(model.nq)) else np.argsort(natural)
        self._motor = [int(i) for i in model.leg_q[:, 0]]
        self._elbows = [(int(j2), int(j3)) for _, j2, j3 in model.leg_q]
        self._platform = [int(i) for i in model.platform_q]
        n = model.nq
        self.q, self.v, self.a = np.zeros(n), np.zeros(n), np.zeros(n)
        self.p = (0.0, 0.0, 0.0)
        # per leg of the last state: (cos φ, sin φ) of its axis, cos θ1, sin θ1, L2·cos β, cos ψ, sin ψ
        self._legs: list[tuple[float, float, float, float, float, float, float]] = []
        self._jac: list[tuple[float, float, float]] = []  # the platform velocity per unit rate of each motor

    # ------------------------------------------------------------------ the whole tick
    def torque(self, theta: list[float], theta_dot: list[float], theta_ddot: list[float]) -> list[float]:
        """Motor torques τ (3,) [N·m] for motor angles θ [rad], rates θ̇ [rad/s], accelerations θ̈ [rad/s²], with the
        motors' friction b·θ̇ + c·sign θ̇ at these rates.

        Raises:
            UnreachableError, SingularConfigurationError: see the module docstring.
        """
        self.state(theta, theta_dot, theta_ddot)
        tau = self.project(self.rnea())
        if self._friction is None:
            return tau
        visc, coul = self._friction
        return [t + b * w + (c if w > 0.0 else -c if w < 0.0 else 0.0)
                for t, b, c, w in zip(tau, visc, coul, theta_dot, strict=True)]

    def gravity(self, theta: list[float]) -> list[float]:
        """The holding torques τ_g(θ) (3,) [N·m] at rest: ID(θ, 0, 0)."""
        zero = [0.0, 0.0, 0.0]
        return self.torque(theta, zero, zero)

    def rnea(self) -> np.ndarray:
        """The open chains' generalized forces (nq,) at the last :meth:`state` (one ``pin.rnea``)."""
        return pin.rnea(self._pin_model, self._data, self.q, self.v, self.a)

    # ------------------------------------------------------------------ kinematics
    def forward(self, theta: list[float]) -> tuple[float, float, float]:
        """The platform centre (x, y, z) [m] of motor angles θ [rad] (the three-sphere intersection below)."""
        L2 = self.L2
        c = []
        for (cu, su), l1, rho0, th in zip(self._axes, self._l1, self._rho0, theta, strict=True):
            rho = rho0 + l1 * math.cos(th)
            c.append((rho * cu, rho * su, -l1 * math.sin(th)))
        (x1, y1, z1), (x2, y2, z2), (x3, y3, z3) = c
        ax, ay, az = x2 - x1, y2 - y1, z2 - z1  # d12
        bx, by, bz = x3 - x1, y3 - y1, z3 - z1  # d13
        nx, ny, nz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx  # n = d12 × d13
        nn = nx * nx + ny * ny + nz * nz
        d12 = math.sqrt(ax * ax + ay * ay + az * az)
        # |n| = |d12|·(distance of C3 from the line C1C2): the kinematics' collinearity test
        spread = math.sqrt(nn) / d12 if d12 > 0.0 else 0.0
        if not spread > COLLINEAR_TOL * L2:
            raise SingularConfigurationError(
                f"motor angles {format_point(theta)} rad put the three sphere centres on a line; forward kinematics "
                f"is singular (the third centre is {spread:.3g} m from the line of the others, limit "
                f"{COLLINEAR_TOL * L2:.3g} m)", None, spread)
        r1 = x1 * x1 + y1 * y1 + z1 * z1
        # the radii's squares differ for unequal forearms (exactly 0.0 for equal ones)
        l2a, l2b, l2c = self._l2
        k2 = 0.5 * (x2 * x2 + y2 * y2 + z2 * z2 - r1 + (l2a * l2a - l2b * l2b))  # p·d12 = k2 (sphere 2 − sphere 1)
        k3 = 0.5 * (x3 * x3 + y3 * y3 + z3 * z3 - r1 + (l2a * l2a - l2c * l2c))  # p·d13 = k3
        # p0 = (k2·(d13 × n) + k3·(n × d12))/|n|²: on both planes and ⊥ n
        px = (k2 * (by * nz - bz * ny) + k3 * (ny * az - nz * ay)) / nn
        py = (k2 * (bz * nx - bx * nz) + k3 * (nz * ax - nx * az)) / nn
        pz = (k2 * (bx * ny - by * nx) + k3 * (nx * ay - ny * ax)) / nn
        qx, qy, qz = px - x1, py - y1, pz - z1
        qn = qx * nx + qy * ny + qz * nz
        disc = qn * qn - nn * (qx * qx + qy * qy + qz * qz - l2a * l2a)
        if disc < 0.0:
            radii = f"{L2}" if l2a == l2b == l2c else ", ".join(f"{r:.6g}" for r in self._l2)
            raise UnreachableError(f"motor angles {format_point(theta)} rad cannot close the loops: the forearm "
                                   f"spheres (radius {radii} m) do not meet", np.asarray(theta, dtype=float))
        root = math.sqrt(disc)
        t = (-qn - root) / nn if nz > 0.0 else (-qn + root) / nn  # the lower intersection
        return px + t * nx, py + t * ny, pz + t * nz

    def state(self, theta: list[float], theta_dot: list[float], theta_ddot: list[float]) -> None:
        """Fill :attr:`q`, :attr:`v`, :attr:`a` (the open chains' closure-consistent state) for a motor state."""
        cos, sin, atan2, sqrt = math.cos, math.sin, math.atan2, math.sqrt
        l1s, l2s = self._l1, self._l2
        px, py, pz = self.forward(theta)
        self.p = (px, py, pz)
        # per leg, world axes: s = p − C (C = E − RB·u); h = s·E′ and k = s·E″ (E′ = L1·g′(θ1), E″ = −L1·g(θ1))
        legs = []
        for (cu, su), L1, rho0, th in zip(self._axes, l1s, self._rho0, theta, strict=True):
            c1, s1 = cos(th), sin(th)
            rho = rho0 + L1 * c1
            sx, sy, sz = px - rho * cu, py - rho * su, pz + L1 * s1
            s_u = sx * cu + sy * su
            legs.append((sx, sy, sz, s_u, c1, s1, -L1 * (s_u * s1 + sz * c1), -L1 * (s_u * c1 - sz * s1)))
        leg_a, leg_b, leg_c = legs
        ax_, ay_, az_ = leg_a[0], leg_a[1], leg_a[2]
        bx, by, bz = leg_b[0], leg_b[1], leg_b[2]
        cx, cy, cz = leg_c[0], leg_c[1], leg_c[2]
        # the rows s_i: A⁻¹ has the columns (s_j × s_k)/det
        r0x, r0y, r0z = by * cz - bz * cy, bz * cx - bx * cz, bx * cy - by * cx
        r1x, r1y, r1z = cy * az_ - cz * ay_, cz * ax_ - cx * az_, cx * ay_ - cy * ax_
        r2x, r2y, r2z = ay_ * bz - az_ * by, az_ * bx - ax_ * bz, ax_ * by - ay_ * bx
        det = ax_ * r0x + ay_ * r0y + az_ * r0z
        l2_cubed = l2s[0] * l2s[1] * l2s[2]  # the rows s_i have lengths L2_i: det J_x = det/(L2_1·L2_2·L2_3)
        if not abs(det) > DET_JX_TOL * l2_cubed:
            raise SingularConfigurationError(f"J_x is singular at motor angles {format_point(theta)} rad (det J_x = "
                                             f"{det / l2_cubed:.3g}, |det J_x| ≤ {DET_JX_TOL:.3g})", None,
                                             det / l2_cubed)
        ha, hb, hc = leg_a[6], leg_b[6], leg_c[6]
        h0, h1, h2 = ha * theta_dot[0], hb * theta_dot[1], hc * theta_dot[2]
        vx = (h0 * r0x + h1 * r1x + h2 * r2x) / det
        vy = (h0 * r0y + h1 * r1y + h2 * r2y) / det
        vz = (h0 * r0z + h1 * r1z + h2 * r2z) / det
        # ṡ = v − E′·θ̇; the closures' second derivative s·a = h·θ̈ + k·θ̇² − |ṡ|²
        sdot, rhs = [], []
        for (cu, su), L1, (_, _, _, _, c1, s1, h, k), td, tdd in zip(self._axes, l1s, legs, theta_dot, theta_ddot,
                                                                       strict=True):
            e1u = L1 * s1 * td  # −E′·θ̇ along u and z: L1·θ̇·(sθ, cθ)
            dx, dy, dz = vx + e1u * cu, vy + e1u * su, vz + L1 * c1 * td
            sdot.append((dx, dy, dz))
            rhs.append(h * tdd + k * td * td - (dx * dx + dy * dy + dz * dz))
        h0, h1, h2 = rhs
        ax = (h0 * r0x + h1 * r1x + h2 * r2x) / det
        ay = (h0 * r0y + h1 * r1y + h2 * r2y) / det
        az = (h0 * r0z + h1 * r1z + h2 * r2z) / det
        qs: list[float] = []
        vs: list[float] = []
        as_: list[float] = []
        cols = []
        for i, ((cu, su), L1, L2, (sx, sy, sz, s_u, c1, s1, _, _), (dx, dy, dz), th, td, tdd) in enumerate(
                zip(self._axes, l1s, l2s, legs, sdot, theta, theta_dot, theta_ddot, strict=True)):
            inv_l2 = 1.0 / L2
            s_w = sy * cu - sx * su
            inv = 1.0 / sqrt(s_u * s_u + s_w * s_w + sz * sz)
            fu, sb, fd = s_u * inv, s_w * inv, -sz * inv  # the unit forearm vector (leg frame u, w, −z); sin β = f·w
            cb = sqrt(fu * fu + fd * fd)  # cos β ≥ 0
            if not cb > _COS_BETA_TOL:
                raise SingularConfigurationError(f"leg {i + 1}'s forearm lies along its shaft at motor angles "
                                                 f"{format_point(theta)} rad (cos β = {cb:.3g})", None, cb)
            inv_cb = 1.0 / cb
            cp, sp = fu * inv_cb, fd * inv_cb  # ψ = atan2(f·d, f·u)
            # leg frame: ṡ = L2·(ψ̇·cβ·g′(ψ) + β̇·(−sβ·g(ψ) + cβ·w)), g = (cψ, 0, −sψ), g′ = (−sψ, 0, −cψ)
            inv_l2cb = inv_cb * inv_l2
            psid = -((dx * cu + dy * su) * sp + dz * cp) * inv_l2cb
            bd = (dy * cu - dx * su) * inv_l2cb
            # s̈ = a − Ë, Ë = E″·θ̇² + E′·θ̈ (leg frame E′ = L1·(−sθ, 0, −cθ), E″ = L1·(−cθ, 0, sθ)), and
            # R = s̈/L2 − drift with drift = −cβ·g·(ψ̇² + β̇²) − 2sβ·ψ̇β̇·g′ − sβ·β̇²·w (cβ·g = (f_u, 0, −f_d))
            td2 = td * td
            w2, pb2 = psid * psid + bd * bd, 2.0 * sb * psid * bd
            ru = (ax * cu + ay * su + L1 * (c1 * td2 + s1 * tdd)) * inv_l2 + fu * w2 - pb2 * sp
            rw = (ay * cu - ax * su) * inv_l2 + sb * bd * bd
            rz = (az - L1 * (s1 * td2 - c1 * tdd)) * inv_l2 - fd * w2 - pb2 * cp
            qs += (th, atan2(fd, fu) - th, atan2(sb, cb))
            vs += (td, psid - td, bd)
            as_ += (tdd, -(ru * sp + rz * cp) * inv_cb - tdd, rw * inv_cb)
            cols.append((cu, su, c1, s1, L2 * cb, cp, sp))
        qs += (px, py, pz)
        vs += (vx, vy, vz)
        as_ += (ax, ay, az)
        n = len(qs)
        qva = np.array(qs + vs + as_)  # one conversion for the three (views of it)
        q, v, a = qva[:n], qva[n:2 * n], qva[2 * n:]
        if self._perm is not None:
            q, v, a = q[self._perm], v[self._perm], a[self._perm]
        self.q, self.v, self.a = q, v, a
        self._legs = cols
        # the platform velocity per unit motor rate, J_k = h_k·(k-th column of J_x⁻¹ scaled): for :meth:`project`
        ha, hb, hc = ha / det, hb / det, hc / det
        self._jac = [(ha * r0x, ha * r0y, ha * r0z), (hb * r1x, hb * r1y, hb * r1z), (hc * r2x, hc * r2y, hc * r2z)]

    # ------------------------------------------------------------------ the torques
    def project(self, b: np.ndarray) -> list[float]:
        """Motor torques (3,) [N·m] from the open chains' forces ``b`` (nq,) at the last :meth:`state`.

        By virtual work: the closure forces do no work on any closure-consistent motion, so
        τ·θ̇ = b·q̇ for every q̇ = T·θ̇, i.e. τ = Tᵀ·b with T (nq × 3) the joint rates per unit motor
        rate. T's columns are closed-form leg by leg: motor k moves the platform by J_k (the columns
        of J_x⁻¹·J_θ) and each leg's passive joints by ψ̇_i = −(ṡ_u·sψ + ṡ_z·cψ)/(L2·cβ),
        β̇_i = ṡ_w/(L2·cβ) with ṡ_i = J_k − δ_ik·E′_i. Collecting the passive terms of leg i into one
        vector G_i (leg frame (−sψ·b_θ2, b_β, −cψ·b_θ2)/(L2·cβ)):

            τ_k = b_θ1,k − b_θ2,k + J_k·(b_platform + Σ_i G_i) − E′_k·G_k.

        The same torques as :func:`delta_pin.dynamics.leg_solver.forces` (which solves for the closure
        forces λ as well; a test checks they agree to 1e-12 of the peak), in about a fifth of the
        operations: the closure forces are not needed here.
        """
        bl = b.tolist()
        gx, gy, gz = bl[self._platform[0]], bl[self._platform[1]], bl[self._platform[2]]
        own = []
        for (cu, su, c1, s1, l2cb, cp, sp), (j2, j3), L1 in zip(self._legs, self._elbows, self._l1, strict=True):
            ba = bl[j2] / l2cb
            g_u, g_w, g_z = -sp * ba, bl[j3] / l2cb, -cp * ba
            gx += g_u * cu - g_w * su
            gy += g_u * su + g_w * cu
            gz += g_z
            own.append(bl[j2] - L1 * (s1 * g_u + c1 * g_z))  # b_θ2 + E′·G (E′ = −L1·(sθ, 0, cθ) in the leg frame)
        return [bl[j1] - own_k + jx * gx + jy * gy + jz * gz
                for j1, own_k, (jx, jy, jz) in zip(self._motor, own, self._jac, strict=True)]
