"""Spectra and statistics of generated signals: amplitude and envelope spectra, peaks near a
line, time-domain statistics and band energies.

The same routines serve the physics tests (docs/model.md section 7), the analysis scripts, the
dataset statistics and the feature extractors, so that "the amplitude at fb" or "the crest
factor" means one thing across the project.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import butter, hilbert, sosfiltfilt

from brsbench.errors import UserError

#: The band (Hz) every envelope analysis of the project passes by default: above the rotor's
#: first modes (319 and 519 Hz) and the ball-pass lines, below the 12.8 kHz Nyquist of the
#: default 25.6 kHz record, where the defect's pulses excite the journal's resonances.
ENVELOPE_BAND_HZ = (2000.0, 10000.0)


def amplitude_spectrum(x: np.ndarray, sample_rate_hz: float, window: str = "hann",
                       n_fft: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum along the last axis: a sine of amplitude A reads A.

    The mean is removed first; ``window`` is ``hann`` (amplitude-corrected) or ``boxcar``;
    ``n_fft`` > n zero-pads (finer bins, the same amplitudes). Returns ``(freqs_hz,
    amplitude)``, bin width ``sample_rate_hz / n_fft``.
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.shape[-1]
    if n < 2:
        raise UserError(f"a spectrum needs at least 2 samples, got {n}")
    x = x - x.mean(axis=-1, keepdims=True)
    if window == "hann":
        w = np.hanning(n)
    elif window == "boxcar":
        w = np.ones(n)
    else:
        raise UserError(f"window must be 'hann' or 'boxcar', got {window!r}")
    n_fft = n if n_fft is None else int(n_fft)
    amp = np.abs(np.fft.rfft(x * w, n=n_fft, axis=-1)) * (2.0 / w.sum())
    return np.fft.rfftfreq(n_fft, 1.0 / sample_rate_hz), amp


def envelope_band(band_hz: tuple[float, float], sample_rate_hz: float) -> tuple[float, float]:
    """The band an envelope is taken in: ``band_hz`` with its top cut to 98 % of Nyquist, or a
    ValueError when nothing of it is left below Nyquist."""
    lo, hi = float(band_hz[0]), float(band_hz[1])
    nyq = 0.5 * sample_rate_hz
    if not (0 < lo < hi):
        raise UserError(f"band_hz must be (low, high) with 0 < low < high, got {band_hz!r}")
    hi = min(hi, 0.98 * nyq)
    if lo >= hi:
        raise UserError(f"band_hz={band_hz!r} lies above the Nyquist frequency {nyq:g} Hz; "
                        "pick a band below it")
    return lo, hi


def envelope(x: np.ndarray, sample_rate_hz: float, band_hz: tuple[float, float] | None = None,
             order: int = 4) -> np.ndarray:
    """Hilbert envelope along the last axis, of the signal band-passed to ``band_hz``.

    The band-pass is a Butterworth of ``order``, run forward and backward (zero phase). With
    ``band_hz=None`` the raw signal's envelope is taken.
    """
    x = np.asarray(x, dtype=np.float64)
    x = x - x.mean(axis=-1, keepdims=True)
    if band_hz is not None:
        lo, hi = envelope_band(band_hz, sample_rate_hz)
        sos = butter(order, [lo, hi], btype="bandpass", fs=sample_rate_hz, output="sos")
        x = sosfiltfilt(sos, x, axis=-1)
    return np.abs(hilbert(x, axis=-1))


def envelope_spectrum(x: np.ndarray, sample_rate_hz: float,
                      band_hz: tuple[float, float] | None = None, order: int = 4
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Amplitude spectrum of the (band-passed) Hilbert envelope, mean removed."""
    return amplitude_spectrum(envelope(x, sample_rate_hz, band_hz, order), sample_rate_hz)


def prewhiten(x: np.ndarray) -> np.ndarray:
    """Cepstral pre-whitening along the last axis: the signal with every Fourier coefficient
    scaled to unit modulus, its phase kept, mean removed (zeroing the real cepstrum at every
    quefrency but zero flattens the modulus to its geometric mean; unit modulus is that up to
    a scale; Sawalhi & Randall 2011, Borghesani et al. 2013). What a transfer path
    does to the spectrum's shape (its resonances, its roll-off) is gone; what stays is the
    timing of events, a defect's pulses among them (docs/model.md section 19)."""
    x = np.asarray(x, dtype=np.float64)
    spec = np.fft.rfft(x - x.mean(axis=-1, keepdims=True), axis=-1)
    mag = np.abs(spec)
    tiny = 1e-12 * np.max(mag, axis=-1, keepdims=True) + 1e-300
    spec = np.where(mag > tiny, spec / np.maximum(mag, tiny), 0.0)
    spec[..., 0] = 0.0
    return np.fft.irfft(spec, n=x.shape[-1], axis=-1)


