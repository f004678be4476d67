"""Straight-line C for one serial chain's dynamics, generated and compiled once per chain.

The compiled model :mod:`robtrack.models.serial_chain` serves any chain with n joints: its
recursive Newton–Euler passes read the robot's kinematics from the scratch at run time, so
every constant (an axis, a rotation by 90°, a zero offset) costs a load and a multiplication.
This module writes the same algorithms out for one chain, with its constants folded in (a term
multiplied by an exact 0 vanishes, a 1 disappears, a repeated subexpression is computed once),
as C functions of the joints' trigonometry, the rates and θ; gcc compiles them into a shared
library cached under ``$ROBTRACK_CACHE_DIR/chains`` by the source's hash, and the compiled model
calls them by address (:mod:`robtrack.compiled._ccall`) when the scratch holds one. The PUMA 560's
closed loop runs about twice as fast this way (docs/performance.md).

The generated functions (``rt_<name>``; q enters only through ``trig`` = [sin q_j, cos q_j] per
revolute joint, [q_j, 0] per prismatic one):

- ``inertia(trig, theta, M)``: M(q) (n × n, row-major), the composite-rigid-body algorithm;
- ``gravity(trig, theta, G)``: G(q);
- ``bias_subtract(trig, dq, theta, rhs)``: rhs −= C(q, q̇) q̇ (Newton–Euler, q̈ = 0, no gravity);
- ``projection(trig, dq, ddq, y, g, u)``: g = Y(q, q̇, q̈)ᵀ y (11 n) and u = Y g, the rigid-body
  part of :func:`robtrack.models.serial_chain.regressor_projection` (friction is added there);
- ``coriolis(trig, dq, theta, C)``: the Christoffel C(q, q̇) (n × n), column by column;
- ``regressor(trig, dq, ddq, W)``: Y(q, q̇, q̈) into the first 11 n columns of rows of 14 n
  (the full regressor's row, whose friction columns are written apart).

Rounding: the folding assumes finite operands (0 · x = 0), and entries of a joint's rotation or
axis within 1e-14 of 0 or ±1 are taken as exact (cos 90° is 6e-17 in floating point). The
results agree with the generic compiled model to round-off (tested to 1e-12 relative).

``ROBTRACK_CHAIN_CODE=numba`` turns the generated code off (the generic model runs); without
gcc, or if a compile fails, robtrack warns once and runs the generic model.
"""

from __future__ import annotations

import ctypes
import math
import os
import subprocess
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robtrack.compiled.c_build import (  # noqa: F401  (the compile step is part of this module's API)
    CFLAGS,
    DEFAULT_TIMEOUT_S,
    TIMEOUT_ENVIRONMENT,
    _compiler,
    _load_verified,
    compile_source,
    compile_timeout,
    library_dir,
)
from robtrack.errors import InputError
from robtrack.models.serial_chain import PARAMETERS_PER_JOINT

#: θ entries per joint: 10 inertial parameters and the armature
_P = PARAMETERS_PER_JOINT
#: the generated functions, in the order their addresses sit in the model's scratch
FUNCTIONS = ("inertia", "gravity", "bias_subtract", "projection", "coriolis", "regressor")
#: gcc's flags: IEEE arithmetic (no fast-math), code any x86-64 or arm64 of the kind can run
#: constants of a rotation or axis this close to 0 or ±1 are taken as exact
SNAP = 1e-14
#: the environment variable that chooses the code (``c``, the default, or ``numba``)
ENVIRONMENT = "ROBTRACK_CHAIN_CODE"


# --- tracing ----------------------------------------------------------------------------------


