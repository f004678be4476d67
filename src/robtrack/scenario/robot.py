"""The ``robot`` section: the model or a description (URDF or DH), its loads and payloads."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    model_validator,
)

from robtrack.chain import CEILING_BYTES, CEILING_DEPTH, CEILING_LINKS
from robtrack.errors import InputError
from robtrack.scenario.fields import NonNegative, Strict, Vector, _check_physical


class Load(BaseModel):
    """One load (subsystem σ): the model's physical parameters and the friction α (eq. 2)."""

    model_config = ConfigDict(extra="allow", strict=True, allow_inf_nan=False)

    name: str | None = None
    alpha: list[NonNegative] = Field(
        description="friction [α0_1, α1_1, α2_1, α0_2, …] (N·m, N·m·s^½, N·m·s), each ≥ 0"
    )


class Payload(Strict):
    """A rigid payload a load σ carries (the ``serial_chain`` model): its parameters are added to
    those of the link it sits on."""

    mass: NonNegative = Field(description="[kg]")
    com: Vector = Field([0.0, 0.0, 0.0], description="centre of mass [m] in the link's frame")
    inertia: dict[str, float] = Field(
        default_factory=dict,
        description="inertia about the centre of mass [kg·m²]: xx, yy, zz, xy, xz, yz (0 if not "
        "given)",
    )
    link: int | Literal["flange"] = Field(
        "flange", description="the link (1 … n) or the flange the payload is fixed to"
    )

    @model_validator(mode="after")
    def _check(self) -> Payload:
        if len(self.com) != 3:
            raise ValueError(f"com: needs 3 values, got {len(self.com)}")
        from robtrack.chain import INERTIA_ENTRIES, inertia_matrix, is_positive_semidefinite

        unknown = sorted(set(self.inertia) - set(INERTIA_ENTRIES))
        if unknown:
            raise ValueError(f"inertia.{unknown[0]}: unknown; known: {', '.join(INERTIA_ENTRIES)}")
        if not is_positive_semidefinite(inertia_matrix(self.inertia)):
            raise ValueError("inertia: not positive semi-definite")
        return self

    def as_chain_payload(self) -> Any:
        """This payload as a :class:`robtrack.chain.Payload`."""
        from robtrack.chain import Payload as ChainPayload

        return ChainPayload(self.mass, np.array(self.com, dtype=float), self.inertia, self.link)


class DescriptionLimits(Strict):
    """Limits on a robot description file (:class:`robtrack.chain.DescriptionLimits`)."""

    # a scenario may lower a limit, and raise it only up to robtrack's compiled-in ceiling
    bytes: int = Field(4_000_000, gt=0, le=CEILING_BYTES, description="file size [bytes]")
    links: int = Field(256, gt=0, le=CEILING_LINKS,
                       description="URDF <link> and <joint> elements")  # fmt: skip
    depth: int = Field(32, gt=0, le=CEILING_DEPTH, description="XML nesting depth")

    def as_chain_limits(self) -> Any:
        from robtrack.chain import DescriptionLimits as ChainLimits

        return ChainLimits(self.bytes, self.links, self.depth)


