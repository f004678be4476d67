"""The example law stated independently in numpy, for robtrack's contract tests."""

from __future__ import annotations

import numpy as np


def pi_velocity(sc, t, q, e, s, qd, dqd, ddqd, state):
    """(τ, d/dt ∫e dt) with every component of ∫e dt equal to ``state``."""
    c = sc.controller
    M0, kp, kv = np.asarray(c.M0), np.asarray(c.kp), np.asarray(c.kv)
    kp = kp if kp.ndim == 2 else np.diag(np.broadcast_to(kp, q.shape))
    kv = kv if kv.ndim == 2 else np.diag(np.broadcast_to(kv, q.shape))
    v = ddqd - kp @ e - kv @ s - c.ki * np.full(q.shape, state)
    return M0 @ v, e