class _Var:
    """A double the generated C computes (or reads): arithmetic on it records C statements."""

    __slots__ = ("name", "tracer")

    def __init__(self, name: str, tracer: _Tracer) -> None:
        self.name = name
        self.tracer = tracer

    def __add__(self, other: Num) -> Num:
        return self.tracer.add(self, other)

    def __radd__(self, other: Num) -> Num:
        return self.tracer.add(other, self)

    def __sub__(self, other: Num) -> Num:
        return self.tracer.sub(self, other)

    def __rsub__(self, other: Num) -> Num:
        return self.tracer.sub(other, self)

    def __mul__(self, other: Num) -> Num:
        return self.tracer.mul(self, other)

    def __rmul__(self, other: Num) -> Num:
        return self.tracer.mul(other, self)

    def __neg__(self) -> Num:
        return self.tracer.neg(self)


Num = float | _Var


def _literal(value: float) -> str:
    value = float(value)
    # the source is a function of numbers only: a non-finite constant would print as an
    # identifier (inf, nan); the importers refuse such chains before this point
    if not math.isfinite(value):
        raise ValueError(f"generated code: a non-finite constant ({value})")
    text = repr(value)
    return f"({text})" if text.startswith("-") else text


class _Tracer:
    """Records the statements of one C function, folding constants and sharing repeated
    subexpressions (each distinct operation on the same operands is computed once)."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self._memo: dict[tuple[str, str, str], _Var] = {}
        self._negated: dict[str, _Var] = {}

    def input(self, array: str, index: int) -> _Var:
        return _Var(f"{array}[{index}]", self)

    @staticmethod
    def _text(x: Num) -> str:
        return x.name if isinstance(x, _Var) else _literal(x)

    def _emit(self, op: str, a: Num, b: Num | None = None) -> _Var:
        left, right = self._text(a), "" if b is None else self._text(b)
        if op in "+*" and left > right:  # commutative: one key for both orders
            left, right = right, left
        key = (op, left, right)
        found = self._memo.get(key)
        if found is not None:
            return found
        var = _Var(f"t{len(self.lines)}", self)
        expression = f"-{left}" if b is None else f"{left} {op} {right}"
        self.lines.append(f"const double {var.name} = {expression};")
        self._memo[key] = var
        return var

    def add(self, a: Num, b: Num) -> Num:
        if not isinstance(a, _Var) and not isinstance(b, _Var):
            return float(a) + float(b)
        if not isinstance(a, _Var) and a == 0.0:
            return b
        if not isinstance(b, _Var) and b == 0.0:
            return a
        if isinstance(b, _Var) and b.name in self._negated:  # a + (−x) = a − x
            return self.sub(a, self._negated[b.name])
        return self._emit("+", a, b)

    def sub(self, a: Num, b: Num) -> Num:
        if not isinstance(a, _Var) and not isinstance(b, _Var):
            return float(a) - float(b)
        if not isinstance(b, _Var) and b == 0.0:
            return a
        if not isinstance(a, _Var) and a == 0.0:
            return self.neg(b)
        if isinstance(b, _Var) and b.name in self._negated:  # a − (−x) = a + x
            return self.add(a, self._negated[b.name])
        return self._emit("-", a, b)

    def mul(self, a: Num, b: Num) -> Num:
        if not isinstance(a, _Var) and not isinstance(b, _Var):
            return float(a) * float(b)
        if not isinstance(a, _Var):
            a, b = b, a  # the constant second
        if b == 0.0:
            return 0.0
        if b == 1.0:
            return a
        if b == -1.0:
            return self.neg(a)
        return self._emit("*", a, b)

    def neg(self, a: Num) -> Num:
        if not isinstance(a, _Var):
            return -float(a)
        if a.name in self._negated:
            return self._negated[a.name]
        var = self._emit("-", a)
        self._negated[var.name] = a
        return var


# --- the algorithms on scalars (floats or traced values) --------------------------------------

Vec = tuple[Num, Num, Num]
Mat = tuple[Vec, Vec, Vec]  # rows
Motion = tuple[Vec, Vec]  # (angular, linear)


def _dot(a: Sequence[Num], b: Sequence[Num]) -> Num:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: Sequence[Num], b: Sequence[Num]) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _plus(a: Sequence[Num], b: Sequence[Num]) -> Vec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _scaled(a: Sequence[Num], k: Num) -> Vec:
    return (a[0] * k, a[1] * k, a[2] * k)


def _rotate(r: Mat, v: Sequence[Num]) -> Vec:
    return (_dot(r[0], v), _dot(r[1], v), _dot(r[2], v))


def _rotate_back(r: Mat, v: Sequence[Num]) -> Vec:
    """Rᵀ v."""
    return tuple(r[0][i] * v[0] + r[1][i] * v[1] + r[2][i] * v[2] for i in range(3))  # type: ignore[return-value]


def _matmul(a: Mat, b: Mat) -> Mat:
    return tuple(tuple(_dot(a[i], (b[0][k], b[1][k], b[2][k])) for k in range(3))
                 for i in range(3))  # type: ignore[return-value]  # fmt: skip


def _snap(value: float) -> float:
    for exact in (0.0, 1.0, -1.0):
        if abs(value - exact) <= SNAP:
            return exact
    return float(value)


@dataclass(frozen=True)
class _JointConstants:
    rotation: Mat  # E
    translation: Vec  # r
    axis: Vec
    revolute: bool
    armature_column: int


def _constants(chain: Any) -> list[_JointConstants]:
    joints = []
    for j, joint in enumerate(chain.joints):
        rotation = tuple(tuple(_snap(v) for v in row) for row in np.asarray(joint.rotation))
        axis = tuple(_snap(v) for v in np.asarray(joint.axis))
        translation = tuple(float(v) for v in np.asarray(joint.translation))
        joints.append(_JointConstants(rotation, translation, axis, joint.kind == "revolute",
                                      _P * j + 10))  # type: ignore[arg-type]  # fmt: skip
    return joints


def _axis_rotation(axis: Vec, sine: Num, cosine: Num) -> Mat:
    """Rot(axis, q) from sin q and cos q (Rodrigues; exact for a coordinate axis)."""
    for i in range(3):
        if abs(axis[i]) == 1.0 and all(axis[k] == 0.0 for k in range(3) if k != i):
            s = sine * axis[i]
            j, k = (i + 1) % 3, (i + 2) % 3
            rows: list[list[Num]] = [[0.0] * 3 for _ in range(3)]
            rows[i][i] = 1.0
            rows[j][j], rows[j][k], rows[k][j], rows[k][k] = cosine, -s, s, cosine
            return tuple(tuple(row) for row in rows)  # type: ignore[return-value]
    ax, ay, az = axis
    vq = 1.0 - cosine
    return ((cosine + ax * ax * vq, ax * ay * vq - az * sine, ax * az * vq + ay * sine),
            (ay * ax * vq + az * sine, cosine + ay * ay * vq, ay * az * vq - ax * sine),
            (az * ax * vq - ay * sine, az * ay * vq + ax * sine,
             cosine + az * az * vq))  # fmt: skip


def _placements(joints: list[_JointConstants], trig: Sequence[Num]) -> list[tuple[Mat, Vec]]:
    """(R_j, p_j): body j's frame in its parent's at the joint coordinates given by ``trig``."""
    out = []
    for j, joint in enumerate(joints):
        if joint.revolute:
            rotation = _matmul(joint.rotation, _axis_rotation(joint.axis, trig[2 * j],
                                                              trig[2 * j + 1]))  # fmt: skip
            out.append((rotation, joint.translation))
        else:
            moved = _scaled(_rotate(joint.rotation, joint.axis), trig[2 * j])
            out.append((joint.rotation, _plus(joint.translation, moved)))
    return out


def _motion_to_child(placement: tuple[Mat, Vec], m: Motion) -> Motion:
    rotation, position = placement
    return (_rotate_back(rotation, m[0]),
            _rotate_back(rotation, _plus(m[1], _cross(m[0], position))))  # fmt: skip


def _force_to_parent(placement: tuple[Mat, Vec], f: Motion) -> Motion:
    rotation, position = placement
    linear = _rotate(rotation, f[1])
    return _plus(_rotate(rotation, f[0]), _cross(position, linear)), linear


def _joint_motion(joint: _JointConstants, amount: Num) -> Motion:
    """S_j · amount: [axis; 0] (revolute) or [0; axis] (prismatic)."""
    moved = _scaled(joint.axis, amount)
    return (moved, (0.0, 0.0, 0.0)) if joint.revolute else ((0.0, 0.0, 0.0), moved)


def _along_joint(joint: _JointConstants, f: Motion) -> Num:
    """S_jᵀ f."""
    return _dot(joint.axis, f[0] if joint.revolute else f[1])


def _add(a: Motion, b: Motion) -> Motion:
    return _plus(a[0], b[0]), _plus(a[1], b[1])


def _forward(joints, placements, dq, ddq, gravity) -> tuple[list[Motion], list[Motion]]:
    """Every body's spatial velocity and acceleration (the base accelerating at −g; dq None:
    q̇ = 0, ddq None: q̈ = 0)."""
    n = len(joints)
    velocities = _velocities(joints, placements, dq if dq is not None else [0.0] * n)
    acceleration: Motion = ((0.0, 0.0, 0.0), tuple(-g for g in gravity))  # type: ignore[assignment]
    accelerations = []
    for j, joint in enumerate(joints):
        acceleration = _motion_to_child(placements[j], acceleration)
        acceleration = _add(acceleration, _joint_motion(joint, ddq[j] if ddq is not None else 0.0))
        if dq is not None:  # a += v × S q̇
            product = _cross_motion(velocities[j], _joint_motion(joint, dq[j]))
            acceleration = _add(acceleration, product)
        accelerations.append(acceleration)
    return velocities, accelerations


def _classical(v: Motion, a: Motion) -> Motion:
    """[ω̇; a_lin + ω × v_lin]: the classical acceleration of the frame's origin."""
    return a[0], _plus(a[1], _cross(v[0], v[1]))


