"""Any serial chain of revolute and prismatic joints: recursive Newton–Euler, compiled.

One compiled model serves every serial robot with the same number of joints n: the robot's
kinematics live in the model's scratch (``aux``, written once per run from a
:class:`robtrack.chain.Chain`), its inertial parameters in θ. So a new robot costs no compile,
and a new n one compile of each kernel variant.

Conventions (pinocchio's and Featherstone's). Joint j's body frame B_j sits in its parent's frame
B_{j−1} (B_0 the base) at the fixed placement (E_j, r_j) followed by the joint's motion about or
along the unit ``axis`` (in the joint frame): a point x of B_j is at E_j Rot(axis, q_j) x + r_j
(revolute) or E_j (x + axis q_j) + r_j (prismatic) in B_{j−1}. Spatial vectors are [angular;
linear], in body coordinates, linear parts at the body frame's origin. Gravity is the base's
acceleration −g. The parameters of link j, θ_j = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz,
I_yz, I_zz, I_a] (11 per joint), are its mass [kg], first moment [kg·m] and rotational inertia
about B_j's origin in B_j [kg·m²] (pinocchio's ``toDynamicParameters`` order), then the armature
(rotor inertia reflected through the gearing) I_a [kg·m²] that adds I_a q̈_j to joint j's torque.

With these, W(q, q̇, q̈) θ = M(q) q̈ + C(q, q̇) q̇ + G(q) holds exactly; C is the Christoffel
form, so Ṁ − 2C is skew-symmetric.

Layout of ``aux`` (offsets from ``aux``; see :func:`aux_size`): q the kinematics were computed at
(NaN: none), then per joint the constants E (9, row-major), r (3), axis (3), kind (1: 0 revolute,
1 prismatic), then gravity g in the base frame (3) [m/s²], then per joint the cached placement
of B_j in B_{j−1} (rotation R (9), position p (3)), then per joint the spatial velocity,
acceleration and force (6 each) and a few 6-vectors of work space.
"""

from __future__ import annotations

import math

from robtrack.compiled._ccall import call3, call4, call6
from robtrack.compiled._jit import jit
from robtrack.models._shared import sign

# the layout of aux, shared with robtrack.chain (re-exported: this model's API)
from robtrack.models.chain_aux import (  # noqa: F401
    _A,
    _F,
    _KINEMATICS,
    _REGRESSOR_ROW,
    _TRIG,
    _V,
    _VECTORS,
    _WORK,
    AUX_FIXED,
    AUX_PER_JOINT,
    CODE_BIAS_SUBTRACT,
    CODE_CORIOLIS,
    CODE_GRAVITY,
    CODE_INERTIA,
    CODE_PROJECTION,
    CODE_REGRESSOR,
    CODE_SLOTS,
    CONSTANTS_PER_JOINT,
    PARAMETERS_PER_JOINT,
    aux_size,
    code_start,
)


@jit
def _offsets(aux, n):
    """(constants, gravity, kinematics, work, base) offsets in w."""
    constants = aux + n
    gravity_at = constants + CONSTANTS_PER_JOINT * n
    kinematics = gravity_at + 3
    work = kinematics + _KINEMATICS * n
    base = work + _WORK * n
    return constants, gravity_at, kinematics, work, base


@jit
def _vectors(aux, n):
    """Offsets of the n-vectors in aux: a rate, the joint torques, two more rates."""
    _, _, _, _, base = _offsets(aux, n)
    rate = base + 12 + 6
    return rate, rate + n, rate + 2 * n, rate + 3 * n


@jit
def code_offsets(aux, n):
    """Offsets in aux of the generated code's addresses (:data:`CODE_SLOTS`), the q its
    trigonometry was computed at (n; NaN: none) and the trigonometry (2n: sin q_j, cos q_j, or
    q_j, 0)."""
    _, _, _, last = _vectors(aux, n)
    addresses = last + n
    return addresses, addresses + CODE_SLOTS, addresses + CODE_SLOTS + n


@jit
def _code(w, n, aux, function):
    """The address of the generated ``function`` (0.0: none; NaN in a hand-written model's
    scratch fails the test too)."""
    addresses, _, _ = code_offsets(aux, n)
    address = w[addresses + function]
    return address if address > 0.0 else 0.0


# The chain's generated C (robtrack.compiled.chain_code), one function each: the kernel's variant
# for the
# model's generated id calls these directly (robtrack.models.ModelSpec.generated_id), so it holds
# no generic Newton–Euler code; the functions below them call them when aux holds an address.


@jit
def inertia_generated(w, q, theta, out, n, aux):
    """:func:`inertia` by the chain's generated code, whose address aux must hold."""
    addresses, _, _ = code_offsets(aux, n)
    call3(w[addresses + CODE_INERTIA], w, _trigonometry(w, q, n, aux), theta, out)


