"""What kind of motion a Poincare section shows: period-n, quasi-periodic or chaotic.

``find_period`` looks for the smallest n (up to 8) with ``x[k + n] == x[k]`` for every point of
the section within a stated tolerance. Two published tests split the rest:

- ``largest_lyapunov``: the largest Lyapunov exponent by Benettin's method (G. Benettin et al.,
  Meccanica 15, 1980): a nearby trajectory, renormalised to its initial distance after each
  interval; positive for chaos, zero or negative for quasi-periodic motion.
- ``zero_one_test``: Gottwald and Melbourne's 0-1 test (the correlation method with the
  oscillation term removed: "On the implementation of the 0-1 test for chaos", SIAM J. Appl.
  Dyn. Syst. 8, 2009), K near 0 for regular motion and near 1 for chaos. It needs the series
  alone, but a quasi-periodic series on a torus of several frequencies with a rough shape
  needs many points before K falls: the rotor's low speeds (cage, two ball-pass and the defect
  frequencies, sharp defect pulses) read as chaotic at 800 revolutions while nearby
  trajectories converge. The bifurcation sweep therefore decides by the Lyapunov exponent and
  reports K beside it.

``classify_motion`` combines them. Pure numpy: these run once per speed on a few hundred points.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from brsbench.errors import UserError

#: The motion classes, in the order the bifurcation tables list them.
MOTIONS = ("period-1", "period-n", "quasi-periodic", "chaotic")


def _as_channels(x: np.ndarray, name: str = "x") -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] < 2:
        raise UserError(f"{name} must be a section of shape (n_points,) or (n_channels, "
                        f"n_points) with n_points >= 2, got shape {np.shape(x)}")
    if not np.isfinite(a).all():
        raise UserError(f"{name} holds NaN or infinite values; the motion cannot be classified")
    return a


def find_period(x: np.ndarray, max_period: int = 8, rtol: float = 1e-3, atol: float = 0.0,
                scale: np.ndarray | float | None = None) -> int | None:
    """The smallest period n <= ``max_period`` of a section, or None if it has none.

    ``x``: the section, shape ``(n_points,)`` or ``(n_channels, n_points)`` (every channel must
    repeat). The section is period-n when ``|x[c, k + n] - x[c, k]| <= atol + rtol * scale[c]``
    for every point k and channel c, checked over all its ``n_points - n`` pairs (so a section
    needs at least ``2 max_period`` points). ``scale``: the motion's size per channel (the
    bifurcation sweep passes the peak-to-peak of the whole orbit, since a period-1 section has
    no spread of its own); default the section's own peak-to-peak.
    """
    a = _as_channels(x)
    if not (isinstance(max_period, (int, np.integer)) and max_period >= 1):
        raise UserError(f"max_period must be an integer >= 1, got {max_period!r}")
    if a.shape[1] < 2 * max_period:
        raise UserError(f"a section of {a.shape[1]} points cannot show periods up to "
                        f"max_period={max_period}; record at least {2 * max_period} "
                        "revolutions (revolutions=)")
    if rtol < 0 or atol < 0:
        raise UserError(f"rtol and atol must be >= 0, got rtol={rtol!r}, atol={atol!r}")
    s = np.ptp(a, axis=1) if scale is None else np.broadcast_to(
        np.asarray(scale, dtype=np.float64), (a.shape[0],))
    tol = (atol + rtol * s)[:, None]
    for n in range(1, max_period + 1):
        if np.all(np.abs(a[:, n:] - a[:, :-n]) <= tol):
            return n
    return None


def zero_one_test(x: np.ndarray, n_c: int = 100, seed: int = 0) -> float:
    """Gottwald and Melbourne's 0-1 test for chaos on a scalar series: K in about [0, 1].

    For ``n_c`` frequencies c drawn uniformly in (pi/5, 4 pi/5) (away from resonances with the
    series' own frequencies), the series drives the translation variables
    ``p(n) = sum_j x_j cos(j c)``, ``q(n) = sum_j x_j sin(j c)``; their mean square
    displacement ``M_c(n)`` is bounded for regular motion and grows linearly for chaos. With the
    oscillatory term ``(E x)^2 (1 - cos n c) / (1 - cos c)`` removed, ``K_c`` is the correlation
    of ``D_c(n)`` with n for ``n <= N / 10``, and K their median. Periodic and quasi-periodic
    series give K near 0, chaotic ones near 1; a series needs a few hundred points (more for
    quasi-periodic motion on a torus of several frequencies). The c draws are seeded: the same
    series gives the same K.
    """
    a = np.asarray(x, dtype=np.float64).ravel()
    if a.size < 20 or not np.isfinite(a).all():
        raise UserError(f"the 0-1 test needs a finite series of at least 20 points, got "
                        f"{a.size} points" + ("" if np.isfinite(a).all() else " with NaN/inf"))
    n_pts = a.size
    sd = a.std()
    if sd == 0.0 or sd <= 1e-12 * max(np.abs(a).max(), 1e-300):
        return 0.0  # a constant series: a fixed point
    phi = (a - a.mean()) / sd
    n_cut = max(n_pts // 10, 2)
    rng = np.random.default_rng(seed)
    cs = rng.uniform(np.pi / 5, 4 * np.pi / 5, size=n_c)
    j = np.arange(1, n_pts + 1)
    n = np.arange(1, n_cut + 1)
    ks = np.empty(n_c)
    mean2 = phi.mean() ** 2  # zero up to round-off after centring; kept as in the paper
    for i, c in enumerate(cs):
        p = np.cumsum(phi * np.cos(j * c))
        q = np.cumsum(phi * np.sin(j * c))
        m = np.empty(n_cut)
        for k, nn in enumerate(n):
            dp = p[nn:] - p[:-nn]
            dq = q[nn:] - q[:-nn]
            m[k] = np.mean(dp * dp + dq * dq)
        d = m - mean2 * (1.0 - np.cos(n * c)) / (1.0 - np.cos(c))
        if np.ptp(d) == 0.0:
            ks[i] = 0.0
        else:
            ks[i] = np.corrcoef(n, d)[0, 1]
    return float(np.median(ks))


def largest_lyapunov(advance: Callable[[np.ndarray, np.ndarray, int], tuple],
                     y0: np.ndarray, d0: float, n_intervals: int, tau: np.ndarray | float = 1.0,
                     weights: np.ndarray | None = None, direction: np.ndarray | None = None
                     ) -> np.ndarray:
    """The largest Lyapunov exponent of one or many systems by Benettin's method.

    ``y0``: reference states, shape ``(n_systems, n_state)`` (or ``(n_state,)``). A companion
    starts ``d0`` away along ``direction`` (default: every weighted component alike);
    ``advance(y, y_near, i)`` returns both sets of states one interval later (interval ``i``,
    of length ``tau``, per system). After each interval the distance d (the norm of
    ``weights * (y_near - y)``) is logged and the companion pulled back to ``d0`` along the
    same direction. Returns ``sum(ln(d / d0)) / (n_intervals tau)`` per system: in the inverse
    units of ``tau`` (per iteration for a map with ``tau=1``).
    """
    y = np.array(y0, dtype=np.float64, ndmin=2)
    n_sys, n_state = y.shape
    if not (isinstance(n_intervals, (int, np.integer)) and n_intervals >= 1):
        raise UserError(f"n_intervals must be an integer >= 1, got {n_intervals!r}")
    if not (np.isfinite(d0) and d0 > 0):
        raise UserError(f"d0 must be a distance > 0, got {d0!r}")
    w = np.ones(n_state) if weights is None else np.asarray(weights, dtype=np.float64)
    e = (1.0 / w) if direction is None else np.asarray(direction, dtype=np.float64)
    e = np.broadcast_to(e, (n_sys, n_state))
    e = e / np.linalg.norm(w * e, axis=1, keepdims=True)
    yn = y + d0 * e
    total = np.zeros(n_sys)
    for i in range(int(n_intervals)):
        y, yn = advance(y, yn, i)
        y = np.asarray(y, dtype=np.float64).reshape(n_sys, n_state)
        yn = np.asarray(yn, dtype=np.float64).reshape(n_sys, n_state)
        dy = yn - y
        d = np.linalg.norm(w * dy, axis=1)
        if not np.all(np.isfinite(d)):
            raise UserError(f"interval {i}: a trajectory became NaN or infinite")
        # a companion that landed on the reference (a superstable point) keeps the floor
        d = np.maximum(d, np.finfo(float).tiny)
        total += np.log(d / d0)
        safe = np.where(d > np.finfo(float).tiny, d, 1.0)[:, None]
        yn = y + np.where(d[:, None] > np.finfo(float).tiny, dy * (d0 / safe), d0 * e)
    return total / (int(n_intervals) * np.broadcast_to(np.asarray(tau, dtype=np.float64),
                                                       (n_sys,)))


@dataclass(frozen=True)
class Motion:
    """A section's motion: ``kind`` one of ``MOTIONS``, ``period`` (n, or None when
    non-periodic), ``k`` the 0-1 test's K (the largest over channels), ``lyapunov`` the
    largest Lyapunov exponent per revolution (per iteration of the map) when it was measured."""

    kind: str
    period: int | None
    k: float | None
    lyapunov: float | None = None

    @property
    def label(self) -> str:
        """``period-3`` rather than the class ``period-n``; the class otherwise."""
        return f"period-{self.period}" if self.period else self.kind


def classify_motion(x: np.ndarray, max_period: int = 8, rtol: float = 1e-3, atol: float = 0.0,
                    scale: np.ndarray | float | None = None, lyapunov: float | None = None,
                    chaos_lyapunov: float = 0.01, chaos_k: float = 0.5,
                    n_c: int = 100) -> Motion:
    """Period-1 or period-n (n <= ``max_period``, see :func:`find_period` for the tolerance);
    else chaotic or quasi-periodic: by the largest Lyapunov exponent when one is given
    (chaotic when above ``chaos_lyapunov``, per revolution or iteration), otherwise by the 0-1
    test (chaotic when K > ``chaos_k`` on any channel). K is computed in both cases."""
    a = _as_channels(x)
    if not 0.0 < chaos_k < 1.0:
        raise UserError(f"chaos_k must be in (0, 1), got {chaos_k!r}; 0.5 splits the 0-1 "
                        "test's two outcomes evenly")
    if not (np.isfinite(chaos_lyapunov) and chaos_lyapunov >= 0):
        raise UserError(f"chaos_lyapunov must be >= 0 (per revolution), got {chaos_lyapunov!r}")
    lam = None if lyapunov is None else float(lyapunov)
    n = find_period(a, max_period=max_period, rtol=rtol, atol=atol, scale=scale)
    if n is not None:
        return Motion("period-1" if n == 1 else "period-n", n, None, lam)
    k = max(zero_one_test(row, n_c=n_c) for row in a)
    chaotic = lam > chaos_lyapunov if lam is not None else k > chaos_k
    return Motion("chaotic" if chaotic else "quasi-periodic", None, k, lam)