def _inertial(theta: Sequence[Num], j: int) -> tuple[Num, Vec, Mat]:
    t = theta[_P * j : _P * j + 10]
    return t[0], (t[1], t[2], t[3]), ((t[4], t[5], t[7]), (t[5], t[6], t[8]), (t[7], t[8], t[9]))


def _body_force(theta, j, v: Motion, a: Motion, with_velocity: bool) -> Motion:
    """f = I a + v ×* I v: n = Ī ω̇ + ω × Īω + h × A, f = m A + ω̇ × h + ω × (ω × h), with A the
    classical acceleration of the frame's origin."""
    mass, h, inertia = _inertial(theta, j)
    omega, linear = v
    d_omega, classical = a
    moment = _rotate(inertia, d_omega)
    force = _cross(d_omega, h)
    if with_velocity:
        classical = _plus(classical, _cross(omega, linear))
        moment = _plus(moment, _cross(omega, _rotate(inertia, omega)))
        force = _plus(force, _cross(omega, _cross(omega, h)))
    return _plus(moment, _cross(h, classical)), _plus(force, _scaled(classical, mass))


def _backward(joints, placements, forces: list[Motion], armature_terms: Sequence[Num]) -> list:
    """τ_j = S_jᵀ f_j + armature_terms[j], each body's force carried into its parent's."""
    torques: list[Num] = [0.0] * len(joints)
    forces = list(forces)
    for j in range(len(joints) - 1, -1, -1):
        torques[j] = _along_joint(joints[j], forces[j]) + armature_terms[j]
        if j > 0:
            forces[j - 1] = _add(forces[j - 1], _force_to_parent(placements[j], forces[j]))
    return torques


