"""The sensor path's response (docs/model.md section 11) and the measurement chain (section
13): what a real sensor adds to the housing's acceleration besides white noise.

Coloured background noise, machine tones (shaft and electrical-line harmonics, a list of
fixed tones), the sensor's gain error and the acquisition's roll-off, applied to the
acceleration channels of a record at its output rate. The random parts (the background and the tones' phases) come from child 3 of
the simulation's ``SeedSequence(seed)``, so a record's chain depends on its seed alone; the
levels are the config's (a dataset draws them per simulation with ``randomize``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from brsbench.config import HousingConfig, MeasurementConfig, SensorConfig

#: the chain at its defaults: adds nothing, changes nothing
OFF = MeasurementConfig()


def seed_stream(seed: int, child: int) -> np.random.Generator:
    """Child ``child`` of ``SeedSequence(seed)``: 0 start angles, 1 white noise, 2 the spin
    axis's wander, 3 the measurement chain, 4 the rough defect and the inner-race defect's
    start angle, 5 the balls' sizes, 6 the phases of the tones' sidebands, 7 the phases of
    the background's shaft modulation, 8 the phases of the rotor load's swing (children are
    fixed by their index, so adding one never moves the others)."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(child + 1)[child])


def is_off(m: MeasurementConfig) -> bool:
    """True when the chain leaves a record unchanged (every level 0, gain 0 dB, no roll-off)."""
    return (m.background_rms == 0.0 and m.gain_db == 0.0
            and not (m.shaft_harmonics and m.shaft_tone_rms)
            and not (m.line_harmonics and m.line_tone_rms) and not any(m.tones_rms)
            and m.rolloff_hz is None)


def rolloff_gain(f_hz: np.ndarray, m: MeasurementConfig) -> np.ndarray:
    """The acquisition's roll-off at ``f_hz`` (docs/model.md section 13): the magnitude of an
    ``rolloff_order``-th order Butterworth low-pass, ``1 / sqrt(1 + (f / rolloff_hz)^(2n))``;
    1 everywhere without one."""
    f = np.asarray(f_hz, dtype=np.float64)
    if m.rolloff_hz is None:
        return np.ones_like(f)
    return 1.0 / np.sqrt(1.0 + (f / m.rolloff_hz) ** (2 * m.rolloff_order))


def apply_rolloff(x: np.ndarray, fs: float, m: MeasurementConfig) -> np.ndarray:
    """One channel through the roll-off, applied by its magnitude in the frequency domain
    (zero phase, no start-up transient; its impulse response lasts a few periods of the
    corner, so the record's circular ends touch only a few samples)."""
    if m.rolloff_hz is None:
        return x
    n = x.shape[-1]
    return np.fft.irfft(np.fft.rfft(x) * rolloff_gain(np.fft.rfftfreq(n, 1.0 / fs), m), n=n)


def background(n: int, fs: float, m: MeasurementConfig, rng: np.random.Generator,
               path: Callable[[np.ndarray], np.ndarray] | None = None) -> np.ndarray:
    """Gaussian noise of ``n`` samples whose power spectral density is ``~ f^-alpha`` between
    ``background_low_hz`` and ``background_high_hz`` (null: Nyquist) and zero elsewhere,
    scaled to RMS ``background_rms`` exactly. With ``path`` (the frequency response, of ``f``
    in Hz, of :func:`structure_path`) and ``s = background_structure_share`` > 0, the power
    spectrum is ``(1 - s)`` that shape and ``s`` the shape times ``|path|^2``, each of unit
    power (docs/model.md section 13): the law of the sum of two independent noises, from the
    same draws as the path-free background."""
    spec = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, 1.0 / fs)
    high = fs / 2.0 if m.background_high_hz is None else min(m.background_high_hz, fs / 2.0)
    band = (f >= m.background_low_hz) & (f <= high) & (f > 0)
    shape = np.zeros_like(f)
    shape[band] = f[band] ** (-0.5 * m.background_alpha)  # amplitude ~ sqrt(PSD)
    s = m.background_structure_share
    if path is not None and s > 0:
        direct = shape * shape
        through = direct * np.abs(path(f)) ** 2
        pd, pt = direct.sum(), through.sum()
        if pd > 0 and pt > 0:
            shape = np.sqrt((1.0 - s) * direct / pd + s * through / pt)
    x = np.fft.irfft(spec * shape, n)
    rms = np.sqrt(np.mean(x * x))
    return x * (m.background_rms / rms) if rms > 0 else x