def kurtogram_bands(sample_rate_hz: float, levels: int = 3) -> np.ndarray:
    """The bands of the 1/3-binary tree of the fast kurtogram (Antoni 2007), levels 1 to
    ``levels``: at level k the band from 0 Hz to Nyquist cut into 2^k equal bands, at level
    k + 0.6 (log2 of 3 * 2^(k - 1)) into 3 * 2^(k - 1). The band of each level that holds 0 Hz
    is left out: its envelope is the shaft's harmonics and the background's low end, not a
    resonance's ringing. Returns ``(n_bands, 2)`` edges in Hz, by level, then by frequency
    (docs/model.md section 19)."""
    if not (isinstance(levels, (int, np.integer)) and not isinstance(levels, bool)
            and 1 <= levels <= 6):
        raise UserError(f"kurtogram levels must be an integer in [1, 6], got {levels!r}")
    nyq = 0.5 * float(sample_rate_hz)
    counts = sorted({2 ** k for k in range(1, levels + 1)}
                    | {3 * 2 ** (k - 1) for k in range(1, levels)})
    edges = [(i * nyq / c, (i + 1) * nyq / c) for c in counts for i in range(1, c)]
    return np.asarray(edges, dtype=np.float64)


def band_envelopes(x: np.ndarray, sample_rate_hz: float, bands: np.ndarray):
    """For each band ``(lo, hi)`` of ``bands`` (Hz), the Hilbert envelope of ``x`` filtered to
    it, along the last axis, as :func:`envelope` takes it for a fixed band (a 4th-order
    Butterworth band-pass run both ways over an odd extension of the window, its top cut to
    98 % of Nyquist, then the analytic signal's modulus): the band-pass first takes away the
    shaft's tones and the low end, whose step across the window's ends an FFT's wrap would
    ring in every band as a burst no bearing made. A generator of ``(band_index,
    envelope)``, one band at a time, so that memory stays that of one envelope."""
    for b, (lo, hi) in enumerate(np.asarray(bands, dtype=np.float64)):
        yield b, envelope(x, sample_rate_hz, (lo, hi))


def band_envelope(x: np.ndarray, sample_rate_hz: float, bands: np.ndarray,
                  pick: np.ndarray) -> np.ndarray:
    """The envelope of :func:`band_envelopes` in one band per row: row ``i`` (of ``x``'s
    leading shape) in band ``bands[pick[i]]``."""
    x = np.asarray(x, dtype=np.float64)
    pick = np.asarray(pick)
    out = np.empty(x.shape)
    for b in np.unique(pick):
        sel = pick == b
        out[sel] = envelope(x[sel], sample_rate_hz, tuple(np.asarray(bands)[b]))
    return out


def spectral_kurtosis(env: np.ndarray) -> np.ndarray:
    """Kurtosis of a complex envelope's modulus along the last axis, E|z|^4 / (E|z|^2)^2 - 2:
    0 for a stationary Gaussian band, large for a band that rings in bursts (Antoni 2006)."""
    e2 = env * env
    p2 = np.mean(e2, axis=-1)
    return np.mean(e2 * e2, axis=-1) / np.maximum(p2 * p2, 1e-300) - 2.0


def peak_near(freqs: np.ndarray, amp: np.ndarray, f0: float, search_bins: int = 3
              ) -> tuple[float, float]:
    """The largest line within ``search_bins`` bins of ``f0``: ``(frequency_hz, amplitude)``.

    Works on the last axis of ``amp``; with several rows, returns arrays.
    """
    df = freqs[1] - freqs[0]
    i0 = int(round(f0 / df))
    lo, hi = max(i0 - search_bins, 0), min(i0 + search_bins + 1, freqs.size)
    if lo >= hi:
        raise UserError(f"f0={f0:g} Hz is outside the spectrum (0-{freqs[-1]:g} Hz)")
    seg = np.asarray(amp)[..., lo:hi]
    k = np.argmax(seg, axis=-1)
    return freqs[lo + k], np.take_along_axis(seg, np.expand_dims(k, -1), -1)[..., 0]


def refined_peak(freqs: np.ndarray, amp: np.ndarray, f0: float, rel: float = 0.03
                 ) -> tuple[float, int]:
    """The largest line within ``rel`` (a fraction) of ``f0``: its frequency refined between
    bins by a parabola through the log amplitudes of its bin and the two beside it, and the
    bin's index. One spectrum (1-D ``amp``)."""
    df = freqs[1] - freqs[0]
    lo = max(int(np.floor(f0 * (1 - rel) / df)), 1)
    hi = min(int(np.ceil(f0 * (1 + rel) / df)) + 1, len(freqs) - 1)
    if lo >= hi:
        raise UserError(f"f0={f0:g} Hz is outside the spectrum (0-{freqs[-1]:g} Hz)")
    k = lo + int(np.argmax(amp[lo:hi]))
    a, b, c = np.log(np.asarray(amp[k - 1:k + 2], dtype=np.float64) + 1e-300)
    den = a - 2 * b + c
    off = 0.0 if den == 0 else float(np.clip(0.5 * (a - c) / den, -0.5, 0.5))
    return float(freqs[k] + off * df), k


