"""Packing one run into the kernel's three arrays (``lay``, ``par``, ``w``), as
:mod:`robtrack.compiled.abi` declares them."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from robtrack.compiled.abi import LAYOUT_SIZE, PAR_SEGMENTS, par_size
from robtrack.compiled.layout import INDEX, scratch_offsets_of

__all__ = ["pack"]


class _Packer:
    def __init__(self) -> None:
        self.chunks: list[np.ndarray] = []
        self.size = 0

    def add(self, values: Iterable[float] | np.ndarray) -> int:
        arr = np.ascontiguousarray(values, dtype=float).ravel()
        offset = self.size
        self.chunks.append(arr)
        self.size += arr.size
        return offset

    def array(self) -> np.ndarray:
        return np.concatenate(self.chunks) if self.chunks else np.zeros(0)


def pack(
    plant, trajectory, disturbance, observer, controller, state_size: int, sensing=None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lay, par, w) for the kernel from the named tuples of :mod:`robtrack.simulation`;
    ``state_size`` is the closed-loop state's length (the stage state's room in ``w``);
    ``sensing`` a :class:`robtrack.sensing.SensingArrays` (None: ideal, continuous)."""
    from robtrack.sensing import ideal_sensing

    n = plant.alpha.shape[1] // 3
    sensing = ideal_sensing(n) if sensing is None else sensing
    m = plant.n_theta
    p = m + 3 * n
    parts = {"plant": plant, "trajectory": trajectory, "disturbance": disturbance,
             "observer": observer, "controller": controller, "sensing": sensing}  # fmt: skip
    lay = np.zeros(LAYOUT_SIZE, dtype=np.int64)
    header = {
        "N": n, "N_THETA": m, "N_REG": p, "N_TRAJ_TERMS": trajectory.amplitude.shape[1],
        "N_DIST_TERMS": disturbance.terms.shape[0], "N_LOADS": plant.theta.shape[0],
        "MODEL": plant.model_id, "OBS_KIND": observer.kind, "CTRL_KIND": controller.kind,
        "SAMPLE_STEPS": sensing.sample_steps, "DELAY": sensing.delay, "NOISE_KEY": sensing.key,
    }  # fmt: skip
    for name, value in header.items():
        lay[INDEX[name]] = value
    sizes = {"n": n, "m": m, "p": p, "loads": plant.theta.shape[0],
             "traj": trajectory.amplitude.shape[1], "dist": disturbance.terms.shape[0]}  # fmt: skip
    packer = _Packer()
    for segment in PAR_SEGMENTS:
        part, attribute = segment.source.split(".")
        value = np.asarray(getattr(parts[part], attribute), dtype=float)
        if segment.size != "*" and value.size != par_size(segment.size, **sizes):
            raise ValueError(f"{segment.source}: {value.size} values, robtrack.compiled.abi "
                             f"declares {segment.name} of {segment.size}")  # fmt: skip
        lay[INDEX[segment.name]] = packer.add(value)
    # one trailing element, so that an empty last segment still has a valid offset
    packer.add([0.0])
    scratch = scratch_offsets_of(n, m)
    # the scratch, the stage state and its derivative, then the actuator's delayed commands
    # ((delay + 1) n) and its last output (n), zero before the first sample
    buffer = scratch.END + 2 * state_size
    lay[INDEX["ACTUATOR_BUFFER"]] = buffer
    work = np.zeros(buffer + (sensing.delay + 2) * n)
    # Nothing is cached yet: NaN equals no time or angle, and no load row is -1.
    work[scratch.SIGNAL_TIME] = work[scratch.BOUNDARY_TIME] = np.nan
    work[scratch.LOAD_ROW] = -1.0
    model_data = plant.model_data
    if model_data is None:  # nothing cached yet
        from robtrack.compiled.dynamics import MODEL_AUX_SIZE

        model_data = np.full(MODEL_AUX_SIZE, np.nan)
    if plant.chain is not None:  # the generated code's addresses are this process's
        from robtrack.compiled.chain_code import addresses

        model_data = plant.chain.model_data(addresses(plant.chain))
    room = scratch.END - scratch.MODEL_AUX
    if model_data.size > room:  # pragma: no cover - a model's bug, caught by the contracts
        raise ValueError(f"model data of {model_data.size} doubles, room for {room}")
    work[scratch.MODEL_AUX : scratch.MODEL_AUX + model_data.size] = model_data
    return lay, packer.array(), work