@jit
def gravity_generated(w, q, theta, out, n, aux):
    """:func:`gravity` by the chain's generated code."""
    addresses, _, _ = code_offsets(aux, n)
    call3(w[addresses + CODE_GRAVITY], w, _trigonometry(w, q, n, aux), theta, out)


@jit
def coriolis_subtract_generated(w, q, dq, theta, cor, rhs, n, aux):
    """:func:`coriolis_subtract` by the chain's generated code."""
    addresses, _, _ = code_offsets(aux, n)
    call4(w[addresses + CODE_BIAS_SUBTRACT], w, _trigonometry(w, q, n, aux), dq, theta, rhs)


@jit
def regressor_projection_generated(w, q, dq, ddq, y, g, u, W, n, m, aux):
    """:func:`regressor_projection` by the chain's generated code (its rigid-body part; the
    friction part is added here)."""
    addresses, _, _ = code_offsets(aux, n)
    _friction_projection(w, dq, y, g, u, n, m, False)
    call6(w[addresses + CODE_PROJECTION], w, _trigonometry(w, q, n, aux), dq, ddq, y, g, u)
    _friction_projection(w, dq, y, g, u, n, m, True)


@jit
def coriolis_generated(w, q, dq, theta, out, n, aux):
    """:func:`coriolis` by the chain's generated code."""
    addresses, _, _ = code_offsets(aux, n)
    call4(w[addresses + CODE_CORIOLIS], w, _trigonometry(w, q, n, aux), dq, theta, out)


@jit
def regressor_generated(w, q, dq, ddq, out, n, row_stride, aux):
    """:func:`regressor` by the chain's generated code, which writes rows of the full
    regressor's length (11 n + 3 n) only."""
    if row_stride != _REGRESSOR_ROW * n:
        # the generated regressor writes rows of the full regressor's length only (the kernel's
        # one caller, full_regressor, passes it): any other stride gets NaN, which the kernel
        # stops on as non-finite
        for k in range(n * row_stride):
            w[out + k] = math.nan
        return
    addresses, _, _ = code_offsets(aux, n)
    call4(w[addresses + CODE_REGRESSOR], w, _trigonometry(w, q, n, aux), dq, ddq, out)


@jit
def _trigonometry(w, q, n, aux):
    """The offset of [sin q_j, cos q_j] (revolute) or [q_j, 0] (prismatic) per joint, the
    generated code's view of q, recomputed only when q changes."""
    constants = aux + n
    _, cached, trig = code_offsets(aux, n)
    same = True
    for j in range(n):
        if w[cached + j] != w[q + j]:
            same = False
    if same:
        return trig
    for j in range(n):
        qj = w[q + j]
        w[cached + j] = qj
        if w[constants + CONSTANTS_PER_JOINT * j + 15] == 0.0:
            w[trig + 2 * j] = math.sin(qj)
            w[trig + 2 * j + 1] = math.cos(qj)
        else:
            w[trig + 2 * j] = qj
            w[trig + 2 * j + 1] = 0.0
    return trig


@jit
def _kinematics(w, q, n, aux):
    """Each body's placement in its parent at q, recomputed only when q changes (M, the bias
    torques and the controller's regressor are evaluated at one q per right-hand side)."""
    constants, _, kinematics, _, _ = _offsets(aux, n)
    same = True
    for j in range(n):
        if w[aux + j] != w[q + j]:
            same = False
    if same:
        return
    for j in range(n):
        c = constants + CONSTANTS_PER_JOINT * j
        k = kinematics + _KINEMATICS * j
        ax, ay, az = w[c + 12], w[c + 13], w[c + 14]
        qj = w[q + j]
        w[aux + j] = qj
        if w[c + 15] == 0.0:  # revolute: R = E Rot(axis, q) (Rodrigues), p = r
            sq, cq = math.sin(qj), math.cos(qj)
            vq = 1.0 - cq
            r00, r01, r02 = cq + ax * ax * vq, ax * ay * vq - az * sq, ax * az * vq + ay * sq
            r10, r11, r12 = ay * ax * vq + az * sq, cq + ay * ay * vq, ay * az * vq - ax * sq
            r20, r21, r22 = az * ax * vq - ay * sq, az * ay * vq + ax * sq, cq + az * az * vq
            for row in range(3):
                e0, e1, e2 = w[c + 3 * row], w[c + 3 * row + 1], w[c + 3 * row + 2]
                w[k + 3 * row] = e0 * r00 + e1 * r10 + e2 * r20
                w[k + 3 * row + 1] = e0 * r01 + e1 * r11 + e2 * r21
                w[k + 3 * row + 2] = e0 * r02 + e1 * r12 + e2 * r22
                w[k + 9 + row] = w[c + 9 + row]
        else:  # prismatic: R = E, p = r + E axis q
            for row in range(3):
                e = c + 3 * row
                w[k + 3 * row] = w[e]
                w[k + 3 * row + 1] = w[e + 1]
                w[k + 3 * row + 2] = w[e + 2]
                w[k + 9 + row] = w[c + 9 + row] + qj * (w[e] * ax + w[e + 1] * ay + w[e + 2] * az)