def shaft_modulation(t: np.ndarray, shaft_hz: float, m: MeasurementConfig,
                     phases: np.ndarray) -> np.ndarray:
    """The background's level factor at times ``t`` (docs/model.md section 13):
    ``max(0, 1 + sum_h m_h cos(2 pi h shaft_hz t + phases[h - 1]))``, ``m_h`` the ``h``-th
    entry of ``background_shaft_modulation``: a level, so never negative (depths summing to
    at most 1 never reach the floor; deeper ones hold the level at zero over part of a turn,
    as a load that lifts off passes nothing)."""
    out = np.ones_like(t)
    for h, (depth, ph) in enumerate(zip(m.background_shaft_modulation, phases), start=1):
        if depth > 0:
            out += depth * np.cos(2.0 * np.pi * h * shaft_hz * t + ph)
    return np.maximum(out, 0.0)


def tone_list(shaft_hz: float, m: MeasurementConfig) -> list[tuple[float, float]]:
    """The chain's tones as ``(frequency Hz, RMS m/s^2)``: shaft harmonic h at ``h fs`` with
    ``shaft_tone_rms / h``, line harmonic h at ``h line_hz`` with ``line_tone_rms / h``, and
    the fixed ``tones_hz``/``tones_rms``."""
    tones = [(h * shaft_hz, m.shaft_tone_rms / h) for h in range(1, m.shaft_harmonics + 1)]
    tones += [(h * m.line_hz, m.line_tone_rms / h) for h in range(1, m.line_harmonics + 1)]
    tones += list(zip(m.tones_hz, m.tones_rms))
    return [(f, a) for f, a in tones if a > 0]


def sideband_list(m: MeasurementConfig) -> list[tuple[float, float, int, int]]:
    """The sidebands of the modulated ``tones_hz`` (docs/model.md section 13) as ``(frequency
    Hz, RMS m/s^2, tone index, signed order k)``: pair ``k = 1..tones_sidebands`` of tone
    ``i`` at ``tones_hz[i] +- 2 k line_hz`` with RMS ``tones_rms[i] tones_sideband_ratio^k``;
    empty when ``tones_sidebands`` is 0 (a lower sideband at or below 0 Hz is left out)."""
    out = []
    for i, (f, a) in enumerate(zip(m.tones_hz, m.tones_rms)):
        for k in range(1, m.tones_sidebands + 1):
            level = a * m.tones_sideband_ratio ** k
            for sign in (-1, 1):
                fk = f + sign * 2.0 * k * m.line_hz
                if level > 0 and fk > 0:
                    out.append((fk, level, i, sign * k))
    return out


