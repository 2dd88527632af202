"""Which fault's lines a recording's envelope carries (docs/model.md section 23).

An analyst diagnoses a localised bearing fault by the lines of its envelope spectrum: an
outer-race pit repeats at BPFO, an inner-race pit at BPFI, a ball's at its spin frequency BSF
(it meets the races once each a spin, at 2 BSF when both impacts are alike); being short, the
impacts put lines at the harmonics too. ``family_heights`` reads each family on one
recording: the envelope spectra of its windows (``spectra.envelope_spectrum``, the feature
models' band) averaged, and each harmonic's height over the spectrum's median around it
(``spectra.line_prominence``, the line looked for within 1 % of its frequency, as the cage
and balls slip), in dB, averaged over the first ``harmonics``; a ball's at the higher of its
BSF and 2 BSF combs. ``carried`` names
the family that stands out: the highest, where it clears ``threshold_db`` (6 dB, twice the
floor, by default), else ``"none"``. Some harmonics of two families lie within each other's
search (on the 6205, 3 BPFO and 2 BPFI): ``family_lines`` tabulates every line with the
other families' it shares, and ``family_heights(unshared=True)`` reads each family on its
first lines that none shares, evidence of it alone.

``recording_signatures`` does this for every recording of a dataset, and ``envelope_bound``
says what a reader that follows the envelope can score on them, given their classes: a
recording that carries a family is called by it, one that carries none is called right (its
own class, the most any reading of the lines could do there): the balanced accuracy over the
windows, each class's recall the share of its windows in recordings so called. Nothing here is
fitted: it reads the bearing's geometry and speed (each row's characteristic frequencies) and
the signal, never a model, and the classes only to score.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from brsbench.errors import UserError

from .spectra import ENVELOPE_BAND_HZ, envelope_band, envelope_spectrum, line_prominence

#: each fault's family: its name (a diagnose class) and the frequency (``characteristic_
#: frequencies`` key) whose harmonics it puts lines at
FAMILIES = (("outer", "bpfo"), ("inner", "bpfi"), ("ball", "bsf"))
#: harmonics read of each family (1, 2, 3 times its frequency)
HARMONICS = 3
#: a family stands out when its lines average this much over their floor: twice it
STANDS_OUT_DB = 6.0
#: how far from its kinematic frequency a line is looked for, a share of it (one bin at
#: least): the cage and balls slip on the races by up to 1-2 % (Randall and Antoni 2011)
SLIP = 0.01
#: the fewest windows a recording's families are read on: white noise of one 8,192-sample
#: window "carries" a family in 131 of 300 draws, of two in 17, of three in 3, of four in 1
#: (the averaged spectrum's floor steadies); a shorter recording carries none, marked
#: ``short``
MIN_WINDOWS = 2
#: what a recording carrying no family is called, and the class a reader calls it
NONE = "none"
HEALTHY = "healthy"
#: how far up ``family_heights(unshared=True)`` looks for a family's unshared lines, in
#: multiples of ``harmonics`` (on the 6205 at 8,192 samples: BPFO reads 1, 5, 7)
UNSHARED_UP_TO = 4


def _search(f0: float, df: float) -> int:
    """The bins either side of the bin nearest ``f0`` that its line is looked for in: 1 % of
    it (slip), the nearest bin and one each side at least."""
    return max(1, int(math.ceil(SLIP * f0 / df)))


def _height(f: np.ndarray, amp: np.ndarray, f0: float) -> float:
    """One line's height (dB) at ``f0`` over the spectrum's median around it
    (``spectra.line_prominence``, searched ``_search`` bins each side); NaN or infinite over a
    zero floor (refused by ``family_heights``)."""
    df = f[1] - f[0]
    search = _search(f0, df)
    ctx = max(10 * df, 0.02 * f0, (search + 4) * df)
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(20.0 * np.log10(line_prominence(f, amp, f0, search_bins=search,
                                                     context_hz=ctx)))


def _fundamentals(name: str, key: str, freqs: Mapping[str, float], df: float
                  ) -> tuple[float, ...]:
    """One family's fundamentals (a ball's BSF and 2 BSF), checked: finite, > 0, and clear
    of the floor's 10 bins around 0 Hz."""
    try:
        f0 = float(freqs[key])
    except (KeyError, TypeError, ValueError):
        f0 = math.nan
    if not (math.isfinite(f0) and f0 > 0):
        raise UserError(f"the {name} family reads its lines at freqs[{key!r}] (Hz), got "
                        f"{freqs.get(key)!r}; give the bearing's characteristic "
                        "frequencies at the recording's speed "
                        "(brsbench.generator.characteristic_frequencies)")
    if f0 <= 11 * df:
        raise UserError(f"the {name} family's line at {f0:g} Hz lies within its floor's "
                        f"10 bins ({10 * df:g} Hz) of 0 Hz; read longer windows (the "
                        f"bins are {df:g} Hz: window=8192 at 12 kHz gives 1.46)")
    return (f0, 2.0 * f0) if name == "ball" else (f0,)