def inverse_dynamics(joints, trig, dq, ddq, theta, gravity) -> list[Num]:
    """M q̈ + C q̇ + G by recursive Newton–Euler (dq None: q̇ = 0; ddq None: q̈ = 0)."""
    placements = _placements(joints, trig)
    velocities, accelerations = _forward(joints, placements, dq, ddq, gravity)
    forces = [_body_force(theta, j, velocities[j], accelerations[j], dq is not None)
              for j in range(len(joints))]  # fmt: skip
    armature = [theta[joint.armature_column] * ddq[j] if ddq is not None else 0.0
                for j, joint in enumerate(joints)]  # fmt: skip
    return _backward(joints, placements, forces, armature)


def _moved_composite(placement: tuple[Mat, Vec], c: Sequence[Num]) -> list[Num]:
    """A body's 10 inertial parameters (about its frame's origin) in its parent's frame:
    m, R h + m p, R Ī Rᵀ + m (|p|² 1 − p pᵀ) + 2 (p·g) 1 − p gᵀ − g pᵀ with g = R h."""
    rotation, p = placement
    mass, h, inertia = c[0], (c[1], c[2], c[3]), ((c[4], c[5], c[7]), (c[5], c[6], c[8]),
                                                  (c[7], c[8], c[9]))  # fmt: skip
    g = _rotate(rotation, h)
    a = _matmul(rotation, inertia)
    pp, pg2 = _dot(p, p), 2.0 * _dot(p, g)
    diagonal = mass * pp + pg2

    def entry(i: int, k: int) -> Num:
        value = _dot(a[i], rotation[k]) - mass * p[i] * p[k] - p[i] * g[k] - g[i] * p[k]
        return value + diagonal if i == k else value

    return [
        mass,
        g[0] + mass * p[0],
        g[1] + mass * p[1],
        g[2] + mass * p[2],
        entry(0, 0),
        entry(0, 1),
        entry(1, 1),
        entry(0, 2),
        entry(1, 2),
        entry(2, 2),
    ]


