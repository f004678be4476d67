"""Progress inside one run: how far the compiled kernel has simulated, while it runs.

The generated C kernel writes each recorded instant into the time buffer its caller allocated,
in order, and runs without the interpreter lock (a ctypes call). So a thread can read how far
it is without the kernel knowing: the buffer starts as NaN, and the last finite entry is the
simulated time reached. Nothing the kernel computes changes (the recorded entries overwrite
the NaN; the unrecorded tail is never returned). numba's kernel allocates its own buffers and
is not watched.
"""

from __future__ import annotations

import sys
import threading
from typing import Any

import numpy as np

#: seconds between two reads of the buffer (and redraws)
POLL_S = 0.2
#: a run that ends sooner shows no bar at all (a flash of a bar on every short run is noise)
SHOW_AFTER_S = 0.5


def reached(times: np.ndarray) -> float:
    """The simulated time [s] a kernel writing ``times`` in order has recorded (NaN-filled
    beyond): the last finite entry, 0 before the first."""
    unfilled = np.isnan(times)
    if not unfilled.any():
        return float(times[-1]) if times.size else 0.0
    first = int(unfilled.argmax())
    return float(times[first - 1]) if first > 0 else 0.0


class RunWatch:
    """A live bar on stderr of one run's simulated time against ``t_final`` [s]: pass it as
    ``watch`` to :func:`robtrack.simulate`; :meth:`close` stops it (the ``with`` form does)."""

    def __init__(self, t_final: float, label: str = "robtrack run") -> None:
        self.t_final = float(t_final)
        self.label = label
        self._times: np.ndarray | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def __call__(self, times: np.ndarray) -> None:
        """Called by the C kernel's runner with its NaN-filled time buffer, before the run."""
        self._times = times
        self._thread = threading.Thread(target=self._show, name="robtrack-run-progress",
                                        daemon=True)  # fmt: skip
        self._thread.start()

    def _show(self) -> None:
        if self._stop.wait(SHOW_AFTER_S):
            return
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        bar = Progress(TextColumn(self.label.replace("[", "\\[")), BarColumn(),
                       TextColumn("{task.completed:.1f} / {task.total:g} s simulated"),
                       TimeElapsedColumn(), console=Console(stderr=True),
                       transient=True)  # fmt: skip
        task = bar.add_task("", total=self.t_final)
        with bar:
            while True:
                times = self._times
                if times is not None:
                    bar.update(task, completed=min(reached(times), self.t_final))
                if self._stop.wait(POLL_S):
                    break

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        self._times = None

    def __enter__(self) -> RunWatch:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def terminal_watch(t_final: float, label: str = "robtrack run") -> Any:
    """A :class:`RunWatch` when stderr is a terminal, else None (logs stay as they were)."""
    return RunWatch(t_final, label) if sys.stderr.isatty() else None