def _combs(freqs: Mapping[str, float], df: float) -> dict[str, tuple[float, ...]]:
    """Every family's fundamentals (``_fundamentals``)."""
    return {name: _fundamentals(name, key, freqs, df) for name, key in FAMILIES}


def _shared_with(name: str, f0: float, combs: Mapping[str, tuple], df: float,
                 top_hz: float) -> list[str]:
    """The other families' lines (``"inner 2"``: BPFI's second harmonic; ``"ball 2x3"``: the
    third of the 2 BSF comb) whose search overlaps that of the line at ``f0`` of family
    ``name``, every harmonic up to ``top_hz`` considered: a line either family's reading
    could find, evidence of neither (on the 6205, 3 BPFO and 2 BPFI, 0.075 f_s apart)."""
    out = []
    s0 = _search(f0, df)
    for other, cs in combs.items():
        if other == name:
            continue
        for ci, c in enumerate(cs):
            for j in range(1, int(top_hz / c) + 2):
                g = j * c
                if abs(f0 - g) <= (s0 + _search(g, df)) * df:
                    out.append(f"{other} {'2x' if ci else ''}{j}")
    return out


def _spectrum(x, sample_rate_hz: float, band_hz, harmonics: int):
    """The recording's averaged envelope spectrum ``(f, amp)``, its inputs checked."""
    x = np.atleast_2d(np.asarray(x, dtype=np.float64))
    if x.ndim != 2 or x.shape[0] < 1 or x.shape[1] < 64:
        raise UserError(f"the envelope's lines are read on windows (n_windows, n_samples >= "
                        f"64) of one recording, got an array of shape {x.shape}")
    if not np.isfinite(x).all():
        raise UserError(f"the envelope's lines: {int((~np.isfinite(x)).sum())} samples are "
                        "not finite numbers; give the recording's samples (brsbench-import "
                        "refuses such files)")
    if not (isinstance(harmonics, (int, np.integer)) and not isinstance(harmonics, bool)
            and 1 <= harmonics <= 10):
        raise UserError(f"harmonics must be an integer in 1-10, got {harmonics!r}")
    lo, hi = envelope_band(band_hz, sample_rate_hz)
    f, amp = envelope_spectrum(x, sample_rate_hz, (lo, hi))
    return f, amp.mean(axis=0)


def _finite(name: str, db: float) -> float:
    if not math.isfinite(db):
        raise UserError(f"the {name} family's lines read {db} dB: the envelope spectrum "
                        "around them is zero (a silent or constant recording?); give the "
                        "recording's samples")
    return db


def _top(f: np.ndarray) -> float:
    """The highest line a family may read: its floor (2 % above, 10 bins) inside the
    spectrum."""
    return (f[-1] - 10 * (f[1] - f[0])) / 1.02


def family_lines(x: np.ndarray, sample_rate_hz: float, freqs: Mapping[str, float],
                 band_hz: tuple = ENVELOPE_BAND_HZ, harmonics: int = 2 * HARMONICS
                 ) -> list[dict]:
    """Every line the families read, as an analyst tabulates them: one row per family, comb
    and harmonic ``k = 1..harmonics`` below the spectrum's top (``family``, ``comb``: 1, or 2
    for a ball's 2 BSF comb, ``k``, ``hz``, ``db``: its height over its floor, ``shared``: the
    other families' lines within reach of its search, ``_shared_with``)."""
    f, amp = _spectrum(x, sample_rate_hz, band_hz, harmonics)
    df = f[1] - f[0]
    combs = _combs(freqs, df)
    top = _top(f)
    rows = []
    for name, cs in combs.items():
        for ci, c in enumerate(cs):
            for k in range(1, harmonics + 1):
                if k * c > top:
                    break
                rows.append({"family": name, "comb": ci + 1, "k": k, "hz": k * c,
                             "db": _finite(name, _height(f, amp, k * c)),
                             "shared": _shared_with(name, k * c, combs, df, f[-1])})
    return rows