def inertia_matrix(joints, trig, theta) -> list[list[Num]]:
    """M(q) by the composite-rigid-body algorithm."""
    n = len(joints)
    placements = _placements(joints, trig)
    composites: list[list[Num]] = [[] for _ in range(n)]
    for j in range(n - 1, -1, -1):
        own = list(theta[_P * j : _P * j + 10])
        if j < n - 1:
            moved = _moved_composite(placements[j + 1], composites[j + 1])
            own = [a + b for a, b in zip(own, moved, strict=True)]
        composites[j] = own
    matrix: list[list[Num]] = [[0.0] * n for _ in range(n)]
    for j, joint in enumerate(joints):
        mass, h, inertia = _inertial(composites[j] + [0.0], 0)
        s = joint.axis
        force: Motion = (_rotate(inertia, s), _cross(s, h)) if joint.revolute else (
            _cross(h, s), _scaled(s, mass))  # fmt: skip
        for i in range(j, -1, -1):
            if i < j:
                force = _force_to_parent(placements[i + 1], force)
            value = _along_joint(joints[i], force)
            if i == j:
                value = value + theta[joint.armature_column]
            matrix[i][j] = matrix[j][i] = value
    return matrix


def _block(s: Motion, v: Motion, b: Motion) -> list[Num]:
    """sᵀ Φ(A, ω, ω̇): the 10 coefficients of θ_j in s · f_j (b = [ω̇; A], A classical)."""
    s_ang, s_lin = s
    omega = v[0]
    d_omega, classical = b
    t = _cross(s_lin, omega)
    u = _cross(s_ang, omega)
    h = _plus(_plus(_cross(classical, s_ang), _cross(s_lin, d_omega)), _cross(t, omega))
    return [_dot(s_lin, classical), h[0], h[1], h[2],
            s_ang[0] * d_omega[0] + u[0] * omega[0],
            s_ang[0] * d_omega[1] + s_ang[1] * d_omega[0] + u[0] * omega[1] + u[1] * omega[0],
            s_ang[1] * d_omega[1] + u[1] * omega[1],
            s_ang[0] * d_omega[2] + s_ang[2] * d_omega[0] + u[0] * omega[2] + u[2] * omega[0],
            s_ang[1] * d_omega[2] + s_ang[2] * d_omega[1] + u[1] * omega[2] + u[2] * omega[1],
            s_ang[2] * d_omega[2] + u[2] * omega[2]]  # fmt: skip


