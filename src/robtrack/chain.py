"""Serial chains from URDF files and DH tables: the data behind robtrack's ``serial_chain`` model.

A :class:`Chain` is the robot the compiled model :mod:`robtrack.models.serial_chain` simulates:
for every joint its placement in the previous body, its kind and axis, its limits, the inertial
parameters of the body it moves and its armature, plus gravity and the flange. Three sources:

- :func:`chain_from_dh`: a DH table in YAML (``convention: standard`` or ``modified`` (Craig)),
  link inertials given in each link's DH frame about the centre of mass;
- :func:`chain_from_urdf`: a URDF file, parsed by pinocchio (the optional extra
  ``pip install robtrack[pin]``); fixed joints are merged into their parent body by pinocchio;
- :func:`load_chain`: a shipped robot by name (``puma560``, ``panda``, ``planar2``) or a file.

Coordinates: q are the chain's *relative* joint coordinates (the URDF's or the DH table's, with
the DH ``offset`` added inside: q = 0 is the table's θ_i = offset_i). The paper's ``planar2``
model uses absolute link angles instead (q_abs = T q_rel, T = [[1, 0], [1, 1]]).

Inertial parameters per body (robtrack's θ for this model, 11 per joint): [m, m c_x, m c_y,
m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz, I_a] in the body frame B_j about its origin
(pinocchio's ``Inertia.toDynamicParameters`` order), then the armature I_a [kg·m²]. A payload
(:class:`Payload`) adds its parameters to one body's.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import sys
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from robtrack.errors import InputError

# θ entries per joint and the compiled model's aux layout (re-exported: robtrack.chain's API)
from robtrack.models.chain_aux import (
    CODE_SLOTS,
    PARAMETERS_PER_JOINT,
    aux_size,
    code_start,
)

#: where the shipped robot descriptions live
ROBOTS_DIR = Path(__file__).resolve().parent / "robots"
#: joint kinds the compiled model knows, with their code in the model's constants
JOINT_KINDS = {"revolute": 0, "prismatic": 1}
#: the largest chain robtrack builds (the scratch grows as n², the regressor as 11 n²); a limit
#: of the compiled model, not of the file
MAX_JOINTS = 12


#: the ceilings no scenario can raise a description limit past, compiled into robtrack: what
#: keeps it alive whatever the file. pinocchio's URDF parser recurses along the chain and dies of
#: a stack overflow (SIGSEGV) on a serial URDF of 10,000 links; 3,000 parse, so 2,048 elements
#: leave a margin (tests/test_security.py runs both); robtrack builds at most MAX_JOINTS joints.
CEILING_BYTES = 64_000_000
CEILING_LINKS = 2_048
CEILING_DEPTH = 256


@dataclass(frozen=True)
class DescriptionLimits:
    """What robtrack reads of a robot description before refusing it (exit 2). Each can be
    raised deliberately (``robot.description_limits`` in a scenario), but only up to its
    ceiling (:data:`CEILING_BYTES`, :data:`CEILING_LINKS`, :data:`CEILING_DEPTH`)."""

    #: the file's size [bytes]
    bytes: int = 4_000_000
    #: URDF ``<link>`` and ``<joint>`` elements (fixed joints included), DH ``links``
    links: int = 256
    #: the XML elements' nesting depth
    depth: int = 32

    def __post_init__(self) -> None:
        ceilings = {"bytes": CEILING_BYTES, "links": CEILING_LINKS, "depth": CEILING_DEPTH}
        for name, ceiling in ceilings.items():
            value = getattr(self, name)
            if not 0 < value <= ceiling:
                raise ValueError(f"description_limits.{name}: {value} is outside 1 … {ceiling}, "
                                 "the ceiling robtrack is built with")  # fmt: skip


#: the sane ranges of a description's numbers: a robot arm is not 1 km long or 10⁷ kg heavy
MAX_LENGTH_M = 1e3
MAX_MASS_KG = 1e6
MAX_INERTIA = 1e6  # [kg·m²] (a prismatic joint's armature: [kg])
MAX_GRAVITY = 1e3  # [m/s²]
MAX_ANGLE = 1e3  # [rad]
#: inertia round-off allowed in the positive-definiteness and triangle-inequality checks
_INERTIA_TOLERANCE = 1e-9


def safe_label(text: object, limit: int = 40) -> str:
    """A name from a file as an error line may show it: letters, digits, space and ``_.-`` (any
    other character becomes ``?``), at most ``limit`` characters."""
    cleaned = "".join(c if c.isascii() and (c.isalnum() or c in " _.-") else "?" for c in str(text))
    return cleaned if len(cleaned) <= limit else cleaned[:limit] + "…"


def check_physics(chain: Chain, triangle: bool = True) -> Chain:
    """Hold a chain, from whichever importer, to one set of physical rules (InputError naming the
    joint and the quantity otherwise): every number finite and within the sane ranges above;
    each body's mass ≥ 0 and its rotational inertia about the centre of mass positive
    semi-definite with principal moments satisfying the triangle inequality (I_a + I_b ≥ I_c)
    when it has mass; a massless body has no first moment (its inertia is a lumped one); unit
    axes (normalised here when they are not); proper rotations; armature ≥ 0; lower < upper
    limits. Returns the chain with normalised axes.

    ``triangle=False`` (a DH table's ``physical_consistency: semidefinite``) skips the triangle
    inequality only, for published measured data that breaks it (the PUMA 560's link 3 in
    Armstrong, Khatib & Burdick (1986): 0.066 + 0.0125 < 0.086 kg·m²)."""
    source = chain.source
    if not np.all(np.isfinite(chain.gravity)) or np.linalg.norm(chain.gravity) > MAX_GRAVITY:
        raise InputError(f"{source}: gravity: needs finite values of at most {MAX_GRAVITY:g} m/s²")
    joints = []
    for i, joint in enumerate(chain.joints):
        where = f"{source}: joint {i + 1}"
        numbers = (joint.rotation, joint.translation, joint.axis, joint.inertial, joint.armature)
        if not all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in numbers):
            raise InputError(
                f"{where}: a placement, axis, inertial or armature value is not finite"
            )
        if np.abs(joint.translation).max() > MAX_LENGTH_M:
            raise InputError(f"{where}: origin: over {MAX_LENGTH_M:g} m from the previous link")
        rotation = joint.rotation
        if (np.abs(rotation @ rotation.T - np.eye(3)).max() > 1e-6
                or np.linalg.det(rotation) < 0):  # fmt: skip
            raise InputError(f"{where}: origin: the rotation is not a proper rotation")
        norm = float(np.linalg.norm(joint.axis))
        if not norm > 1e-9:
            raise InputError(f"{where}: axis: the zero vector has no direction")
        mass, first_moment = float(joint.inertial[0]), np.asarray(joint.inertial[1:4])
        if not 0.0 <= mass <= MAX_MASS_KG:
            raise InputError(f"{where}: mass: needs 0 … {MAX_MASS_KG:g} kg, got {mass:g}")
        xx, xy, yy, xz, yz, zz = joint.inertial[4:10]
        at_origin = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        if mass > 0.0:
            com = first_moment / mass
            if np.abs(com).max() > MAX_LENGTH_M:
                raise InputError(f"{where}: centre of mass: over {MAX_LENGTH_M:g} m from the link")
            at_com = at_origin - mass * (com @ com * np.eye(3) - np.outer(com, com))
        elif np.abs(first_moment).max() > 0.0:
            raise InputError(f"{where}: mass: a massless body cannot have a first moment")
        else:
            at_com = at_origin
        if np.abs(at_origin).max() > MAX_INERTIA or not 0.0 <= joint.armature <= MAX_INERTIA:
            raise InputError(f"{where}: inertia or armature: needs 0 … {MAX_INERTIA:g} kg·m²")
        moments = np.linalg.eigvalsh(0.5 * (at_com + at_com.T))
        slack = _INERTIA_TOLERANCE * max(1.0, float(np.abs(at_com).max()))
        if moments.min() < -slack:
            raise InputError(f"{where}: inertia: not positive semi-definite about the centre of "
                             "mass")  # fmt: skip
        # a massless body's inertia is a lumped rotor inertia (the PUMA's link 1 in Corke's and
        # Armstrong's tables: I_zz alone), not a rigid body's, so the inequality is not asked
        if triangle and mass > 0.0 and moments[0] + moments[1] < moments[2] - slack:
            raise InputError(f"{where}: inertia: its principal moments break the triangle "
                             "inequality (I_a + I_b ≥ I_c); measured data that does may be "
                             "declared physical_consistency: semidefinite")  # fmt: skip
        if not joint.lower < joint.upper:
            raise InputError(f"{where}: limits: the lower limit is not below the upper")
        joints.append(joint if abs(norm - 1.0) < 1e-12 else
                      dataclasses.replace(joint, axis=np.asarray(joint.axis) / norm))  # fmt: skip
    return dataclasses.replace(chain, joints=tuple(joints))


@dataclass(frozen=True)
class Joint:
    """One joint of a serial chain and the body it moves.

    Attributes
    ----------
    name : str
    kind : str
        ``revolute`` [rad] or ``prismatic`` [m].
    rotation, translation : ndarray
        The joint frame's placement (E, r) in the previous body's frame (3 × 3, 3) [m].
    axis : ndarray
        Unit axis of rotation or translation in the joint frame.
    lower, upper : float
        Joint limits [rad or m] (±inf: none).
    inertial : ndarray
        The body's 10 inertial parameters about its frame's origin (see the module docstring).
    armature : float
        Rotor inertia reflected to the joint [kg·m² or kg].
    """

    name: str
    kind: str
    rotation: np.ndarray
    translation: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    inertial: np.ndarray
    armature: float = 0.0


@dataclass(frozen=True)
class Chain:
    """A serial chain: joints from the base outwards, gravity, flange and the user's link frames.

    ``link_frames[j]`` is the placement (R, p) of link j's frame as its source names it (the DH
    frame F_j; the body frame itself for a URDF) in the body frame B_j: payloads are given in
    it. ``flange`` is the flange's placement in the last link's frame.
    """

    name: str
    joints: tuple[Joint, ...]
    gravity: np.ndarray
    source: str
    link_frames: tuple[tuple[np.ndarray, np.ndarray], ...]
    flange: tuple[np.ndarray, np.ndarray] = field(default_factory=lambda: (np.eye(3), np.zeros(3)))

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    @property
    def n_theta(self) -> int:
        """Number of rigid-body parameters m = 11 n."""
        return PARAMETERS_PER_JOINT * self.n

    @property
    def lower(self) -> np.ndarray:
        return np.array([j.lower for j in self.joints])

    @property
    def upper(self) -> np.ndarray:
        return np.array([j.upper for j in self.joints])

    def body_placements(self, q: np.ndarray) -> list[Placement]:
        """Each body frame B_j's placement (R, p) in the base at joint coordinates q."""
        placements, current = [], (np.eye(3), np.zeros(3))
        for joint, qj in zip(self.joints, np.asarray(q, dtype=float), strict=True):
            current = compose(current, (joint.rotation, joint.translation))
            if joint.kind == "revolute":
                current = compose(current, (axis_rotation(joint.axis, qj), np.zeros(3)))
            else:
                current = compose(current, (np.eye(3), joint.axis * qj))
            placements.append(current)
        return placements

    def potential_energy(self, theta: np.ndarray, q: np.ndarray) -> float:
        """V(q) = −Σ_j g · (m_j p_j + R_j h_j) [J] of the chain with parameters θ, whose
        gradient is G(q)."""
        energy = 0.0
        for j, (rotation, position) in enumerate(self.body_placements(q)):
            mass = theta[PARAMETERS_PER_JOINT * j]
            first_moment = theta[PARAMETERS_PER_JOINT * j + 1 : PARAMETERS_PER_JOINT * j + 4]
            energy -= float(self.gravity @ (mass * position + rotation @ first_moment))
        return energy

    def model_data(self, code: Sequence[int] | None = None) -> np.ndarray:
        """The compiled model's ``aux`` at the start of a run: the q its kinematics were
        computed at (NaN: none), each joint's constants, gravity, room to work (zeros), then the
        addresses of the chain's generated functions in this process (``code``, from
        :func:`robtrack.compiled.chain_code.addresses`; None: zeros, the generic model runs)."""
        data = np.zeros(aux_size(self.n))
        data[: self.n] = np.nan
        start = code_start(self.n)
        if code is not None:
            data[start : start + CODE_SLOTS] = code
        data[start + CODE_SLOTS : start + CODE_SLOTS + self.n] = np.nan  # no trigonometry yet
        at = self.n
        for joint in self.joints:
            data[at : at + 9] = joint.rotation.ravel()
            data[at + 9 : at + 12] = joint.translation
            data[at + 12 : at + 15] = joint.axis
            data[at + 15] = JOINT_KINDS[joint.kind]
            at += 16
        data[at : at + 3] = self.gravity
        return data

    def theta(self, payload: Payload | None = None) -> np.ndarray:
        """θ (11 n) of the chain carrying ``payload`` (none: the bare robot)."""
        theta = np.zeros(self.n_theta)
        for j, joint in enumerate(self.joints):
            base = PARAMETERS_PER_JOINT * j
            theta[base : base + 10] = joint.inertial
            theta[base + 10] = joint.armature
        if payload is not None and payload.mass > 0.0:
            link = self.n if payload.link == "flange" else int(payload.link)
            if not 1 <= link <= self.n:
                raise ValueError(f"payload.link: {payload.link} is not a link of {self.name}")
            rotation, translation = self.link_frames[link - 1]
            if payload.link == "flange":
                rotation, translation = compose((rotation, translation), self.flange)
            added = body_parameters(
                payload.mass, payload.com, payload.inertia_matrix(), rotation, translation
            )
            base = PARAMETERS_PER_JOINT * (link - 1)
            theta[base : base + 10] += added
        return theta

    def digest(self) -> str:
        """SHA-256 of the chain's numbers (what a run depends on), for provenance."""
        h = hashlib.sha256()
        for joint in self.joints:
            h.update(joint.kind.encode())
            for array in (joint.rotation, joint.translation, joint.axis, joint.inertial):
                h.update(np.ascontiguousarray(array, dtype=float).tobytes())
            h.update(np.array([joint.armature, joint.lower, joint.upper]).tobytes())
        h.update(np.ascontiguousarray(self.gravity, dtype=float).tobytes())
        for rotation, translation in (*self.link_frames, self.flange):
            h.update(rotation.tobytes() + translation.tobytes())
        return h.hexdigest()