def apply_chain(signals: np.ndarray, accel: list[bool], fs: float, shaft_hz: float,
                m: MeasurementConfig, seed: int,
                paths: Sequence[Callable[[np.ndarray], np.ndarray] | None] | None = None
                ) -> np.ndarray:
    """The record ``signals`` (channels x samples) as the sensor gives it: each acceleration
    channel (``accel[c]``) plus its own background and tones (independent draws per channel),
    times ``10^(gain_db / 20)``. Other channels are returned unchanged; so is everything when
    the chain is off. ``paths[c]``: channel ``c``'s structural path (:func:`structure_path`)
    for ``background_structure_share``, None for none."""
    if is_off(m) or not any(accel):
        return signals
    x = np.array(signals, dtype=np.float64)
    n = x.shape[-1]
    t = np.arange(n) / fs
    rng = seed_stream(seed, 3)
    tones = tone_list(shaft_hz, m)
    sidebands = sideband_list(m)
    # the sidebands' phases from their own stream: every channel's background and tones are
    # then the same with or without them
    rng_sb = seed_stream(seed, 6) if sidebands else None
    sounding = [i for i, a in enumerate(m.tones_rms) if a > 0]  # the last tones of ``tones``
    # the shaft modulation's phases, one set for the record (one shaft turns under every
    # channel), from their own stream: the background's draws do not move
    modulation = None
    if m.background_rms > 0 and any(m.background_shaft_modulation):
        phases_mod = seed_stream(seed, 7).uniform(0.0, 2.0 * np.pi,
                                                  len(m.background_shaft_modulation))
        modulation = shaft_modulation(t, shaft_hz, m, phases_mod)
    gain = 10.0 ** (m.gain_db / 20.0)
    for c in range(x.shape[0]):
        if not accel[c]:
            continue
        phases = rng.uniform(0.0, 2.0 * np.pi, len(tones))
        if m.background_rms > 0:
            bg = background(n, fs, m, rng, None if paths is None else paths[c])
            if modulation is not None:  # the level turns with the shaft, the RMS kept
                bg = bg * modulation
                rms = np.sqrt(np.mean(bg * bg))
                bg = bg * (m.background_rms / rms) if rms > 0 else bg
            x[c] += bg
        for (f, a), ph in zip(tones, phases):
            if f < fs / 2.0:  # a tone above Nyquist is not in the record
                x[c] += np.sqrt(2.0) * a * np.cos(2.0 * np.pi * f * t + ph)
        if sidebands:
            # tone i times (1 + 2 sum_k r^k cos(2 pi 2 k line_hz t + psi_ik)): sideband -+k
            # has the tone's phase -+ psi_ik
            fixed = dict(zip(sounding, phases[len(tones) - len(sounding):]))
            psi = rng_sb.uniform(0.0, 2.0 * np.pi, (len(m.tones_hz), m.tones_sidebands))
            for f, a, i, k in sidebands:
                if f < fs / 2.0:
                    ph = fixed[i] + np.sign(k) * psi[i, abs(k) - 1]
                    x[c] += np.sqrt(2.0) * a * np.cos(2.0 * np.pi * f * t + ph)
        x[c] = apply_rolloff(x[c] * gain, fs, m)
    return x.astype(signals.dtype, copy=False)


def sensor_response(f_hz: np.ndarray, sensor: SensorConfig) -> np.ndarray:
    """The sensor path's frequency response in closed form (docs/model.md section 11):
    ``H(i w) = direct + sum_k gain_k w_k^2 / (w_k^2 - w^2 + 2 i zeta_k w_k w)``."""
    w = 2.0 * np.pi * np.asarray(f_hz, dtype=np.float64)
    h = np.full(w.shape, sensor.direct, dtype=np.complex128)
    for f, z, g in zip(sensor.freq_hz, sensor.zeta, sensor.gain):
        wk = 2.0 * np.pi * f
        h += g * wk * wk / (wk * wk - w * w + 2j * z * wk * w)
    return h


def housing_accelerance(f_hz: np.ndarray, freq_hz: float, zeta: float) -> np.ndarray:
    """A housing mode's acceleration per unit force, in units of its mass's inverse
    (docs/model.md section 13): ``-w^2 / (w_h^2 - w^2 + 2 i zeta w_h w)``, rising as
    ``(f / f_h)^2`` below the mode, ``1 / (2 zeta)`` at it, 1 (the mass line) above."""
    w = 2.0 * np.pi * np.asarray(f_hz, dtype=np.float64)
    wh = 2.0 * np.pi * freq_hz
    return -w * w / (wh * wh - w * w + 2j * zeta * wh * w)


def structure_path(channel: str, housing: HousingConfig, sensor: SensorConfig
                   ) -> Callable[[np.ndarray], np.ndarray]:
    """The structural path of ``background_structure_share`` to the housing channel ``channel``
    (``acc_yh4``: y of the housing at node 4): a broadband force on the housing read through
    the housing's own mode in the channel's direction (uncoupled from the rotor), and through
    the sensor path (section 11) when ``channel`` is the sensor's."""
    axis = channel.split("_")[1][0]
    freq, zeta = ((housing.freq_x_hz, housing.zeta_x) if axis == "x"
                  else (housing.freq_y_hz, housing.zeta_y))
    mount = sensor if sensor.channel == channel else None

    def path(f_hz: np.ndarray) -> np.ndarray:
        h = housing_accelerance(f_hz, freq, zeta)
        return h * sensor_response(f_hz, mount) if mount is not None else h

    return path