class Robot(Strict):
    """The robot model and its loads: Table 1 as the list of subsystems σ = 1..N."""

    model: str = "planar2"
    description: str | None = Field(
        None,
        description="serial_chain only: a shipped robot (puma560, panda, planar2) or a .urdf or "
        "DH .yaml file (relative to the scenario file)",
    )
    description_limits: DescriptionLimits = Field(
        default_factory=lambda: DescriptionLimits(),
        description="what robtrack reads of a robot description before refusing it",
    )
    loads: list[Load] = Field(min_length=1)

    @model_validator(mode="after")
    def _check_loads(self) -> Robot:
        from robtrack.models import MODELS

        if self.model not in MODELS:
            raise ValueError(f"unknown model {self.model!r}; known: {', '.join(MODELS)}")
        spec = MODELS[self.model]
        if spec.described:
            return self._check_described()
        if self.description is not None:
            raise ValueError(
                f"description: only the serial_chain model reads one, not {self.model}"
            )
        joints = set()
        for i, load in enumerate(self.loads):
            given = set(load.model_extra or {})
            missing = [f for f in spec.load_fields if f not in given]
            unknown = sorted(given - set(spec.load_fields))
            if missing:
                raise ValueError(f"loads.{i}: missing {', '.join(missing)} for model {self.model}")
            if unknown:
                raise ValueError(f"loads.{i}: unknown field {unknown[0]!r} for model {self.model}")
            for name in spec.load_fields:
                _check_physical(
                    f"loads.{i}.{name}", (load.model_extra or {})[name],
                    vector=name in spec.vector_fields, zero_ok=name in spec.zero_allowed,
                )  # fmt: skip
            n = spec.joints(load.model_extra or {})
            _check_friction(i, load, n)
            joints.add(n)
        if len(joints) > 1:
            raise ValueError("loads: all loads must have the same number of joints")
        return self

    def _check_described(self) -> Robot:
        if self.description is None:
            raise ValueError(f"description: the {self.model} model needs a robot description")
        chain = self.chain  # loads and checks the file (InputError → ValueError below)
        for i, load in enumerate(self.loads):
            extra = dict(load.model_extra or {})
            unknown = sorted(set(extra) - {"payload"})
            if unknown:
                raise ValueError(f"loads.{i}: unknown field {unknown[0]!r} for model {self.model}")
            payload = extra.get("payload")
            if payload is not None:
                try:
                    parsed = Payload.model_validate(payload)
                except ValidationError as exc:
                    first = exc.errors()[0]
                    loc = ".".join(str(p) for p in first["loc"])
                    msg = first["msg"].removeprefix("Value error, ")
                    raise ValueError(
                        f"loads.{i}.payload{'.' + loc if loc else ''}: {msg}"
                    ) from None
                if parsed.link != "flange" and not 1 <= parsed.link <= chain.n:
                    raise ValueError(
                        f"loads.{i}.payload.link: {chain.name} has links 1 … {chain.n}, "
                        f"not {parsed.link}"
                    )
            _check_friction(i, load, chain.n)
        return self

    @property
    def chain(self) -> Any:
        """The :class:`robtrack.chain.Chain` of ``description`` (serial_chain only)."""
        from robtrack.chain import load_chain, resolve_description

        if self.description is None:
            raise ValueError(f"the {self.model} model has no robot description")
        try:
            return load_chain(resolve_description(self.description),
                              self.description_limits.as_chain_limits())  # fmt: skip
        except InputError as exc:
            raise ValueError(f"description: {exc}") from None

    def payloads(self) -> list[Any]:
        """Each load's payload (a :class:`robtrack.chain.Payload` or None), serial_chain only."""
        given = [(load.model_extra or {}).get("payload") for load in self.loads]
        return [None if p is None else Payload.model_validate(p).as_chain_payload() for p in given]

    @property
    def joints(self) -> int:
        from robtrack.models import MODELS

        if MODELS[self.model].described:
            return self.chain.n
        return MODELS[self.model].joints(self.loads[0].model_extra or {})

    @property
    def n_theta(self) -> int:
        """m, the number of rigid-body parameters θ (11 per joint for a serial chain)."""
        from robtrack.models import MODELS
        from robtrack.models.chain_aux import PARAMETERS_PER_JOINT

        spec = MODELS[self.model]
        if spec.parameters is None:
            return PARAMETERS_PER_JOINT * self.joints
        return spec.parameters(self.loads[0].model_extra or {})


def _check_friction(i: int, load: Load, n: int) -> None:
    if len(load.alpha) != 3 * n:
        raise ValueError(f"loads.{i}.alpha: needs 3n = {3 * n} values, got {len(load.alpha)}")