def family_heights(x: np.ndarray, sample_rate_hz: float, freqs: Mapping[str, float],
                   band_hz: tuple = ENVELOPE_BAND_HZ, harmonics: int = HARMONICS,
                   unshared: bool = False) -> dict[str, float]:
    """Each family's mean height (dB over its floor) in the windows ``x`` of one recording
    (``(n_windows, n_samples)``, or one window), at the frequencies ``freqs`` (Hz, keys
    ``bpfo``, ``bpfi``, ``bsf``): the lines at ``k BPFO``, ``k BPFI``, and for a ball the
    higher of ``k BSF`` and ``k 2 BSF`` (its two impacts a spin unlike, or alike),
    ``k = 1..harmonics``. ``unshared``: each comb reads instead its first ``harmonics``
    lines that no other family's line shares (``_shared_with``), up to ``UNSHARED_UP_TO``
    times ``harmonics`` and the spectrum's top, fewer where no more are found (none: refused)."""
    f, amp = _spectrum(x, sample_rate_hz, band_hz, harmonics)
    return _heights(f, amp, freqs, harmonics, unshared)


def _heights(f: np.ndarray, amp: np.ndarray, freqs: Mapping[str, float], harmonics: int,
             unshared: bool) -> dict[str, float]:
    """``family_heights`` on an averaged envelope spectrum ``(f, amp)`` (``_spectrum``)."""
    df = f[1] - f[0]
    ks = (read_harmonics(f, freqs, harmonics) if unshared else {})
    out = {}
    for name, key in FAMILIES:
        cs = _fundamentals(name, key, freqs, df)
        if not unshared:
            top = harmonics * max(cs) * 1.02 + 10 * df
            if top > f[-1]:
                raise UserError(f"the {name} family's harmonic {harmonics} "
                                f"({harmonics * max(cs):g} Hz) and its floor lie past the "
                                f"envelope spectrum's {f[-1]:g} Hz; read fewer harmonics")
            ks[name] = {c: list(range(1, harmonics + 1)) for c in cs}
        out[name] = _finite(name, max(float(np.mean([_height(f, amp, k * c)
                                                     for k in ks[name][c]])) for c in cs))
    return out


def read_harmonics(f: np.ndarray, freqs: Mapping[str, float], harmonics: int = HARMONICS
                   ) -> dict[str, dict[float, list[int]]]:
    """The harmonics ``family_heights(unshared=True)`` reads on the envelope spectrum's bins
    ``f``: for each family and each of its fundamentals, its first ``harmonics`` ``k`` whose
    line shares no other family's (``_shared_with``), ``k`` up to ``UNSHARED_UP_TO`` times
    ``harmonics`` and the spectrum's top (fewer where no more are found; none, refused).
    Which lines these are is the bearing's geometry; where a search's bins round otherwise,
    it can change with the speed."""
    if not (isinstance(harmonics, (int, np.integer)) and not isinstance(harmonics, bool)
            and 1 <= harmonics <= 10):
        raise UserError(f"harmonics must be an integer in 1-10, got {harmonics!r}")
    df = f[1] - f[0]
    combs = _combs(freqs, df)
    out = {}
    for name, cs in combs.items():
        out[name] = {}
        for c in cs:
            ks = [k for k in range(1, UNSHARED_UP_TO * harmonics + 1)
                  if k * c <= _top(f) and not _shared_with(name, k * c, combs, df, f[-1])]
            if not ks:
                raise UserError(f"the {name} family at {c:g} Hz has no line, within "
                                f"{UNSHARED_UP_TO * harmonics} harmonics and the spectrum's "
                                f"top ({_top(f):g} Hz), that another family's does not share "
                                f"(the bearing's frequencies {dict(freqs)}): read it on "
                                "every harmonic (the default reading, unshared=False)")
            out[name][c] = ks[:harmonics]
    return out