def projection(joints, trig, dq, ddq, y, gravity) -> tuple[list[Num], list[Num]]:
    """(Yᵀ y, Y Yᵀ y) of the rigid-body regressor Y(q, q̇, q̈): block j of Yᵀ y is Φ_jᵀ λ_j with
    λ_j = X_j λ_{j−1} + y_j S_j; Y g is Newton–Euler with g as the parameters."""
    placements = _placements(joints, trig)
    velocities, accelerations = _forward(joints, placements, dq, ddq, gravity)
    g: list[Num] = []
    zero = (0.0, 0.0, 0.0)
    lam: Motion = (zero, zero)
    for j, joint in enumerate(joints):
        if j > 0:
            lam = _motion_to_child(placements[j], lam)
        lam = _add(lam, _joint_motion(joint, y[j]))
        v, a = velocities[j], accelerations[j]
        g.extend(_block(lam, v, _classical(v, a)))
        g.append(y[j] * ddq[j])
    forces = [_body_force(g, j, velocities[j], accelerations[j], True) for j in range(len(joints))]
    armature = [g[joint.armature_column] * ddq[j] for j, joint in enumerate(joints)]
    return g, _backward(joints, placements, forces, armature)


def _velocities(joints, placements, rates) -> list[Motion]:
    """Every body's spatial velocity for joint rates ``rates`` (linear in them)."""
    velocity: Motion = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    out = []
    for j, joint in enumerate(joints):
        velocity = _add(_motion_to_child(placements[j], velocity), _joint_motion(joint, rates[j]))
        out.append(velocity)
    return out


def _cross_motion(v: Motion, m: Motion) -> Motion:
    """v × m of two motion vectors."""
    omega, linear = v
    return _cross(omega, m[0]), _plus(_cross(omega, m[1]), _cross(linear, m[0]))


def _cross_force(v: Motion, f: Motion) -> Motion:
    """v ×* f of a motion and a force."""
    omega, linear = v
    return _plus(_cross(omega, f[0]), _cross(linear, f[1])), _cross(omega, f[1])


def _inertia_times(theta, j: int, m: Motion) -> Motion:
    """I_j m: the spatial inertia of body j (about its frame's origin) times a motion."""
    mass, h, inertia = _inertial(theta, j)
    omega, linear = m
    return _plus(_rotate(inertia, omega), _cross(h, linear)), _plus(_scaled(linear, mass),
                                                                    _cross(omega, h))  # fmt: skip


def _half(m: Motion) -> Motion:
    return _scaled(m[0], 0.5), _scaled(m[1], 0.5)


def coriolis_matrix(joints, trig, dq, theta) -> list[list[Num]]:
    """C(q, q̇) column by column as B(q̇, e_j), where B(a, b) = C(q, a) b is the symmetric
    bilinear form of c(v) = C(q, v) v (Christoffel C): Newton–Euler with the velocity products
    split, a_j = X a + ½ (V(a) × S b_j + V(b) × S a_j) and f = I a + ½ (V(a) ×* I V(b) +
    V(b) ×* I V(a)). V(q̇) is shared by the columns and V(e_j) vanishes before body j."""
    n = len(joints)
    placements = _placements(joints, trig)
    va = _velocities(joints, placements, dq)
    matrix: list[list[Num]] = [[0.0] * n for _ in range(n)]
    for column in range(n):
        unit = [1.0 if i == column else 0.0 for i in range(n)]
        vb = _velocities(joints, placements, unit)
        acceleration: Motion = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        forces = []
        for k, joint in enumerate(joints):
            products = _add(_cross_motion(va[k], _joint_motion(joint, unit[k])),
                            _cross_motion(vb[k], _joint_motion(joint, dq[k])))  # fmt: skip
            acceleration = _add(_motion_to_child(placements[k], acceleration), _half(products))
            gyroscopic = _add(_cross_force(va[k], _inertia_times(theta, k, vb[k])),
                              _cross_force(vb[k], _inertia_times(theta, k, va[k])))  # fmt: skip
            forces.append(_add(_inertia_times(theta, k, acceleration), _half(gyroscopic)))
        torques = _backward(joints, placements, forces, [0.0] * n)
        for i in range(n):
            matrix[i][column] = torques[i]
    return matrix