@jit
def _to_child(w, k, src, dst):
    """The motion vector at w[src] (parent coordinates) in the child's coordinates at w[dst]
    (may alias): ω' = Rᵀ ω, v' = Rᵀ (v + ω × p)."""
    wx, wy, wz = w[src], w[src + 1], w[src + 2]
    px, py, pz = w[k + 9], w[k + 10], w[k + 11]
    vx = w[src + 3] + wy * pz - wz * py
    vy = w[src + 4] + wz * px - wx * pz
    vz = w[src + 5] + wx * py - wy * px
    for col in range(3):
        r0, r1, r2 = w[k + col], w[k + 3 + col], w[k + 6 + col]
        w[dst + col] = r0 * wx + r1 * wy + r2 * wz
        w[dst + 3 + col] = r0 * vx + r1 * vy + r2 * vz


@jit
def _add_to_parent(w, k, f, parent):
    """The child's force at w[f] added to its parent's at w[parent]: n_p += R n + p × R f,
    f_p += R f."""
    px, py, pz = w[k + 9], w[k + 10], w[k + 11]
    rfx = w[k] * w[f + 3] + w[k + 1] * w[f + 4] + w[k + 2] * w[f + 5]
    rfy = w[k + 3] * w[f + 3] + w[k + 4] * w[f + 4] + w[k + 5] * w[f + 5]
    rfz = w[k + 6] * w[f + 3] + w[k + 7] * w[f + 4] + w[k + 8] * w[f + 5]
    w[parent] += w[k] * w[f] + w[k + 1] * w[f + 1] + w[k + 2] * w[f + 2] + py * rfz - pz * rfy
    w[parent + 1] += (
        w[k + 3] * w[f] + w[k + 4] * w[f + 1] + w[k + 5] * w[f + 2] + pz * rfx - px * rfz
    )
    w[parent + 2] += (
        w[k + 6] * w[f] + w[k + 7] * w[f + 1] + w[k + 8] * w[f + 2] + px * rfy - py * rfx
    )
    w[parent + 3] += rfx
    w[parent + 4] += rfy
    w[parent + 5] += rfz


@jit
def _forward(w, dq, ddq, n, aux, with_velocity, with_gravity, first):
    """Spatial velocity and acceleration of every body from ``first`` on, for joint rates q̇ at
    w[dq] (0 without ``with_velocity``) and q̈ at w[ddq]; the bodies before ``first`` are at
    rest (only with ``first`` > 0, which needs q̇ = 0 and no gravity)."""
    constants, gravity_at, kinematics, work, base = _offsets(aux, n)
    for i in range(12):
        w[base + i] = 0.0
    if with_gravity:  # the base accelerates at −g: gravity without a force per body
        for i in range(3):
            w[base + 9 + i] = -w[gravity_at + i]
    for j in range(first, n):
        c = constants + CONSTANTS_PER_JOINT * j
        k = kinematics + _KINEMATICS * j
        v = work + _WORK * j
        a = v + _A
        parent = base if j == first else v - _WORK
        _to_child(w, k, parent + _V, v)
        _to_child(w, k, parent + _A, a)
        # the joint's motion S = [axis; 0] (revolute) or [0; axis] (prismatic)
        at = 0 if w[c + 15] == 0.0 else 3
        rate = w[dq + j] if with_velocity else 0.0
        acceleration = w[ddq + j]
        sx, sy, sz = w[c + 12], w[c + 13], w[c + 14]
        w[v + at] += sx * rate
        w[v + at + 1] += sy * rate
        w[v + at + 2] += sz * rate
        w[a + at] += sx * acceleration
        w[a + at + 1] += sy * acceleration
        w[a + at + 2] += sz * acceleration
        if with_velocity:
            # a += v × S q̇ = [ω × s_ang; ω × s_lin + v_lin × s_ang] q̇
            sx, sy, sz = sx * rate, sy * rate, sz * rate
            wx, wy, wz = w[v], w[v + 1], w[v + 2]
            w[a + at] += wy * sz - wz * sy
            w[a + at + 1] += wz * sx - wx * sz
            w[a + at + 2] += wx * sy - wy * sx
            if at == 0:
                vx, vy, vz = w[v + 3], w[v + 4], w[v + 5]
                w[a + 3] += vy * sz - vz * sy
                w[a + 4] += vz * sx - vx * sz
                w[a + 5] += vx * sy - vy * sx