def line_prominence(freqs: np.ndarray, amp: np.ndarray, f0: float, search_bins: int = 1,
                    context_hz: float | None = None) -> float:
    """Amplitude of the line at ``f0`` over the median of the spectrum around it (ratio).

    The context is ``+- context_hz`` (default: 10 bins or 2 % of f0, whichever is wider)
    without the line's own bins; a value well above 1 means a line stands out of the floor.
    """
    df = freqs[1] - freqs[0]
    ctx = context_hz if context_hz is not None else max(10 * df, 0.02 * f0)
    _, a = peak_near(freqs, amp, f0, search_bins)
    sel = (np.abs(freqs - f0) <= ctx) & (np.abs(freqs - f0) > (search_bins + 1.5) * df)
    floor = np.median(np.asarray(amp)[..., sel], axis=-1)
    return a / floor


#: The time-domain statistics of ``time_statistics``, in order.
TIME_STATISTICS = ("rms", "kurtosis", "skewness", "crest", "shape", "impulse", "clearance",
                   "peak_to_peak")
_EPS = 1e-30


def time_statistics(x: np.ndarray) -> dict[str, np.ndarray]:
    """Statistics along the last axis: RMS, kurtosis (3 for a Gaussian), skewness, crest
    (peak / RMS), shape (RMS / mean |x|), impulse (peak / mean |x|) and clearance
    (peak / mean(sqrt |x|)^2) factors, and peak-to-peak; the keys of ``TIME_STATISTICS``."""
    x = np.asarray(x, dtype=np.float64)
    xc = x - x.mean(-1, keepdims=True)
    xc2 = xc * xc  # products, not powers: numpy's pow is several times slower
    var = xc2.mean(-1)
    std = np.sqrt(var) + _EPS
    rms = np.sqrt(np.einsum("...i,...i->...", x, x) / x.shape[-1])
    absx = np.abs(x)
    peak = absx.max(-1)
    mean_abs = absx.mean(-1) + _EPS
    return {"rms": rms, "kurtosis": (xc2 * xc2).mean(-1) / std ** 4,
            "skewness": (xc2 * xc).mean(-1) / std ** 3, "crest": peak / (rms + _EPS),
            "shape": rms / mean_abs, "impulse": peak / mean_abs,
            "clearance": peak / (np.sqrt(absx).mean(-1) ** 2 + _EPS),
            "peak_to_peak": x.max(-1) - x.min(-1)}


def band_energies(x: np.ndarray, n_bands: int) -> np.ndarray:
    """The share of the (mean-removed) signal's energy in each of ``n_bands`` equal-width
    bands from the first bin to Nyquist, along the last axis: shape ``(..., n_bands)``, summing
    to 1 (0 for a constant signal)."""
    x = np.asarray(x, dtype=np.float64)
    power = np.abs(np.fft.rfft(x - x.mean(-1, keepdims=True), axis=-1)) ** 2
    edges = np.linspace(1, power.shape[-1], n_bands + 1).astype(int)
    bands = np.stack([power[..., a:b].sum(-1) for a, b in zip(edges[:-1], edges[1:])], -1)
    return bands / (bands.sum(-1, keepdims=True) + _EPS)


def band_shares(x: np.ndarray, sample_rate_hz: float, edges_hz: "list[float]") -> np.ndarray:
    """The share of the (mean-removed) signal's energy between consecutive ``edges_hz`` (Hz),
    of its energy over the whole spectrum, along the last axis: shape ``(..., len(edges) - 1)``.
    """
    x = np.asarray(x, dtype=np.float64)
    power = np.abs(np.fft.rfft(x - x.mean(-1, keepdims=True), axis=-1)) ** 2
    f = np.fft.rfftfreq(x.shape[-1], 1.0 / sample_rate_hz)
    total = power.sum(-1) + _EPS
    return np.stack([power[..., (f >= a) & (f < b)].sum(-1) / total
                     for a, b in zip(edges_hz[:-1], edges_hz[1:])], -1)


def resample(x: np.ndarray, rate_in_hz: float, rate_out_hz: float) -> np.ndarray:
    """``x`` (last axis) from ``rate_in_hz`` to ``rate_out_hz``: the simulator's own path
    (scipy's ``resample_poly``, a Kaiser-windowed linear-phase anti-aliasing FIR), by the
    exact rational ratio of the two rates; ValueError where that ratio is not a fraction of
    small integers (up to 1000 / 1000)."""
    from fractions import Fraction

    from scipy.signal import resample_poly

    ratio = Fraction(rate_out_hz / rate_in_hz).limit_denominator(1000)
    if ratio <= 0 or abs(float(ratio) - rate_out_hz / rate_in_hz) > 1e-9 * rate_out_hz / rate_in_hz:
        raise UserError(f"cannot resample {rate_in_hz:g} Hz to {rate_out_hz:g} Hz by a ratio of "
                        "integers up to 1000; pick a rate whose ratio to the input's is one")
    if ratio == 1:
        return np.asarray(x, dtype=np.float64)
    return resample_poly(np.asarray(x, dtype=np.float64), ratio.numerator, ratio.denominator,
                         axis=-1)