@dataclass(frozen=True)
class Payload:
    """A rigid payload on one link: mass [kg], centre of mass [m] and rotational inertia about
    it [kg·m²] in the frame of ``link`` (1 … n, or ``"flange"``)."""

    mass: float
    com: np.ndarray
    inertia: Mapping[str, float]
    link: int | str = "flange"

    def inertia_matrix(self) -> np.ndarray:
        return inertia_matrix(self.inertia)


#: the entries of a rotational inertia a file gives by name (those left out are 0)
INERTIA_ENTRIES = ("xx", "yy", "zz", "xy", "xz", "yz")


def inertia_matrix(entries: Mapping[str, float]) -> np.ndarray:
    """The symmetric 3 × 3 inertia [kg·m²] of named entries (:data:`INERTIA_ENTRIES`)."""
    i = {k: float(entries.get(k, 0.0)) for k in INERTIA_ENTRIES}
    return np.array([[i["xx"], i["xy"], i["xz"]],
                     [i["xy"], i["yy"], i["yz"]],
                     [i["xz"], i["yz"], i["zz"]]])  # fmt: skip


def is_positive_semidefinite(matrix: np.ndarray) -> bool:
    """An inertia's test, with room for round-off in the given digits."""
    return bool(np.linalg.eigvalsh(matrix).min() >= -1e-12 * max(1.0, float(abs(matrix).max())))


