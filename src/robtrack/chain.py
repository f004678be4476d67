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

#: where the shipped robot descriptions live
ROBOTS_DIR = Path(__file__).resolve().parent / "robots"
#: joint kinds the compiled model knows, with their code in the model's constants
JOINT_KINDS = {"revolute": 0, "prismatic": 1}
#: the largest chain robtrack builds (the scratch grows as n², the regressor as 11 n²)
MAX_JOINTS = 12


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
        from robtrack.models.serial_chain import PARAMETERS_PER_JOINT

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
        from robtrack.models.serial_chain import PARAMETERS_PER_JOINT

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
        :func:`robtrack.chain_code.addresses`; None: zeros, the generic model runs)."""
        from robtrack.models.serial_chain import CODE_SLOTS, aux_size, code_start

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
        from robtrack.models.serial_chain import PARAMETERS_PER_JOINT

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


def _number(source: str, where: str, value: Any, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{source}: {where}: needs a finite number, got {value!r}")
    if positive and value < 0:
        raise InputError(f"{source}: {where}: must be ≥ 0, got {value}")
    return float(value)


def _vector(source: str, where: str, value: Any, size: int) -> np.ndarray:
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != size:
        raise InputError(f"{source}: {where}: needs a list of {size} numbers, got {value!r}")
    return np.array([_number(source, f"{where}.{i}", v) for i, v in enumerate(value)])


def _inertia(source: str, where: str, value: Any) -> np.ndarray:
    names = INERTIA_ENTRIES
    if not isinstance(value, Mapping):
        raise InputError(f"{source}: {where}: needs a mapping of {', '.join(names)}")
    unknown = sorted(set(value) - set(names))
    if unknown:
        raise InputError(
            f"{source}: {where}.{unknown[0]}: unknown field; known: {', '.join(names)}"
        )
    matrix = inertia_matrix({k: _number(source, f"{where}.{k}", value.get(k, 0.0)) for k in names})
    if not is_positive_semidefinite(matrix):
        raise InputError(f"{source}: {where}: not positive semi-definite")
    return matrix


_DH_LINK_FIELDS = {"name", "type", "a", "d", "alpha", "offset", "limits", "mass", "com", "inertia",
                   "armature"}  # fmt: skip
_DH_FIELDS = {"name", "source", "convention", "gravity", "flange", "links", "notes"}


def chain_from_dh(table: Mapping[str, Any], source: str = "<dh>") -> Chain:
    """A :class:`Chain` from a DH table (the mapping of a DH YAML file; see docs/robots.md).

    Standard DH: link i's frame F_i is F_{i−1} Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i); robtrack's body
    frame B_i is F_{i−1} Rz(θ_i) Tz(d_i) (revolute; prismatic: the joint's d moves), so F_i sits
    at Tx(a_i) Rx(α_i) in B_i. Modified (Craig) DH: F_i = F_{i−1} Rx(α_{i−1}) Tx(a_{i−1})
    Rz(θ_i) Tz(d_i), which is B_i itself. θ_i = q_i + offset_i (revolute), d_i = d + q_i
    (prismatic).
    """
    unknown = sorted(set(table) - _DH_FIELDS)
    if unknown:
        raise InputError(
            f"{source}: {unknown[0]}: unknown field; known: {', '.join(sorted(_DH_FIELDS))}"
        )
    convention = table.get("convention")
    if convention not in ("standard", "modified"):
        raise InputError(
            f"{source}: convention: needs 'standard' or 'modified', got {convention!r}"
        )
    links = table.get("links")
    if not isinstance(links, Sequence) or isinstance(links, str) or not links:
        raise InputError(f"{source}: links: needs a non-empty list of links")
    if len(links) > MAX_JOINTS:
        raise InputError(
            f"{source}: links: {len(links)} links, robtrack builds at most {MAX_JOINTS}"
        )
    gravity = _vector(source, "gravity", table.get("gravity", [0.0, 0.0, -9.81]), 3)
    flange = table.get("flange", {}) or {}
    if not isinstance(flange, Mapping) or set(flange) - {"xyz", "rpy"}:
        raise InputError(f"{source}: flange: needs a mapping with xyz and rpy")
    flange_placement = (
        rpy_matrix(*_vector(source, "flange.rpy", flange.get("rpy", [0.0, 0.0, 0.0]), 3)),
        _vector(source, "flange.xyz", flange.get("xyz", [0.0, 0.0, 0.0]), 3),
    )
    joints, frames = [], []
    previous: Placement = (np.eye(3), np.zeros(3))  # F_{i−1} in B_{i−1} (standard DH)
    for i, link in enumerate(links):
        where = f"links.{i}"
        if not isinstance(link, Mapping):
            raise InputError(f"{source}: {where}: needs a mapping")
        bad = sorted(set(link) - _DH_LINK_FIELDS)
        if bad:
            raise InputError(
                f"{source}: {where}.{bad[0]}: unknown field; known: "
                + ", ".join(sorted(_DH_LINK_FIELDS))
            )
        kind = link.get("type", "revolute")
        if kind not in JOINT_KINDS:
            raise InputError(
                f"{source}: {where}.type: unsupported joint type {kind!r}; "
                "known: revolute, prismatic"
            )
        a = _number(source, f"{where}.a", link.get("a", 0.0))
        d = _number(source, f"{where}.d", link.get("d", 0.0))
        alpha = _number(source, f"{where}.alpha", link.get("alpha", 0.0))
        offset = _number(source, f"{where}.offset", link.get("offset", 0.0))
        limits = link.get("limits", [-math.inf, math.inf])
        if not isinstance(limits, Sequence) or len(limits) != 2:
            raise InputError(f"{source}: {where}.limits: needs [lower, upper]")
        lower, upper = (float(v) for v in limits)
        if not lower < upper:
            raise InputError(f"{source}: {where}.limits: lower {lower} is not below upper {upper}")
        mass = _number(source, f"{where}.mass", link.get("mass", 0.0), positive=True)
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
            str(link.get("name", f"joint{i + 1}")), kind, placement[0], placement[1],
            np.array([0.0, 0.0, 1.0]), lower, upper, inertial, armature,
        ))  # fmt: skip
        frames.append(link_frame)
    return Chain(str(table.get("name", source)), tuple(joints), gravity, source, tuple(frames),
                 flange_placement)  # fmt: skip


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
    """A :class:`Chain` from a pinocchio ``Model`` of a serial chain (InputError otherwise)."""
    joints = []
    if model.njoints - 1 > MAX_JOINTS:
        raise InputError(
            f"{source}: {model.njoints - 1} joints, robtrack builds at most {MAX_JOINTS}"
        )
    for j in range(1, model.njoints):
        name = model.names[j]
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
                f"{model.names[model.parents[j]]!r}, not the previous joint)"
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
    return Chain(str(model.name or Path(source).stem), tuple(joints),
                 np.array(model.gravity.linear), source, frames)  # fmt: skip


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


def chain_from_urdf(path: str | Path) -> Chain:
    """A :class:`Chain` from a URDF file, parsed by pinocchio."""
    pin = import_pinocchio()
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read ({exc})") from None
    try:
        with _native_stderr_silenced():
            model = pin.buildModelFromXML(text)
    except Exception as exc:  # pinocchio raises ValueError or RuntimeError with a long text
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: not a URDF pinocchio can read ({first})") from None
    return chain_from_pinocchio(model, str(path))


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
    ``base_dir``, the scenario file's folder)."""
    for suffix in (".yaml", ".urdf"):
        shipped = ROBOTS_DIR / f"{description}{suffix}"
        if "/" not in description and shipped.is_file():
            return shipped
    path = Path(description).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    if path.suffix not in (".yaml", ".yml", ".urdf"):
        raise InputError(f"{description!r} is neither a shipped robot "
                         f"({', '.join(shipped_robots())}) nor a .urdf/.yaml file")  # fmt: skip
    if not path.is_file():
        raise InputError(f"{path}: file not found")
    return path


def load_chain(path: str | Path) -> Chain:
    """The chain of a description file (.urdf or DH .yaml), cached by path and modification."""
    path = Path(path).resolve()
    stat = path.stat()
    return _load_chain(str(path), stat.st_mtime_ns, stat.st_size)


@lru_cache(maxsize=32)
def _load_chain(path: str, mtime: int, size: int) -> Chain:
    if path.endswith(".urdf"):
        return chain_from_urdf(path)
    from robtrack.scenario import read_yaml

    return chain_from_dh(read_yaml(path), path)