def regressor_rows(joints, trig, dq, ddq, gravity) -> list[list[Num]]:
    """Y(q, q̇, q̈) (n × 11 n): row i, joint j's block is s_iᵀ Φ_j (s_i joint i's motion carried
    into body j; zero for j < i), then the armature's column q̈_i (j = i)."""
    n = len(joints)
    placements = _placements(joints, trig)
    velocities, accelerations = _forward(joints, placements, dq, ddq, gravity)
    classical = [_classical(v, a) for v, a in zip(velocities, accelerations, strict=True)]
    rows: list[list[Num]] = []
    for i, joint in enumerate(joints):
        row: list[Num] = [0.0] * (_P * i)
        s = _joint_motion(joint, 1.0)
        for j in range(i, n):
            if j > i:
                s = _motion_to_child(placements[j], s)
            row.extend(_block(s, velocities[j], classical[j]))
            row.append(ddq[i] if j == i else 0.0)
        rows.append(row)
    return rows


def gravity_vector(joints, trig, theta, gravity) -> list[Num]:
    """G(q): Newton–Euler at rest with gravity."""
    return inverse_dynamics(joints, trig, None, None, theta, gravity)


# --- C source ---------------------------------------------------------------------------------


def _function(name: str, arguments: Sequence[str], build: Callable[[_Tracer], list[str]]) -> str:
    tracer = _Tracer()
    outputs = build(tracer)
    parameters = ", ".join(
        f"double *restrict {a[1:]}" if a.startswith("*") else f"const double *restrict {a}"
        for a in arguments
    )
    body = "\n    ".join(tracer.lines + outputs)
    return f"void rt_{name}({parameters})\n{{\n    {body}\n}}\n"


def generate_source(chain: Any) -> str:
    """The C source of :data:`FUNCTIONS` for ``chain`` (a :class:`robtrack.chain.Chain`)."""
    joints = _constants(chain)
    n = len(joints)
    gravity = tuple(float(g) for g in np.asarray(chain.gravity))
    text = _Tracer._text

    def inputs(tracer: _Tracer, array: str, size: int) -> list[_Var]:
        return [tracer.input(array, i) for i in range(size)]

    def assign(target: str, values: Sequence[Num], op: str = "=") -> list[str]:
        return [f"{target}[{i}] {op} {text(v)};" for i, v in enumerate(values)]

    def inertia(t: _Tracer) -> list[str]:
        matrix = inertia_matrix(joints, inputs(t, "trig", 2 * n), inputs(t, "theta", _P * n))
        return assign("M", [v for row in matrix for v in row])

    def gravity_(t: _Tracer) -> list[str]:
        values = gravity_vector(joints, inputs(t, "trig", 2 * n), inputs(t, "theta", _P * n),
                                gravity)  # fmt: skip
        return assign("G", values)

    def bias(t: _Tracer) -> list[str]:
        values = inverse_dynamics(joints, inputs(t, "trig", 2 * n), inputs(t, "dq", n), None,
                                  inputs(t, "theta", _P * n), (0.0, 0.0, 0.0))  # fmt: skip
        return assign("rhs", values, "-=")

    def project(t: _Tracer) -> list[str]:
        g, u = projection(joints, inputs(t, "trig", 2 * n), inputs(t, "dq", n),
                          inputs(t, "ddq", n), inputs(t, "y", n), gravity)  # fmt: skip
        return assign("g", g) + assign("u", u)

    def coriolis(t: _Tracer) -> list[str]:
        matrix = coriolis_matrix(joints, inputs(t, "trig", 2 * n), inputs(t, "dq", n),
                                 inputs(t, "theta", _P * n))  # fmt: skip
        return assign("C", [v for row in matrix for v in row])

    def regressor(t: _Tracer) -> list[str]:
        rows = regressor_rows(joints, inputs(t, "trig", 2 * n), inputs(t, "dq", n),
                              inputs(t, "ddq", n), gravity)  # fmt: skip
        stride = (_P + 3) * n
        return [line for i, row in enumerate(rows)
                for line in assign(f"(W + {i * stride})", row)]  # fmt: skip

    # numbers and fixed templates only: no name or other text of the robot's file reaches the
    # source (a name could close the comment and add code that runs when the library loads)
    header = f"/* robtrack.compiled.chain_code: a serial chain of {n} joints */\n"
    return header + "\n".join([
        _function("inertia", ("trig", "theta", "*M"), inertia),
        _function("gravity", ("trig", "theta", "*G"), gravity_),
        _function("bias_subtract", ("trig", "dq", "theta", "*rhs"), bias),
        _function("projection", ("trig", "dq", "ddq", "y", "*g", "*u"), project),
        _function("coriolis", ("trig", "dq", "theta", "*C"), coriolis),
        _function("regressor", ("trig", "dq", "ddq", "*W"), regressor),
    ])  # fmt: skip