@jit
def _body_forces(w, theta, n, aux, with_velocity, first):
    """f_j = I_j a_j + v_j ×* I_j v_j of the bodies from ``first`` on (those before get none):
    n = Ī ω̇ + ω × Īω + h × A and f = m A + ω̇ × h + ω × (ω × h), with A = a + ω × v the
    classical acceleration of the frame's origin and h = m c."""
    _, _, _, work, _ = _offsets(aux, n)
    for j in range(first):
        for i in range(6):
            w[work + _WORK * j + _F + i] = 0.0
    for j in range(first, n):
        v = work + _WORK * j
        a, f = v + _A, v + _F
        t = theta + PARAMETERS_PER_JOINT * j
        mass, hx, hy, hz = w[t], w[t + 1], w[t + 2], w[t + 3]
        ixx, ixy, iyy, ixz, iyz, izz = w[t + 4], w[t + 5], w[t + 6], w[t + 7], w[t + 8], w[t + 9]
        dwx, dwy, dwz = w[a], w[a + 1], w[a + 2]
        bx, by, bz = w[a + 3], w[a + 4], w[a + 5]
        nx = ixx * dwx + ixy * dwy + ixz * dwz
        ny = ixy * dwx + iyy * dwy + iyz * dwz
        nz = ixz * dwx + iyz * dwy + izz * dwz
        fx = dwy * hz - dwz * hy
        fy = dwz * hx - dwx * hz
        fz = dwx * hy - dwy * hx
        if with_velocity:
            wx, wy, wz = w[v], w[v + 1], w[v + 2]
            bx += wy * w[v + 5] - wz * w[v + 4]
            by += wz * w[v + 3] - wx * w[v + 5]
            bz += wx * w[v + 4] - wy * w[v + 3]
            lx = ixx * wx + ixy * wy + ixz * wz
            ly = ixy * wx + iyy * wy + iyz * wz
            lz = ixz * wx + iyz * wy + izz * wz
            nx += wy * lz - wz * ly
            ny += wz * lx - wx * lz
            nz += wx * ly - wy * lx
            cx, cy, cz = wy * hz - wz * hy, wz * hx - wx * hz, wx * hy - wy * hx  # ω × h
            fx += wy * cz - wz * cy
            fy += wz * cx - wx * cz
            fz += wx * cy - wy * cx
        w[f] = nx + hy * bz - hz * by
        w[f + 1] = ny + hz * bx - hx * bz
        w[f + 2] = nz + hx * by - hy * bx
        w[f + 3] = fx + mass * bx
        w[f + 4] = fy + mass * by
        w[f + 5] = fz + mass * bz


@jit
def _backward(w, ddq, theta, n, aux):
    """τ_j = S_jᵀ f_j + I_a q̈_j into the torque vector, every body's force carried into its
    parent's on the way to the base."""
    constants, _, kinematics, work, _ = _offsets(aux, n)
    _, torque, _, _ = _vectors(aux, n)
    for j in range(n - 1, -1, -1):
        c = constants + CONSTANTS_PER_JOINT * j
        f = work + _WORK * j + _F
        at = 0 if w[c + 15] == 0.0 else 3
        w[torque + j] = (
            w[c + 12] * w[f + at] + w[c + 13] * w[f + at + 1] + w[c + 14] * w[f + at + 2]
            + w[theta + PARAMETERS_PER_JOINT * j + 10] * w[ddq + j]
        )  # fmt: skip
        if j > 0:
            _add_to_parent(w, kinematics + _KINEMATICS * j, f, f - _WORK)


@jit
def _inverse_dynamics(w, q, dq, ddq, theta, n, aux, with_velocity, with_gravity, first):
    """M q̈ + C q̇ + G into the torque vector (:func:`_vectors`) by recursive Newton–Euler
    (q̇ = 0 without ``with_velocity``, G = 0 without ``with_gravity``)."""
    _kinematics(w, q, n, aux)
    _forward(w, dq, ddq, n, aux, with_velocity, with_gravity, first)
    _body_forces(w, theta, n, aux, with_velocity, first)
    _backward(w, ddq, theta, n, aux)


@jit
def _force_to_parent(w, k, src, dst):
    """The force at w[src] (child coordinates) as its parent sees it, into w[dst] (may alias):
    n_p = R n + p × R f, f_p = R f."""
    px, py, pz = w[k + 9], w[k + 10], w[k + 11]
    nx, ny, nz = w[src], w[src + 1], w[src + 2]
    fx, fy, fz = w[src + 3], w[src + 4], w[src + 5]
    rfx = w[k] * fx + w[k + 1] * fy + w[k + 2] * fz
    rfy = w[k + 3] * fx + w[k + 4] * fy + w[k + 5] * fz
    rfz = w[k + 6] * fx + w[k + 7] * fy + w[k + 8] * fz
    w[dst] = w[k] * nx + w[k + 1] * ny + w[k + 2] * nz + py * rfz - pz * rfy
    w[dst + 1] = w[k + 3] * nx + w[k + 4] * ny + w[k + 5] * nz + pz * rfx - px * rfz
    w[dst + 2] = w[k + 6] * nx + w[k + 7] * ny + w[k + 8] * nz + px * rfy - py * rfx
    w[dst + 3] = rfx
    w[dst + 4] = rfy
    w[dst + 5] = rfz


