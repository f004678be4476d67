"""The serial-chain model's ``aux`` layout: shared by the description that fills it
(:meth:`robtrack.chain.Chain.model_data`) and the compiled model that reads it
(:mod:`robtrack.models.serial_chain`). Plain integers: this module compiles nothing."""

from __future__ import annotations

#: θ entries per joint (10 inertial parameters and the armature)
PARAMETERS_PER_JOINT = 11
#: constants per joint in ``aux``: E (9), r (3), axis (3), kind (1)
CONSTANTS_PER_JOINT = 16
_KINEMATICS = 12  # per joint: R (9), p (3)
_WORK = 18  # per joint: velocity (6), acceleration (6), force (6)
_V, _A, _F = 0, 6, 12
_VECTORS = 4  # n-vectors: a rate, the torques, a second rate, a third rate
_TRIG = 3  # per joint, for generated code: the q its trigonometry is of, sin q and cos q
#: the generated functions' addresses in aux (robtrack.compiled.chain_code.FUNCTIONS; 0: none)
CODE_INERTIA, CODE_GRAVITY, CODE_BIAS_SUBTRACT, CODE_PROJECTION, CODE_CORIOLIS, CODE_REGRESSOR = (
    range(6)
)
CODE_SLOTS = 6
#: the row length [doubles] the generated regressor writes (the full regressor's, W = [Y, f])
_REGRESSOR_ROW = PARAMETERS_PER_JOINT + 3
#: aux doubles per joint and fixed (see :func:`aux_size`): gravity, the base's motion, a 6-vector,
#: the generated code's addresses
AUX_PER_JOINT = 1 + CONSTANTS_PER_JOINT + _KINEMATICS + _WORK + _VECTORS + _TRIG
AUX_FIXED = 3 + 12 + 6 + CODE_SLOTS


def aux_size(n: int) -> int:
    """Doubles of ``aux`` the chain uses for n joints."""
    return AUX_PER_JOINT * n + AUX_FIXED


def code_start(n: int) -> int:
    """Where the generated code's part of aux starts (:func:`code_offsets`): its last doubles."""
    return aux_size(n) - CODE_SLOTS - _TRIG * n