# --- compiling and loading --------------------------------------------------------------------


@dataclass(frozen=True)
class CompiledChain:
    """A chain's generated code, loaded into this process."""

    path: Path
    library: ctypes.CDLL
    addresses: tuple[int, ...]  # of :data:`FUNCTIONS`, in order


def enabled() -> bool:
    """Whether generated code is asked for (``ROBTRACK_CHAIN_CODE`` is not ``numba``)."""
    choice = os.environ.get(ENVIRONMENT, "c").strip().lower() or "c"
    if choice not in ("c", "numba"):
        raise InputError(f"environment: {ENVIRONMENT}={choice!r}: needs 'c' or 'numba'")
    return choice == "c"


#: the chains loaded in this process, by their digest (the libraries stay loaded: their code
#: must outlive every packed run that holds its addresses)
_LOADED: dict[str, CompiledChain] = {}


def load(chain: Any) -> CompiledChain:
    """The chain's compiled code in this process (generated and compiled on first use)."""
    key = chain.digest()
    if key not in _LOADED:
        path, fd = compile_source(generate_source(chain))
        library = _load_verified(path, fd)
        addresses = tuple(ctypes.cast(getattr(library, f"rt_{name}"), ctypes.c_void_p).value
                          for name in FUNCTIONS)  # fmt: skip
        _LOADED[key] = CompiledChain(path, library, addresses)  # type: ignore[arg-type]
    return _LOADED[key]


_WARNED: set[str] = set()
#: why the generic model runs for a chain, by digest (for :func:`describe`)
_REASONS: dict[str, str] = {}


def addresses(chain: Any) -> tuple[int, ...] | None:
    """The addresses of the chain's compiled functions, or None when generated code is off or
    cannot be built here (then robtrack warns once per reason and the generic model runs)."""
    if not enabled():
        return None
    try:
        return load(chain).addresses
    except (RuntimeError, OSError, subprocess.SubprocessError) as exc:
        reason = str(exc)
        _REASONS[chain.digest()] = reason
        if reason not in _WARNED:
            _WARNED.add(reason)
            warnings.warn(
                f"serial chain {chain.name!r}: generated C unavailable ({reason}); running "
                "the generic compiled model",
                RuntimeWarning,
                stacklevel=2,
            )
        return None


def describe(chain: Any) -> str:
    """Which code computes the chain's dynamics in this process, for a run's provenance."""
    found = addresses(chain)
    if found is not None:
        return f"generated C ({load(chain).path.name})"
    if not enabled():
        return f"generic compiled model ({ENVIRONMENT}=numba)"
    return f"generic compiled model (generated C unavailable: {_REASONS.get(chain.digest())})"