@jit
def _add_composite(w, k, child, parent):
    """Adds the composite inertia at w[child] (10 parameters in the child's frame) to the one at
    w[parent], moved into the parent's frame: m, h' = R h + m p, Ī' = R Ī Rᵀ + m (|p|² 1 − p pᵀ)
    + 2 (p·g) 1 − p gᵀ − g pᵀ with g = R h."""
    mass = w[child]
    hx, hy, hz = w[child + 1], w[child + 2], w[child + 3]
    px, py, pz = w[k + 9], w[k + 10], w[k + 11]
    gx = w[k] * hx + w[k + 1] * hy + w[k + 2] * hz
    gy = w[k + 3] * hx + w[k + 4] * hy + w[k + 5] * hz
    gz = w[k + 6] * hx + w[k + 7] * hy + w[k + 8] * hz
    # R Ī Rᵀ: first A = R Ī (Ī symmetric from its 6 entries), then A Rᵀ
    ixx, ixy, iyy, ixz, iyz, izz = (w[child + 4], w[child + 5], w[child + 6], w[child + 7],
                                    w[child + 8], w[child + 9])  # fmt: skip
    a00 = w[k] * ixx + w[k + 1] * ixy + w[k + 2] * ixz
    a01 = w[k] * ixy + w[k + 1] * iyy + w[k + 2] * iyz
    a02 = w[k] * ixz + w[k + 1] * iyz + w[k + 2] * izz
    a10 = w[k + 3] * ixx + w[k + 4] * ixy + w[k + 5] * ixz
    a11 = w[k + 3] * ixy + w[k + 4] * iyy + w[k + 5] * iyz
    a12 = w[k + 3] * ixz + w[k + 4] * iyz + w[k + 5] * izz
    a20 = w[k + 6] * ixx + w[k + 7] * ixy + w[k + 8] * ixz
    a21 = w[k + 6] * ixy + w[k + 7] * iyy + w[k + 8] * iyz
    a22 = w[k + 6] * ixz + w[k + 7] * iyz + w[k + 8] * izz
    pp = px * px + py * py + pz * pz
    pg2 = 2.0 * (px * gx + py * gy + pz * gz)
    diagonal = mass * pp + pg2
    w[parent] += mass
    w[parent + 1] += gx + mass * px
    w[parent + 2] += gy + mass * py
    w[parent + 3] += gz + mass * pz
    w[parent + 4] += (
        a00 * w[k] + a01 * w[k + 1] + a02 * w[k + 2] + diagonal - mass * px * px - 2.0 * px * gx
    )
    w[parent + 5] += (
        a00 * w[k + 3] + a01 * w[k + 4] + a02 * w[k + 5] - mass * px * py - px * gy - gx * py
    )
    w[parent + 6] += (
        a10 * w[k + 3] + a11 * w[k + 4] + a12 * w[k + 5] + diagonal - mass * py * py - 2.0 * py * gy
    )
    w[parent + 7] += (
        a00 * w[k + 6] + a01 * w[k + 7] + a02 * w[k + 8] - mass * px * pz - px * gz - gx * pz
    )
    w[parent + 8] += (
        a10 * w[k + 6] + a11 * w[k + 7] + a12 * w[k + 8] - mass * py * pz - py * gz - gy * pz
    )
    w[parent + 9] += (
        a20 * w[k + 6] + a21 * w[k + 7] + a22 * w[k + 8] + diagonal - mass * pz * pz - 2.0 * pz * gz
    )


