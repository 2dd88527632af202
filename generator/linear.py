"""The model linearised about its static equilibrium: mass, stiffness and damping matrices.

Coordinates are the ten displacements ``[x1..x5, y1..y5]``. The bearing stiffness is the
tangent of the Hertz forces at the equilibrium (with the cage at its start angle), so the
eigenvalues of ``M^-1 K`` are the natural frequencies of small motions about it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import eigh

from . import _kernels as K
from .simulate import _prepare, _to_config


@dataclass
class LinearModel:
    """``M``, ``K``, ``C`` (10 x 10, SI) and the equilibrium ``q0`` (m) they were taken at."""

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
    prep = _prepare(_to_config(config, kwargs))
    p, q0 = prep.params, prep.y0[:10].copy()
    m = p[K.P_M:K.P_M + 5]
    ks = p[K.P_K:K.P_K + 4]
    cs = p[K.P_C:K.P_C + 4]
    M = np.diag(np.concatenate([m, m]))
    Kmat = np.zeros((10, 10))
    Cmat = np.zeros((10, 10))
    for i in range(4):
        for o in (0, 5):
            for mat, v in ((Kmat, ks[i]), (Cmat, cs[i])):
                mat[o + i, o + i] += v
                mat[o + i + 1, o + i + 1] += v
                mat[o + i, o + i + 1] -= v
                mat[o + i + 1, o + i] -= v
    kb = {}
    for b, name in ((0, "front"), (1, "rear")):
        node = 1 + 2 * b
        kxx, kxy, kyy = K.bearing_stiffness(q0[node], q0[5 + node], 0.0, p, b, 0.0)
        Kmat[node, node] += kxx
        Kmat[node, 5 + node] += kxy
        Kmat[5 + node, node] += kxy
        Kmat[5 + node, 5 + node] += kyy
        Cmat[node, node] += p[K.P_CN]
        Cmat[5 + node, 5 + node] += p[K.P_CN]
        kb[name] = {"kxx": kxx, "kxy": kxy, "kyy": kyy}
    return LinearModel(M=M, K=Kmat, C=Cmat, q0=q0, bearing_stiffness=kb)
