"""How a record compares with a real machine's: the statistics of README "The CWRU rig".

One summary per record (a real file or a simulation), computed the same way for both: the
mean RMS and the median kurtosis of its windows, the share of its energy in frequency bands,
the prominence of the envelope-spectrum lines at the cage (FTF), ball-spin (BSF) and
ball-defect (2BSF) frequencies over the floor around them, and its strongest line above
1 kHz. ``compare`` puts the summaries of the real records and of simulated sources side by
side per condition and says whether each source's randomisation covers the real median.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from brsbench.errors import UserError

from .spectra import (ENVELOPE_BAND_HZ, amplitude_spectrum, band_shares, envelope_spectrum,
                      line_prominence, time_statistics)

#: the bands (Hz) whose energy shares are compared; 6 kHz is the Nyquist of a 12 kHz record
BANDS_HZ = (0.0, 1000.0, 2000.0, 3000.0, 4000.0, 6000.0)
#: the envelope lines compared, by their keys in ``characteristic_frequencies``
LINES = (("FTF", "fc"), ("BSF", "bsf"), ("2BSF", "fb"))


def band_names(edges: Sequence[float] = BANDS_HZ) -> list[str]:
    return [f"{a / 1000:g}-{b / 1000:g} kHz" for a, b in zip(edges[:-1], edges[1:])]


def record_summary(x: np.ndarray, sample_rate_hz: float, freqs: Mapping[str, float],
                   window: int = 2048, segment: int = 20480) -> dict:
    """The summary of one record ``x`` (1-D, m/s^2): its ``window``-sample windows' mean RMS
    and median kurtosis and mean band shares, the median over ``segment``-sample pieces of
    each envelope line's prominence (dB over the median floor within 2 % of it), and the
    frequency of its strongest line above 1 kHz."""
    x = np.asarray(x, dtype=np.float64)
    n_win = x.size // window
    if n_win < 1:
        raise UserError(f"a record of {x.size} samples holds no window of {window}")
    wins = x[:n_win * window].reshape(n_win, window)
    ts = time_statistics(wins)
    shares = band_shares(wins, sample_rate_hz, list(BANDS_HZ)).mean(axis=0)
    n_seg = max(1, x.size // segment)
    lines = {name: [] for name, _ in LINES}
    for k in range(n_seg):
        seg = x[k * segment:(k + 1) * segment]
        f, env = envelope_spectrum(seg, sample_rate_hz, ENVELOPE_BAND_HZ)
        for name, key in LINES:
            lines[name].append(20 * np.log10(line_prominence(f, env, freqs[key], 1)))
    f, amp = amplitude_spectrum(x[:n_seg * segment][:segment], sample_rate_hz)
    high = f > 1000.0
    return {"rms": float(ts["rms"].mean()), "kurtosis": float(np.median(ts["kurtosis"])),
            "shares": shares.tolist(),
            "lines_db": {k: float(np.median(v)) for k, v in lines.items()},
            "top_line_hz": float(f[high][np.argmax(amp[high])])}


def _values(summaries: Sequence[dict], quantity: str, healthy_rms: float = math.nan
            ) -> np.ndarray:
    if quantity in ("rms", "kurtosis", "top_line_hz"):
        return np.array([s[quantity] for s in summaries])
    if quantity == LEVEL:
        return np.array([s["rms"] for s in summaries]) / healthy_rms
    if quantity.startswith("share "):
        i = band_names().index(quantity[len("share "):])
        return np.array([s["shares"][i] for s in summaries])
    return np.array([s["lines_db"][quantity.split()[0]] for s in summaries])


#: a record's RMS over the median RMS of the same source's healthy records
LEVEL = "level re healthy"
#: the rows of the comparison, in order
QUANTITIES = (["rms", LEVEL, "kurtosis"] + [f"share {b}" for b in band_names()]
              + [f"{name} line dB" for name, _ in LINES])
#: the central share of a source's records that must hold the real median to cover it
CENTRAL = 0.90


def _healthy_rms(by_cond: Mapping[str, Sequence[dict]]) -> float:
    if "healthy" not in by_cond:
        return math.nan
    return float(np.median([s["rms"] for s in by_cond["healthy"]]))


def compare(real: Mapping[str, Sequence[dict]], sims: Mapping[str, Mapping[str, Sequence[dict]]]
            ) -> list[dict]:
    """Rows ``{quantity, condition, real: (median, lo, hi), <source>: (median, lo, hi),
    <source> central: (lo, hi), <source> inside: in | overlaps | out}`` per quantity and
    condition: ``real`` and each source of ``sims`` map a condition to its records' summaries.
    The source covers the real condition (``in``) when the real median lies within the
    source's central 90 % (its 5th to 95th percentile: randomisation must reach reality, not
    centre on it); ``overlaps``: it does not, but the real and simulated ranges overlap;
    ``out``: they are disjoint. ``level re healthy`` divides each record's RMS by its own
    source's median healthy RMS."""
    rows = []
    real_h = _healthy_rms(real)
    tail = 50.0 * (1.0 - CENTRAL)
    for q in QUANTITIES:
        for cond, recs in real.items():
            r = _values(recs, q, real_h)
            row = {"quantity": q, "condition": cond,
                   "real": (float(np.median(r)), float(r.min()), float(r.max()))}
            for name, by_cond in sims.items():
                if cond not in by_cond:
                    continue
                v = _values(by_cond[cond], q, _healthy_rms(by_cond))
                if not np.isfinite(v).all() or not np.isfinite(r).all():
                    continue
                med = float(np.median(r))
                lo, hi = (float(x) for x in np.percentile(v, [tail, 100.0 - tail]))
                row[name] = (float(np.median(v)), float(v.min()), float(v.max()))
                row[f"{name} central"] = (lo, hi)
                row[f"{name} inside"] = ("in" if lo <= med <= hi else
                                         "overlaps" if v.max() >= r.min() and v.min() <= r.max()
                                         else "out")
            rows.append(row)
    return rows


def _fmt(v: float, q: str) -> str:
    if q.startswith("share"):
        return f"{100 * v:.0f} %"
    if q in ("kurtosis", LEVEL):
        return f"{v:.1f}"
    return f"{v:.2f}" if q == "rms" else f"{v:.0f}"


def markdown(rows: Sequence[dict], sources: Sequence[str]) -> str:
    """The comparison as a markdown table: the real median [min, max], and per source its
    median [central 90 %] and whether that covers the real median."""
    head = ["quantity", "condition", "real"] + [f"{s}" for s in sources]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        q = row["quantity"]
        cells = [q, row["condition"], "{} [{}, {}]".format(*(_fmt(v, q) for v in row["real"]))]
        for s in sources:
            if s not in row:
                cells.append("")
                continue
            med = row[s][0]
            lo, hi = row[f"{s} central"]
            mark = {"in": "in", "overlaps": "overlaps", "out": "**out**"}[row[f"{s} inside"]]
            cells.append(f"{_fmt(med, q)} [{_fmt(lo, q)}, {_fmt(hi, q)}] {mark}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