@jit
def inertia(w, q, theta, out, n, aux):
    """M(q) into w[out : out + n²] by the composite-rigid-body algorithm: body j's composite
    inertia I^c_j (it and every body after it, as one rigid body) gives M_jj = S_jᵀ I^c_j S_j,
    and the force I^c_j S_j carried towards the base gives M_ij = S_iᵀ X* (I^c_j S_j), i < j."""
    if _code(w, n, aux, CODE_INERTIA) != 0.0:
        inertia_generated(w, q, theta, out, n, aux)
        return
    constants, _, kinematics, work, base = _offsets(aux, n)
    _kinematics(w, q, n, aux)
    force = base + 12
    for j in range(n - 1, -1, -1):
        composite = work + _WORK * j
        t = theta + PARAMETERS_PER_JOINT * j
        for i in range(10):
            w[composite + i] = w[t + i]
        if j < n - 1:
            _add_composite(w, kinematics + _KINEMATICS * (j + 1), composite + _WORK, composite)
    for j in range(n):
        c = constants + CONSTANTS_PER_JOINT * j
        composite = work + _WORK * j
        sx, sy, sz = w[c + 12], w[c + 13], w[c + 14]
        mass, hx, hy, hz = w[composite], w[composite + 1], w[composite + 2], w[composite + 3]
        ixx, ixy, iyy = w[composite + 4], w[composite + 5], w[composite + 6]
        ixz, iyz, izz = w[composite + 7], w[composite + 8], w[composite + 9]
        if w[c + 15] == 0.0:  # revolute, S = [s; 0]: n = Ī s, f = −h × s
            w[force] = ixx * sx + ixy * sy + ixz * sz
            w[force + 1] = ixy * sx + iyy * sy + iyz * sz
            w[force + 2] = ixz * sx + iyz * sy + izz * sz
            w[force + 3] = sy * hz - sz * hy
            w[force + 4] = sz * hx - sx * hz
            w[force + 5] = sx * hy - sy * hx
        else:  # prismatic, S = [0; s]: n = h × s, f = m s
            w[force] = hy * sz - hz * sy
            w[force + 1] = hz * sx - hx * sz
            w[force + 2] = hx * sy - hy * sx
            w[force + 3] = mass * sx
            w[force + 4] = mass * sy
            w[force + 5] = mass * sz
        for i in range(j, -1, -1):
            if i < j:
                _force_to_parent(w, kinematics + _KINEMATICS * (i + 1), force, force)
            ci = constants + CONSTANTS_PER_JOINT * i
            at = force if w[ci + 15] == 0.0 else force + 3
            value = w[ci + 12] * w[at] + w[ci + 13] * w[at + 1] + w[ci + 14] * w[at + 2]
            if i == j:
                value += w[theta + PARAMETERS_PER_JOINT * j + 10]
            w[out + i * n + j] = value
            w[out + j * n + i] = value


@jit
def gravity(w, q, theta, out, n, aux):
    """G(q) into w[out : out + n], from the composite first moments: the bodies from j on weigh
    as one of mass m^c_j with first moment h^c_j (in B_j), so joint j carries
    S_jᵀ [h^c_j × (−g_j); −m^c_j g_j], g_j gravity in B_j."""
    if _code(w, n, aux, CODE_GRAVITY) != 0.0:
        gravity_generated(w, q, theta, out, n, aux)
        return
    constants, gravity_at, kinematics, work, _ = _offsets(aux, n)
    _kinematics(w, q, n, aux)
    # gravity in every body frame, from the base outwards: g_j = R_jᵀ g_{j−1}
    gx, gy, gz = w[gravity_at], w[gravity_at + 1], w[gravity_at + 2]
    for j in range(n):
        k = kinematics + _KINEMATICS * j
        g = work + _WORK * j + _A
        gx, gy, gz = (w[k] * gx + w[k + 3] * gy + w[k + 6] * gz,
                      w[k + 1] * gx + w[k + 4] * gy + w[k + 7] * gz,
                      w[k + 2] * gx + w[k + 5] * gy + w[k + 8] * gz)  # fmt: skip
        w[g], w[g + 1], w[g + 2] = gx, gy, gz
    mass, hx, hy, hz = 0.0, 0.0, 0.0, 0.0
    for j in range(n - 1, -1, -1):
        if j < n - 1:  # the composite of j + 1 on, moved into B_j: h ← R h + m p
            k = kinematics + _KINEMATICS * (j + 1)
            moved_x = w[k] * hx + w[k + 1] * hy + w[k + 2] * hz + mass * w[k + 9]
            moved_y = w[k + 3] * hx + w[k + 4] * hy + w[k + 5] * hz + mass * w[k + 10]
            hz = w[k + 6] * hx + w[k + 7] * hy + w[k + 8] * hz + mass * w[k + 11]
            hx, hy = moved_x, moved_y
        t = theta + PARAMETERS_PER_JOINT * j
        mass += w[t]
        hx += w[t + 1]
        hy += w[t + 2]
        hz += w[t + 3]
        g = work + _WORK * j + _A
        gx, gy, gz = w[g], w[g + 1], w[g + 2]
        c = constants + CONSTANTS_PER_JOINT * j
        sx, sy, sz = w[c + 12], w[c + 13], w[c + 14]
        if w[c + 15] == 0.0:  # s · (h × (−g)) = s · (g × h)
            w[out + j] = (sx * (gy * hz - gz * hy) + sy * (gz * hx - gx * hz)
                          + sz * (gx * hy - gy * hx))  # fmt: skip
        else:  # s · (−m g)
            w[out + j] = -mass * (sx * gx + sy * gy + sz * gz)