def carried(heights: Mapping[str, float], threshold_db: float = STANDS_OUT_DB) -> str:
    """The family that stands out of ``heights`` (the highest, where it clears
    ``threshold_db``), or ``"none"``."""
    if not (isinstance(threshold_db, (int, float)) and not isinstance(threshold_db, bool)
            and math.isfinite(threshold_db)):
        raise UserError(f"threshold_db must be a finite number of dB, got {threshold_db!r}")
    if not heights or not all(isinstance(v, (int, float)) and math.isfinite(v)
                              for v in heights.values()):
        raise UserError(f"carried reads each family's finite height (dB), got {heights!r}; "
                        "give family_heights' result")
    name = max(heights, key=heights.get)
    return name if heights[name] >= threshold_db else NONE


def margin(heights: Mapping[str, float]) -> float:
    """How far (dB) the highest family stands above the next: a few dB is within what one
    family's strong lines lift another's reading (docs/model.md section 23)."""
    top = sorted(heights.values(), reverse=True)
    return float(top[0] - top[1]) if len(top) > 1 else math.inf


#: the label columns (Hz) a dataset's windows carry their lines' frequencies in
FREQUENCY_COLUMNS = ("bpfo_hz", "bpfi_hz", "fb_hz", "sample_rate_hz")


def label_frequencies(labels: Mapping[str, np.ndarray], where: str = "the dataset"
                      ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Each window's rate and its families' frequencies, ``(sample_rate_hz, {"bpfo", "bpfi",
    "bsf"})``, from a dataset's label columns (``fb_hz`` is 2 BSF: the ball's defect frequency,
    docs/model.md section 3); a column missing is refused by name."""
    absent = [c for c in FREQUENCY_COLUMNS if c not in labels]
    if absent:
        raise UserError(f"{where} has no label columns {absent}: the lines are read at the "
                        "bearing's characteristic frequencies; import the recordings with "
                        "each one's rpm and bearing (brsbench-import)")
    return (np.asarray(labels["sample_rate_hz"], dtype=np.float64),
            {"bpfo": np.asarray(labels["bpfo_hz"], dtype=np.float64),
             "bpfi": np.asarray(labels["bpfi_hz"], dtype=np.float64),
             "bsf": np.asarray(labels["fb_hz"], dtype=np.float64) / 2.0})


def recording_signatures(x: np.ndarray, groups: Sequence, classes: Sequence[str],
                         sample_rate_hz: np.ndarray, freqs: Mapping[str, np.ndarray],
                         band_hz: tuple = ENVELOPE_BAND_HZ, harmonics: int = HARMONICS,
                         threshold_db: float = STANDS_OUT_DB, with_unshared: bool = False
                         ) -> list[dict]:
    """One row per recording (the distinct ``groups``, in first-seen order) of the windows
    ``x`` (``(n, samples)``): its ``group``, its ``class`` (``classes``, one a window: a
    diagnose class, or anything for a recording of unknown condition), ``windows``, each
    family's height (``heights``, dB), the family it ``carries`` (none, and ``short``, for a
    recording of fewer than ``MIN_WINDOWS`` windows) and ``margin_db``. ``sample_rate_hz`` and
    ``freqs`` (keys ``bpfo``, ``bpfi``, ``bsf``) hold each window's; a recording's must agree
    to 0.1 %. ``with_unshared``: each row also holds ``unshared``, the same read on the
    lines no other family shares (``heights``, ``carries``, ``margin_db``;
    ``family_heights(unshared=True)``) on the same spectrum, or ``unshared_error`` where that
    reading is refused (the row's own reading kept)."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2:
        raise UserError(f"recording_signatures reads windows (n, samples), got shape {x.shape}")
    n = x.shape[0]
    groups = list(groups)
    classes = [str(c) for c in classes]
    rates = np.atleast_1d(np.asarray(sample_rate_hz, dtype=np.float64))
    cols = {k: np.atleast_1d(np.asarray(freqs[k], dtype=np.float64))
            for _, k in FAMILIES if k in freqs}
    for name, arr in (("groups", groups), ("classes", classes), ("sample_rate_hz", rates),
                      *((f"freqs[{k!r}]", v) for k, v in cols.items())):
        if len(arr) != n:
            raise UserError(f"recording_signatures: {name} holds {len(arr)} values for {n} "
                            "windows; give one a window")
    for name, v in (("sample_rate_hz", rates), *((f"freqs[{k!r}]", v) for k, v in cols.items())):
        bad = ~(np.isfinite(v) & (v > 0))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise UserError(f"recording_signatures: {name} is {float(v[i])!r} at window {i} "
                            f"(recording "
                            f"{groups[i]!r}); give each window's rate and the bearing's "
                            "characteristic frequencies at its speed, finite and > 0 (Hz)")
    first: dict = {}
    for i, g in enumerate(groups):
        first.setdefault(g, []).append(i)
    rows = []
    for g, idx in first.items():
        idx = np.asarray(idx)
        own = {"sample_rate_hz": rates[idx], **{k: v[idx] for k, v in cols.items()}}
        for k, v in own.items():
            if not np.allclose(v, v[0], rtol=1e-3):
                raise UserError(f"recording {g!r}: its windows' {k} differ ({v.min():g} to "
                                f"{v.max():g}); a recording is read at one speed and rate")
        cls = sorted({classes[i] for i in idx})
        if len(cls) != 1:
            raise UserError(f"recording {g!r}: its windows hold the classes {cls}; "
                            "a recording is of one condition")
        fr = {k: float(v[0]) for k, v in own.items() if k in cols}
        f, amp = _spectrum(x[idx], float(own["sample_rate_hz"][0]), band_hz, harmonics)
        short = idx.size < MIN_WINDOWS

        def reading(heights):
            return {"heights": heights,
                    "carries": NONE if short else carried(heights, threshold_db),
                    "margin_db": margin(heights)}

        row = {"group": g, "class": cls[0], "windows": int(idx.size),
               **reading(_heights(f, amp, fr, harmonics, False)), "short": bool(short)}
        if with_unshared:
            try:
                row["unshared"] = reading(_heights(f, amp, fr, harmonics, True))
            except UserError as exc:
                row["unshared_error"] = str(exc)
        rows.append(row)
    return rows


#: the widest envelope-spectrum bin (Hz) at which a fault's lines and their cage sidebands
#: still stand apart (at 12 kHz, 8,192 samples give 1.5 Hz; 2,048 give 5.9, and most faults'
#: lines then read as none: README "What the recordings carry")
WIDEST_BIN_HZ = 2.0


def window_note(samples: int, sample_rate_hz) -> str | None:
    """What a reader of the lines should know of windows of ``samples`` at the rates
    ``sample_rate_hz`` (one or many): None where every bin is ``WIDEST_BIN_HZ`` or finer, else
    a sentence with the window that resolves them."""
    rates = np.atleast_1d(np.asarray(sample_rate_hz, dtype=np.float64))
    if not rates.size or float(rates.max()) / samples <= WIDEST_BIN_HZ:
        return None
    # the shortest window of a power of two whose bins are that fine at the highest rate
    enough = 2 ** math.ceil(math.log2(float(rates.max()) / WIDEST_BIN_HZ))
    return (f"{samples}-sample windows give {float(rates.max()) / samples:.1f} Hz bins: few "
            "faults' lines stand out so (docs/model.md section 23); import (or generate) the "
            f"windows with window={enough} to read them")


def envelope_bound(rows: Sequence[dict], class_names: Sequence[str]) -> dict:
    """What a reader that follows the envelope can score on ``rows``
    (``recording_signatures``): each recording that carries a family called by it, each that
    carries none called its own class. ``{"balanced_accuracy", "recall": {class: share},
    "reader": {...}}``: ``reader`` the same for the reader that calls a recording carrying
    none healthy (it reads the lines alone). Rows of a class outside ``class_names`` (an
    unknown condition) are left out; a class with no window is refused."""
    names = list(class_names)
    out = {}
    for key, none_as in (("bound", None), ("reader", HEALTHY)):
        hit = {c: 0 for c in names}
        tot = {c: 0 for c in names}
        for r in rows:
            c = r["class"]
            if c not in tot:
                continue
            call = r["carries"] if r["carries"] != NONE else (c if none_as is None else none_as)
            tot[c] += r["windows"]
            hit[c] += r["windows"] * (call == c)
        empty = [c for c in names if tot[c] == 0]
        if empty:
            raise UserError(f"envelope_bound: no window of the classes {empty}; score the "
                            "classes the recordings hold (class_names)")
        recall = {c: hit[c] / tot[c] for c in names}
        out[key] = {"balanced_accuracy": float(np.mean(list(recall.values()))),
                    "recall": recall}
    return {**out["bound"], "reader": out["reader"]}
