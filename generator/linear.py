"""The model linearised about its static equilibrium: mass, stiffness and damping matrices.

Coordinates are the ten displacements ``[x1..x5, y1..y5]``, and with flexible housings the
four housing displacements ``[xh_front, xh_rear, yh_front, yh_rear]`` after them
(docs/model.md section 10). The bearing stiffness is the tangent of the Hertz forces at the
equilibrium (with the cage at its start angle), so the eigenvalues of ``M^-1 K`` are the
natural frequencies of small motions about it. The sensor path (section 11) is driven by the
structure and does not load it, so it adds no mode here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import eigh

from brsbench.config import SimulateConfig, load

from . import _kernels as K
from .simulate import prepare


@dataclass
class LinearModel:
    """``M``, ``K``, ``C`` (nd x nd, SI; nd = 10, or 14 with housings) and the equilibrium
    ``q0`` (m) they were taken at."""

    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    q0: np.ndarray
    bearing_stiffness: dict

    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies in Hz, ascending (generalised eigenproblem K v = w^2 M v)."""
        w2 = eigh(self.K, self.M, eigvals_only=True)
        return np.sqrt(np.clip(w2, 0.0, None)) / (2.0 * np.pi)

    def modes(self) -> tuple[np.ndarray, np.ndarray]:
        """``(frequencies_hz, mode_shapes)``; column i of the shapes belongs to frequency i."""
        w2, v = eigh(self.K, self.M)
        return np.sqrt(np.clip(w2, 0.0, None)) / (2.0 * np.pi), v


def linearize(config: Any = None, **kwargs: Any) -> LinearModel:
    """Linearise the model of ``simulate(config, **kwargs)`` about its static equilibrium."""
    case = prepare(load(SimulateConfig, config, kwargs))
    nd = case.n_dof
    p, q0 = case.params, case.y0[:nd].copy()
    m = p[K.P_M:K.P_M + 5]
    Kmat = np.zeros((nd, nd))
    Cmat = np.zeros((nd, nd))
    K.stiffness_matrix(q0, p, Kmat)
    K.damping_matrix(p, Cmat)
    kb = {}
    masses = [m, m]
    if nd > 10:
        mh = [p[K.P_HOUS + b * K.HBLOCK + K.H_M] for b in range(2)]
        masses += [mh, mh]
    for b, name in ((0, "front"), (1, "rear")):
        node = 1 + 2 * b
        x, y = q0[node], q0[5 + node]
        if nd > 10:
            x, y = x - q0[10 + b], y - q0[12 + b]
        kxx, kxy, kyy = K.bearing_stiffness(x, y, 0.0, p, b, 0.0)
        kb[name] = {"kxx": kxx, "kxy": kxy, "kyy": kyy}
    return LinearModel(M=np.diag(np.concatenate(masses)), K=Kmat, C=Cmat, q0=q0,
                       bearing_stiffness=kb)