@jit
def coriolis_subtract(w, q, dq, theta, cor, rhs, n, aux):
    """w[rhs : rhs + n] −= C(q, q̇) q̇, by one Newton–Euler pass (q̈ = 0, no gravity); ``cor``
    is not used."""
    if _code(w, n, aux, CODE_BIAS_SUBTRACT) != 0.0:
        coriolis_subtract_generated(w, q, dq, theta, cor, rhs, n, aux)
        return
    rate, torque, _, _ = _vectors(aux, n)
    for i in range(n):
        w[rate + i] = 0.0
    _inverse_dynamics(w, q, dq, rate, theta, n, aux, True, False, 0)
    for i in range(n):
        w[rhs + i] -= w[torque + i]


@jit
def coriolis(w, q, dq, theta, out, n, aux):
    """The Christoffel C(q, q̇) into w[out : out + n²], by polarization of c(v) = C(q, v) v:
    column j is C(q, q̇) e_j = [c(q̇ + e_j) − c(q̇ − e_j)] / 4 (2n Newton–Euler passes)."""
    if _code(w, n, aux, CODE_CORIOLIS) != 0.0:
        coriolis_generated(w, q, dq, theta, out, n, aux)
        return
    zero, torque, shifted, _ = _vectors(aux, n)
    for i in range(n):
        w[zero + i] = 0.0
    for j in range(n):
        for step in (1.0, -1.0):
            for i in range(n):
                w[shifted + i] = w[dq + i]
            w[shifted + j] += step
            _inverse_dynamics(w, q, shifted, zero, theta, n, aux, True, False, 0)
            for i in range(n):
                if step > 0.0:
                    w[out + i * n + j] = 0.25 * w[torque + i]
                else:
                    w[out + i * n + j] -= 0.25 * w[torque + i]


@jit
def regressor(w, q, dq, ddq, out, n, row_stride, aux):
    """Y(q, q̇, q̈) (11 columns per joint) into rows of ``row_stride`` from w[out]: row i,
    joint j's block is s_iᵀ Φ_j, with s_i joint i's motion axis carried into body j and
    Φ_j (a_j, v_j) the 6 × 10 map θ_j ↦ f_j (zero for j < i); the armature's column is q̈_i."""
    if _code(w, n, aux, CODE_REGRESSOR) != 0.0 and row_stride == _REGRESSOR_ROW * n:
        regressor_generated(w, q, dq, ddq, out, n, row_stride, aux)
        return
    constants, _, kinematics, work, base = _offsets(aux, n)
    _kinematics(w, q, n, aux)
    _forward(w, dq, ddq, n, aux, True, True, 0)
    for j in range(n):  # _block reads the classical acceleration: in place of the spatial one
        v = work + _WORK * j
        _classical_acceleration(w, v, v + _A, v + _A)
    s = base + 12
    for i in range(n):
        row = out + i * row_stride
        for j in range(i):
            for col in range(PARAMETERS_PER_JOINT):
                w[row + PARAMETERS_PER_JOINT * j + col] = 0.0
        c = constants + CONSTANTS_PER_JOINT * i
        at = 0 if w[c + 15] == 0.0 else 3
        for col in range(6):
            w[s + col] = 0.0
        w[s + at], w[s + at + 1], w[s + at + 2] = w[c + 12], w[c + 13], w[c + 14]
        for j in range(i, n):
            if j > i:
                _to_child(w, kinematics + _KINEMATICS * j, s, s)
            v = work + _WORK * j
            a = v + _A
            _block(w, s, v, a, row + PARAMETERS_PER_JOINT * j)
            w[row + PARAMETERS_PER_JOINT * j + 10] = w[ddq + i] if j == i else 0.0


@jit
def _classical_acceleration(w, v, a, dst):
    """[ω̇; a_lin + ω × v_lin] (the classical acceleration of the frame's origin) of the body
    whose spatial velocity and acceleration are at w[v] and w[a], into w[dst] (may be a)."""
    wx, wy, wz = w[v], w[v + 1], w[v + 2]
    ax = w[a + 3] + wy * w[v + 5] - wz * w[v + 4]
    ay = w[a + 4] + wz * w[v + 3] - wx * w[v + 5]
    az = w[a + 5] + wx * w[v + 4] - wy * w[v + 3]
    w[dst], w[dst + 1], w[dst + 2] = w[a], w[a + 1], w[a + 2]
    w[dst + 3], w[dst + 4], w[dst + 5] = ax, ay, az