# --- geometry ---------------------------------------------------------------------------------


def rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's fixed-axis roll–pitch–yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cp, sp = math.cos(pitch), math.sin(pitch)
    pitch_m = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return rot_z(yaw) @ pitch_m @ rot_x(roll)


Placement = tuple[np.ndarray, np.ndarray]


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` [rad] about the unit ``axis`` (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def compose(a: Placement, b: Placement) -> Placement:
    """The placement b expressed through a: (R_a R_b, R_a p_b + p_a)."""
    return a[0] @ b[0], a[0] @ b[1] + a[1]


def inverse(a: Placement) -> Placement:
    return a[0].T, -a[0].T @ a[1]


def body_parameters(
    mass: float, com: np.ndarray, inertia_at_com: np.ndarray, rotation: np.ndarray,
    translation: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """The 10 inertial parameters about the origin of a frame B of a body whose centre of mass
    ``com`` [m] and inertia about it [kg·m²] are given in a frame F placed at (R, p) in B."""
    c = rotation @ np.asarray(com, dtype=float) + translation
    inertia = rotation @ inertia_at_com @ rotation.T + mass * (c @ c * np.eye(3) - np.outer(c, c))
    return np.array([mass, *(mass * c), inertia[0, 0], inertia[0, 1], inertia[1, 1],
                     inertia[0, 2], inertia[1, 2], inertia[2, 2]])  # fmt: skip


# --- DH tables --------------------------------------------------------------------------------


def _shown(value: Any) -> str:
    """A value of a file as an error line shows it: a number as it is, anything else by type."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return f"{value!r}"
    return f"a {type(value).__name__}"


def _number(source: str, where: str, value: Any, *, positive: bool = False,
            maximum: float = MAX_INERTIA) -> float:  # fmt: skip
    """A finite number of magnitude at most ``maximum`` (the sane ranges above), ≥ 0 with
    ``positive``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{source}: {where}: needs a finite number, got {_shown(value)}")
    if positive and value < 0:
        raise InputError(f"{source}: {where}: must be ≥ 0, got {value}")
    if abs(value) > maximum:
        raise InputError(f"{source}: {where}: {value:g} is over the sane range of ±{maximum:g}")
    return float(value)


def _vector(source: str, where: str, value: Any, size: int,
            maximum: float = MAX_LENGTH_M) -> np.ndarray:  # fmt: skip
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != size:
        raise InputError(f"{source}: {where}: needs a list of {size} numbers")
    return np.array([_number(source, f"{where}.{i}", v, maximum=maximum)
                     for i, v in enumerate(value)])  # fmt: skip


def _inertia(source: str, where: str, value: Any) -> np.ndarray:
    names = INERTIA_ENTRIES
    if not isinstance(value, Mapping):
        raise InputError(f"{source}: {where}: needs a mapping of {', '.join(names)}")
    unknown = sorted(set(value) - set(names))
    if unknown:
        raise InputError(
            f"{source}: {where}.{safe_label(unknown[0])}: unknown field; known: {', '.join(names)}"
        )
    matrix = inertia_matrix({k: _number(source, f"{where}.{k}", value.get(k, 0.0)) for k in names})
    if not is_positive_semidefinite(matrix):
        raise InputError(f"{source}: {where}: not positive semi-definite")
    return matrix


_DH_LINK_FIELDS = {"name", "type", "a", "d", "alpha", "offset", "limits", "mass", "com", "inertia",
                   "armature"}  # fmt: skip
_DH_FIELDS = {"name", "source", "convention", "gravity", "flange", "links", "notes",
              "physical_consistency"}  # fmt: skip


def chain_from_dh(table: Mapping[str, Any], source: str = "<dh>") -> Chain:
    """A :class:`Chain` from a DH table (the mapping of a DH YAML file; see docs/robots.md).

    Standard DH: link i's frame F_i is F_{i−1} Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i); robtrack's body
    frame B_i is F_{i−1} Rz(θ_i) Tz(d_i) (revolute; prismatic: the joint's d moves), so F_i sits
    at Tx(a_i) Rx(α_i) in B_i. Modified (Craig) DH: F_i = F_{i−1} Rx(α_{i−1}) Tx(a_{i−1})
    Rz(θ_i) Tz(d_i), which is B_i itself. θ_i = q_i + offset_i (revolute), d_i = d + q_i
    (prismatic).
    """
    if "links" not in table or "convention" not in table:
        # not a DH table at all: say so without echoing what the file holds instead
        raise InputError(f"{source}: not a DH table (it needs 'convention' and 'links')")
    unknown = sorted(map(str, set(table) - _DH_FIELDS))
    if unknown:
        raise InputError(f"{source}: {safe_label(unknown[0])}: unknown field; known: "
                         f"{', '.join(sorted(_DH_FIELDS))}")  # fmt: skip
    convention = table.get("convention")
    if convention not in ("standard", "modified"):
        raise InputError(f"{source}: convention: needs 'standard' or 'modified'")
    links = table.get("links")
    if not isinstance(links, Sequence) or isinstance(links, str) or not links:
        raise InputError(f"{source}: links: needs a non-empty list of links")
    if len(links) > MAX_JOINTS:
        raise InputError(
            f"{source}: links: {len(links)} links, robtrack builds at most {MAX_JOINTS}"
        )
    gravity = _vector(source, "gravity", table.get("gravity", [0.0, 0.0, -9.81]), 3, MAX_GRAVITY)
    flange = table.get("flange", {}) or {}
    if not isinstance(flange, Mapping) or set(flange) - {"xyz", "rpy"}:
        raise InputError(f"{source}: flange: needs a mapping with xyz and rpy")
    flange_placement = (
        rpy_matrix(
            *_vector(source, "flange.rpy", flange.get("rpy", [0.0, 0.0, 0.0]), 3, MAX_ANGLE)
        ),
        _vector(source, "flange.xyz", flange.get("xyz", [0.0, 0.0, 0.0]), 3),
    )
    joints, frames = [], []
    previous: Placement = (np.eye(3), np.zeros(3))  # F_{i−1} in B_{i−1} (standard DH)
    for i, link in enumerate(links):
        where = f"links.{i}"
        if not isinstance(link, Mapping):
            raise InputError(f"{source}: {where}: needs a mapping")
        bad = sorted(map(str, set(link) - _DH_LINK_FIELDS))
        if bad:
            raise InputError(
                f"{source}: {where}.{safe_label(bad[0])}: unknown field; known: "
                + ", ".join(sorted(_DH_LINK_FIELDS))
            )
        kind = link.get("type", "revolute")
        if kind not in JOINT_KINDS:
            raise InputError(
                f"{source}: {where}.type: unsupported joint type; known: revolute, prismatic"
            )
        a = _number(source, f"{where}.a", link.get("a", 0.0), maximum=MAX_LENGTH_M)
        d = _number(source, f"{where}.d", link.get("d", 0.0), maximum=MAX_LENGTH_M)
        alpha = _number(source, f"{where}.alpha", link.get("alpha", 0.0), maximum=MAX_ANGLE)
        offset = _number(source, f"{where}.offset", link.get("offset", 0.0), maximum=MAX_ANGLE)
        limits = link.get("limits", [-math.inf, math.inf])
        if not isinstance(limits, Sequence) or isinstance(limits, str) or len(limits) != 2:
            raise InputError(f"{source}: {where}.limits: needs [lower, upper]")
        lower, upper = (_limit(source, f"{where}.limits.{k}", v) for k, v in enumerate(limits))
        if not lower < upper:
            raise InputError(f"{source}: {where}.limits: lower {lower} is not below upper {upper}")
        mass = _number(source, f"{where}.mass", link.get("mass", 0.0), positive=True,
                       maximum=MAX_MASS_KG)  # fmt: skip
        com = _vector(source, f"{where}.com", link.get("com", [0.0, 0.0, 0.0]), 3)
        inertia = _inertia(source, f"{where}.inertia", link.get("inertia", {}))
        armature = _number(source, f"{where}.armature", link.get("armature", 0.0), positive=True)
        # Rz(θ) and Tz(d) commute, so the joint's motion comes last for both kinds (a prismatic
        # joint's θ is its constant offset)
        joint_fixed: Placement = (rot_z(offset), np.array([0.0, 0.0, d]))
        if convention == "standard":
            placement = compose(previous, joint_fixed)
            link_frame: Placement = (rot_x(alpha), np.array([a, 0.0, 0.0]))
            previous = link_frame
        else:
            placement = compose((rot_x(alpha), np.array([a, 0.0, 0.0])), joint_fixed)
            link_frame = (np.eye(3), np.zeros(3))
        inertial = body_parameters(mass, com, inertia, *link_frame)
        joints.append(Joint(
            safe_label(link.get("name", f"joint{i + 1}")), kind, placement[0], placement[1],
            np.array([0.0, 0.0, 1.0]), lower, upper, inertial, armature,
        ))  # fmt: skip
        frames.append(link_frame)
    chain = Chain(safe_label(table.get("name", Path(source).stem), 64), tuple(joints), gravity,
                  source, tuple(frames), flange_placement)  # fmt: skip
    consistency = table.get("physical_consistency", "full")
    if consistency not in ("full", "semidefinite"):
        raise InputError(f"{source}: physical_consistency: needs 'full' or 'semidefinite'")
    return check_physics(chain, triangle=consistency == "full")


def _limit(source: str, where: str, value: Any) -> float:
    """A joint limit: a finite number, or ±∞ (``.inf``) for none."""
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isinf(value):
        return float(value)
    return _number(source, where, value)


# --- URDF (through pinocchio) -----------------------------------------------------------------

#: pinocchio joint models robtrack maps, with their kind and axis (None: the joint's own)
_PINOCCHIO_JOINTS = {
    "JointModelRX": ("revolute", (1.0, 0.0, 0.0)),
    "JointModelRY": ("revolute", (0.0, 1.0, 0.0)),
    "JointModelRZ": ("revolute", (0.0, 0.0, 1.0)),
    "JointModelRevoluteUnaligned": ("revolute", None),
    "JointModelPX": ("prismatic", (1.0, 0.0, 0.0)),
    "JointModelPY": ("prismatic", (0.0, 1.0, 0.0)),
    "JointModelPZ": ("prismatic", (0.0, 0.0, 1.0)),
    "JointModelPrismaticUnaligned": ("prismatic", None),
}


def import_pinocchio() -> Any:
    """pinocchio, or an InputError that says how to install it."""
    try:
        import pinocchio
    except ImportError:
        raise InputError(
            "reading a URDF needs pinocchio: pip install 'robtrack[pin]' (the PyPI package 'pin')"
        ) from None
    return pinocchio


def chain_from_pinocchio(model: Any, source: str) -> Chain:
    """A :class:`Chain` from a pinocchio ``Model`` of a serial chain (InputError otherwise),
    held to :func:`check_physics` like a DH table."""
    joints = []
    if model.njoints - 1 > MAX_JOINTS:
        raise InputError(
            f"{source}: {model.njoints - 1} joints, robtrack builds at most {MAX_JOINTS}"
        )
    for j in range(1, model.njoints):
        name = safe_label(model.names[j])
        shortname = model.joints[j].shortname()
        if shortname not in _PINOCCHIO_JOINTS:
            raise InputError(
                f"{source}: joint {name!r}: unsupported joint type {shortname} (robtrack builds "
                "serial chains of revolute and prismatic joints; continuous, spherical, planar "
                "and floating joints are not supported)"
            )
        if model.parents[j] != j - 1:
            raise InputError(
                f"{source}: joint {name!r}: not a serial chain (its parent is "
                f"{safe_label(model.names[model.parents[j]])!r}, not the previous joint)"
            )
        kind, axis = _PINOCCHIO_JOINTS[shortname]
        if axis is None:
            axis = tuple(np.asarray(model.joints[j].extract().axis, dtype=float))
        placement = model.jointPlacements[j]
        lower = float(model.lowerPositionLimit[j - 1])
        upper = float(model.upperPositionLimit[j - 1])
        joints.append(Joint(
            name, kind, np.array(placement.rotation), np.array(placement.translation),
            np.array(axis), lower if np.isfinite(lower) and lower > -1e300 else -math.inf,
            upper if np.isfinite(upper) and upper < 1e300 else math.inf,
            np.array(model.inertias[j].toDynamicParameters()), float(model.armature[j - 1]),
        ))  # fmt: skip
    if not joints:
        raise InputError(f"{source}: no movable joints")
    frames = tuple((np.eye(3), np.zeros(3)) for _ in joints)
    chain = Chain(safe_label(model.name or Path(source).stem, 64), tuple(joints),
                  np.array(model.gravity.linear), source, frames)  # fmt: skip
    return check_physics(chain)


@contextmanager
def _native_stderr_silenced() -> Iterator[None]:
    """Silence file descriptor 2 for a while: urdfdom prints its parse errors there from C++,
    around robtrack's own one-line error."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


#: the numeric attributes of URDF elements robtrack reads (each must hold finite numbers)
_URDF_NUMBERS = {
    "mass": ("value",),
    "inertia": ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
    "origin": ("xyz", "rpy"),
    "axis": ("xyz",),
    "limit": ("lower", "upper"),
    "dynamics": ("damping", "friction"),
}


def _finite_numbers(text: str) -> bool:
    try:
        return all(math.isfinite(float(word)) for word in text.split()) and bool(text.split())
    except ValueError:
        return False


class _ScanRefusalError(Exception):
    """Raised from the XML scan's handlers to stop it at the first limit passed."""


def scan_urdf(text: str, source: str, limits: DescriptionLimits) -> None:
    """Check a URDF's XML before pinocchio sees it (InputError, naming the line): well-formed,
    no DOCTYPE or entity declarations (no external or expanding entities), a ``<robot>`` root,
    nesting and the number of ``<link>``/``<joint>`` elements within ``limits``. expat streams
    the text, so a huge or deep file is refused at the element that passes the limit."""
    from xml.parsers import expat

    parser = expat.ParserCreate()
    depth, counted = 0, 0

    def start(tag: str, attributes: Any) -> None:
        nonlocal depth, counted
        depth += 1
        if depth == 1 and tag != "robot":
            raise _ScanRefusalError("the root element is not <robot>")
        if depth > limits.depth:
            raise _ScanRefusalError(f"elements nested deeper than {limits.depth} "
                            "(robot.description_limits.depth)")  # fmt: skip
        for name in _URDF_NUMBERS.get(tag, ()):
            if name in attributes and not _finite_numbers(attributes[name]):
                # urdfdom would drop the element with a message and build a massless body
                raise _ScanRefusalError(f"<{tag}> {name}: needs finite numbers")
        if depth == 2 and tag in ("link", "joint"):
            counted += 1
            if counted > limits.links:
                raise _ScanRefusalError(f"more than {limits.links} <link> and <joint> elements "
                                "(robot.description_limits.links)")  # fmt: skip

    def end(tag: str) -> None:
        nonlocal depth
        depth -= 1

    def refuse_doctype(*_: Any) -> None:
        raise _ScanRefusalError("a DOCTYPE or entity declaration (robtrack reads plain URDF only)")

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = refuse_doctype
    parser.EntityDeclHandler = refuse_doctype
    try:
        parser.Parse(text, True)
    except _ScanRefusalError as exc:
        raise InputError(f"{source}: line {parser.CurrentLineNumber}: {exc}") from None
    except expat.ExpatError as exc:
        # expat's own words (e.g. "not well-formed (invalid token)"), never the file's text
        reason = expat.ErrorString(exc.code)
        raise InputError(f"{source}: line {exc.lineno}: not well-formed XML ({reason})") from None


def chain_from_urdf(path: str | Path, limits: DescriptionLimits | None = None) -> Chain:
    """A :class:`Chain` from a URDF file, scanned (:func:`scan_urdf`) and parsed by pinocchio."""
    limits = limits or DescriptionLimits()
    path = Path(path)
    text = _read_description(path, limits)
    scan_urdf(text, str(path), limits)
    pin = import_pinocchio()
    try:
        with _native_stderr_silenced():
            model = pin.buildModelFromXML(text)
    except Exception:  # pinocchio's text quotes the file: say only that it failed
        raise InputError(f"{path}: not a URDF pinocchio can read") from None
    return chain_from_pinocchio(model, str(path))


def _read_description(path: Path, limits: DescriptionLimits) -> str:
    from robtrack.files import read_regular_file

    return read_regular_file(path, limits.bytes, "robot.description_limits.bytes")


def pinocchio_inertia(parameters: np.ndarray) -> Any:
    """A pinocchio ``Inertia`` from 10 inertial parameters, a massless body (PUMA link 1's
    m1 = 0) included: ``FromDynamicParameters`` divides by the mass."""
    pin = import_pinocchio()
    if parameters[0] != 0.0:
        return pin.Inertia.FromDynamicParameters(np.asarray(parameters, dtype=float))
    xx, xy, yy, xz, yz, zz = parameters[4:10]
    rotational = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    return pin.Inertia(0.0, np.zeros(3), rotational)


def to_pinocchio(chain: Chain) -> Any:
    """The pinocchio ``Model`` of a chain (for checking robtrack's dynamics against it)."""
    pin = import_pinocchio()
    model = pin.Model()
    parent = 0
    for joint in chain.joints:
        axis = joint.axis
        if joint.kind == "revolute":
            joint_model = pin.JointModelRevoluteUnaligned(*axis)
        else:
            joint_model = pin.JointModelPrismaticUnaligned(*axis)
        placement = pin.SE3(joint.rotation, joint.translation)
        parent = model.addJoint(parent, joint_model, placement, joint.name)
        model.appendBodyToJoint(parent, pinocchio_inertia(joint.inertial), pin.SE3.Identity())
    model.armature = np.array([joint.armature for joint in chain.joints])
    model.gravity = pin.Motion(np.asarray(chain.gravity, dtype=float), np.zeros(3))
    return model


# --- sources ----------------------------------------------------------------------------------


def shipped_robots() -> list[str]:
    """Names of the robot descriptions shipped with robtrack."""
    return sorted(p.stem for p in ROBOTS_DIR.iterdir() if p.suffix in (".yaml", ".urdf"))


def resolve_description(description: str, base_dir: Path | None = None) -> Path:
    """The file a ``robot.description`` names: a shipped robot or a path (relative paths from
    ``base_dir``, the scenario file's folder), with symbolic links resolved. The file itself
    must be a regular .urdf, .yaml or .yml file: a link named ``x.urdf`` that points at any
    other file is refused before it is read, so no error can quote that file."""
    for suffix in (".yaml", ".urdf"):
        shipped = ROBOTS_DIR / f"{description}{suffix}"
        if "/" not in description and shipped.is_file():
            return shipped
    path = Path(description).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    shown = safe_label(description, 80)
    if path.suffix not in DESCRIPTION_SUFFIXES:
        raise InputError(f"{shown!r} is neither a shipped robot "
                         f"({', '.join(shipped_robots())}) nor a .urdf/.yaml file")  # fmt: skip
    try:
        resolved = path.resolve(strict=True)
    except (OSError, RuntimeError):
        raise InputError(f"{path}: file not found") from None
    if resolved.suffix not in DESCRIPTION_SUFFIXES:
        raise InputError(f"{path}: a link to a file that is not a .urdf or .yaml file")
    if not resolved.is_file():
        raise InputError(f"{path}: not a regular file")
    return resolved


#: the file kinds a robot description may be
DESCRIPTION_SUFFIXES = (".yaml", ".yml", ".urdf")


def load_chain(path: str | Path, limits: DescriptionLimits | None = None) -> Chain:
    """The chain of a description file (.urdf or DH .yaml), cached by path, modification and
    limits."""
    path = Path(path).resolve()
    stat = path.stat()
    return _load_chain(str(path), stat.st_mtime_ns, stat.st_size, limits or DescriptionLimits())


@lru_cache(maxsize=32)
def _load_chain(path: str, mtime: int, size: int, limits: DescriptionLimits) -> Chain:
    if path.endswith(".urdf"):
        return chain_from_urdf(path, limits)
    from robtrack.yaml_files import read_yaml

    return chain_from_dh(read_yaml(path, max_bytes=limits.bytes), path)