@jit
def _block(w, s, v, a, out):
    """s ᵀ Φ(A, ω, ω̇) (10 numbers) into w[out]: m ↦ s_lin·A; h ↦ A × s_ang + s_lin × ω̇ +
    (s_lin × ω) × ω; Ī ↦ the bilinear forms of (s_ang, ω̇) and (s_ang × ω, ω)."""
    sax, say, saz = w[s], w[s + 1], w[s + 2]
    slx, sly, slz = w[s + 3], w[s + 4], w[s + 5]
    wx, wy, wz = w[v], w[v + 1], w[v + 2]
    dwx, dwy, dwz = w[a], w[a + 1], w[a + 2]
    bx, by, bz = w[a + 3], w[a + 4], w[a + 5]
    w[out] = slx * bx + sly * by + slz * bz
    tx, ty, tz = sly * wz - slz * wy, slz * wx - slx * wz, slx * wy - sly * wx  # s_lin × ω
    w[out + 1] = by * saz - bz * say + sly * dwz - slz * dwy + ty * wz - tz * wy
    w[out + 2] = bz * sax - bx * saz + slz * dwx - slx * dwz + tz * wx - tx * wz
    w[out + 3] = bx * say - by * sax + slx * dwy - sly * dwx + tx * wy - ty * wx
    ux, uy, uz = say * wz - saz * wy, saz * wx - sax * wz, sax * wy - say * wx  # s_ang × ω
    w[out + 4] = sax * dwx + ux * wx
    w[out + 5] = sax * dwy + say * dwx + ux * wy + uy * wx
    w[out + 6] = say * dwy + uy * wy
    w[out + 7] = sax * dwz + saz * dwx + ux * wz + uz * wx
    w[out + 8] = say * dwz + saz * dwy + uy * wz + uz * wy
    w[out + 9] = saz * dwz + uz * wz


@jit
def regressor_projection(w, q, dq, ddq, y, g, u, W, n, m, aux):
    """g = W(q, q̇, q̈)ᵀ y and u = W g without forming W (``W`` is not used), W = [Y, f].

    Yᵀ y's block j is Φ_jᵀ λ_j with λ_j = Σ_{i≤j} y_i s_i (joint i's motion carried into body j),
    built outwards as λ_j = X_j λ_{j−1} + y_j S_j; Y g is Newton–Euler with g's rigid-body part
    as the parameters (one forward pass serves both). Friction: g_α = f(q̇)ᵀ y, u += f(q̇) g_α.
    """
    if _code(w, n, aux, CODE_PROJECTION) != 0.0:
        regressor_projection_generated(w, q, dq, ddq, y, g, u, W, n, m, aux)
        return
    constants, _, kinematics, work, base = _offsets(aux, n)
    _kinematics(w, q, n, aux)
    _forward(w, dq, ddq, n, aux, True, True, 0)
    lam = base + 12
    for j in range(n):
        c = constants + CONSTANTS_PER_JOINT * j
        v = work + _WORK * j
        a, f = v + _A, v + _F
        if j == 0:
            for i in range(6):
                w[lam + i] = 0.0
        else:
            _to_child(w, kinematics + _KINEMATICS * j, lam, lam)
        at = 0 if w[c + 15] == 0.0 else 3
        w[lam + at] += w[y + j] * w[c + 12]
        w[lam + at + 1] += w[y + j] * w[c + 13]
        w[lam + at + 2] += w[y + j] * w[c + 14]
        # _block reads the classical acceleration: staged in the force slot, which the
        # Newton–Euler pass below overwrites (the spatial one is still needed there)
        _classical_acceleration(w, v, a, f)
        out = g + PARAMETERS_PER_JOINT * j
        _block(w, lam, v, f, out)
        w[out + 10] = w[y + j] * w[ddq + j]
    _friction_projection(w, dq, y, g, u, n, m, False)
    _body_forces(w, g, n, aux, True, 0)
    _backward(w, ddq, g, n, aux)
    _, torque, _, _ = _vectors(aux, n)
    for j in range(n):
        w[u + j] = w[torque + j]
    _friction_projection(w, dq, y, g, u, n, m, True)


@jit
def _friction_projection(w, dq, y, g, u, n, m, add):
    """The friction part of :func:`regressor_projection`: g_α = f(q̇)ᵀ y (joint j's row of f is
    sgn(q̇_j) [1, −|q̇_j|^½, |q̇_j|]) without ``add``; with it, u += f(q̇) g_α."""
    for j in range(n):
        rate = w[dq + j]
        k = g + m + 3 * j
        if add:
            w[u + j] += sign(rate) * (w[k] - math.sqrt(abs(rate)) * w[k + 1]
                                      + abs(rate) * w[k + 2])  # fmt: skip
        else:
            w[k] = w[y + j] * sign(rate)
            w[k + 1] = -w[k] * math.sqrt(abs(rate))
            w[k + 2] = w[k] * abs(rate)
