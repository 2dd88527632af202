"""Which fault's lines a recording's envelope carries (docs/model.md section 23): on
constructed signals whose lines are known, on the simulator's race defects, and on real CWRU
recordings whose faults the benchmark literature reads plainly."""

import math

import numpy as np
import pytest

from brsbench.analysis.signatures import (FAMILIES, NONE, STANDS_OUT_DB, carried,
                                          envelope_bound, family_heights, margin,
                                          recording_signatures)
from realdata import CWRU_DIR, needs_cwru

FS = 12000.0
#: the 6205's lines at 1,797 rpm (Hz), as characteristic_frequencies gives them
FREQS = {"bpfo": 107.36, "bpfi": 162.19, "bsf": 70.58}
#: the default reading of ``impacts(FREQS["bpfo"])`` (dB), as the committed reports read
PINNED_BPFO_TRAIN = {"outer": 22.702, "inner": 7.077, "ball": 7.535}


def impacts(rate_hz: float, n: int = 8 * 8192, seed: int = 0, noise: float = 0.3,
            ring_hz: float = 3300.0) -> np.ndarray:
    """A bearing fault as an analyst models it: impacts at ``rate_hz``, each ringing a
    resonance at ``ring_hz`` (decaying in about 2 ms), in white noise; windows of 8,192."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FS
    x = noise * rng.standard_normal(n)
    if rate_hz > 0:
        tau = np.arange(int(0.01 * FS)) / FS
        pulse = np.exp(-tau / 0.002) * np.sin(2 * np.pi * ring_hz * tau)
        hits = np.zeros(n)
        hits[(np.arange(0, t[-1], 1.0 / rate_hz) * FS).astype(int)] = 1.0
        x += np.convolve(hits, pulse)[:n]
    return x.reshape(-1, 8192)


@pytest.mark.parametrize("family", [name for name, _ in FAMILIES])
def test_an_impact_train_at_a_family_carries_that_family(family):
    """Impacts at BPFO, BPFI or BSF put lines at that frequency's harmonics: its family
    stands more than 20 dB out of the floor and 14 dB above either other. (The others are not
    at 0 dB: on the 6205 some harmonics of two families lie within a few hertz, 3 BPFO of 2
    BPFI, 2 BPFO of 3 BSF, and a strong family lifts the other's there.)"""
    key = dict(FAMILIES)[family]
    h = family_heights(impacts(FREQS[key]), FS, FREQS)
    assert h[family] > 20.0
    assert all(v < h[family] - 13.0 for k, v in h.items() if k != family), h
    assert carried(h) == family
    assert margin(h) == pytest.approx(h[family] - max(v for k, v in h.items() if k != family))


def test_a_ball_whose_two_impacts_are_alike_reads_at_2_bsf_and_slip_is_tolerated():
    """Impacts at 2 BSF alone (a ball's two impacts a spin alike: lines at 2, 4, 6 BSF, none
    at BSF or 3 BSF) read as high as impacts at BSF (the 2 BSF comb: more than 20 dB); a
    family of the first harmonic alone would read it near 0. Impacts 1 % slower than the
    kinematic rate (the cage slipping) still read within 1 dB of the exact rate's; at 2 %
    they lose ground (the search is 1 % wide: docs/model.md section 23)."""
    h = family_heights(impacts(2 * FREQS["bsf"]), FS, FREQS)
    assert h["ball"] > 20.0 and carried(h) == "ball"
    for key, name in (("bpfo", "outer"), ("bsf", "ball")):
        exact = family_heights(impacts(FREQS[key]), FS, FREQS)[name]
        assert family_heights(impacts(0.99 * FREQS[key]), FS, FREQS)[name] > exact - 1.0
        assert family_heights(impacts(0.98 * FREQS[key]), FS, FREQS)[name] < exact - 3.0


def test_white_noise_carries_none_and_a_gain_moves_no_height():
    """A healthy signal without lines: every family within 3 dB of its floor, none stands
    out; the heights are ratios to the floor, so a gain of 10 (another sensor's sensitivity)
    leaves them as they are, to round-off."""
    x = impacts(0.0)
    h = family_heights(x, FS, FREQS)
    assert all(abs(v) < 3.0 for v in h.values()), h
    assert carried(h) == NONE
    h10 = family_heights(10.0 * x, FS, FREQS)
    assert h10 == pytest.approx(h, abs=1e-9)
    fault = family_heights(impacts(FREQS["bpfo"]), FS, FREQS)
    assert family_heights(1e-3 * impacts(FREQS["bpfo"]), FS, FREQS) == pytest.approx(
        fault, abs=1e-9)


def test_carried_is_the_highest_family_and_only_past_the_threshold():
    h = {"outer": 7.0, "inner": 8.0, "ball": 2.0}
    assert carried(h) == "inner"
    assert carried(h, threshold_db=8.0) == "inner"
    assert carried(h, threshold_db=8.5) == NONE
    with pytest.raises(ValueError, match="threshold_db must be a finite number"):
        carried(h, threshold_db=math.nan)
    with pytest.raises(ValueError, match="threshold_db must be a finite number"):
        carried(h, threshold_db=True)
    for bad in ({}, {"outer": math.nan, "inner": 20.0, "ball": 1.0}):
        with pytest.raises(ValueError, match="carried reads each family's finite height"):
            carried(bad)


def test_bad_inputs_are_refused_by_name():
    x = impacts(FREQS["bpfi"])
    with pytest.raises(ValueError, match=r"freqs\['bpfi'\]"):
        family_heights(x, FS, {"bpfo": 107.0, "bsf": 70.0})
    with pytest.raises(ValueError, match=r"freqs\['bsf'\].*-1"):
        family_heights(x, FS, {**FREQS, "bsf": -1.0})
    with pytest.raises(ValueError, match="harmonics must be an integer in 1-10"):
        family_heights(x, FS, FREQS, harmonics=0)
    with pytest.raises(ValueError, match="past the envelope spectrum"):
        family_heights(x, FS, {**FREQS, "bpfi": 2500.0})
    with pytest.raises(ValueError, match="n_samples >= 64"):
        family_heights(np.zeros((2, 3, 100)), FS, FREQS)
    with pytest.raises(ValueError, match="lies above the Nyquist"):
        family_heights(x, FS, FREQS, band_hz=(7000.0, 9000.0))
    with pytest.raises(ValueError, match="harmonics must be an integer"):
        family_heights(x, FS, FREQS, harmonics=True)
    with pytest.raises(ValueError, match=r"line at 10 Hz lies within its floor's 10 bins"):
        family_heights(x, FS, {**FREQS, "bsf": 10.0})
    with pytest.raises(ValueError, match="the envelope spectrum around them is zero"):
        family_heights(np.zeros((2, 8192)), FS, FREQS)


def _windows(parts):
    """Windows, groups, classes, rates and freqs of recordings ``(group, class, rate_hz)``."""
    x, g, c = [], [], []
    for group, cls, rate in parts:
        w = impacts(rate, n=3 * 8192, seed=len(x))
        x.append(w)
        g += [group] * len(w)
        c += [cls] * len(w)
    x = np.concatenate(x)
    n = len(x)
    return x, g, c, np.full(n, FS), {k: np.full(n, v) for k, v in FREQS.items()}


def test_recording_signatures_reads_each_recording_apart_in_first_seen_order():
    x, g, c, fs, fr = _windows([(130, "outer", FREQS["bpfo"]), (97, "healthy", 0.0),
                                (105, "inner", FREQS["bpfi"]), (222, "ball", FREQS["bpfi"])])
    rows = recording_signatures(x, g, c, fs, fr)
    assert [r["group"] for r in rows] == [130, 97, 105, 222]
    assert all(r["margin_db"] == pytest.approx(margin(r["heights"])) for r in rows)
    assert [r["carries"] for r in rows] == ["outer", NONE, "inner", "inner"]
    assert [r["windows"] for r in rows] == [3, 3, 3, 3]
    assert rows[0]["heights"] == pytest.approx(family_heights(x[:3], FS, FREQS))
    # the bound: 222 (ball) carries inner, called inner: ball's recall 0, the rest right
    b = envelope_bound(rows, ["healthy", "ball", "inner", "outer"])
    assert b["balanced_accuracy"] == pytest.approx(0.75)
    assert b["recall"] == {"healthy": 1.0, "ball": 0.0, "inner": 1.0, "outer": 1.0}
    assert b["reader"]["balanced_accuracy"] == pytest.approx(0.75)


def test_recording_signatures_refuses_a_recording_at_two_speeds_or_of_two_classes():
    x, g, c, fs, fr = _windows([(1, "outer", FREQS["bpfo"]), (2, "inner", FREQS["bpfi"])])
    bad = {**fr, "bpfo": fr["bpfo"].copy()}
    bad["bpfo"][0] *= 1.05
    with pytest.raises(ValueError, match="recording 1: its windows' bpfo differ"):
        recording_signatures(x, g, c, fs, bad)
    with pytest.raises(ValueError, match=r"recording 2: its windows hold the classes"):
        recording_signatures(x, g, c[:-1] + ["ball"], fs, fr)
    with pytest.raises(ValueError, match="groups holds 5 values for 6 windows"):
        recording_signatures(x, g[:-1], c, fs, fr)
    nan = {**fr, "bsf": fr["bsf"].copy()}
    nan["bsf"][4] = math.nan
    with pytest.raises(ValueError, match=r"freqs\['bsf'\] is nan at window 4 \(recording 2\)"):
        recording_signatures(x, g, c, fs, nan)
    with pytest.raises(ValueError, match="sample_rate_hz holds 1 values for 6 windows"):
        recording_signatures(x, g, c, FS, fr)


def test_envelope_bound_counts_windows_and_calls_a_recording_carrying_none_right():
    """By hand: healthy 10 windows carrying none (right under both readings); ball 4 windows
    carrying none (right for the bound, healthy for the reader) and 12 carrying inner
    (wrong); inner 8 carrying inner; an unknown recording left out."""
    rows = [{"class": "healthy", "windows": 10, "carries": NONE},
            {"class": "ball", "windows": 4, "carries": NONE},
            {"class": "ball", "windows": 12, "carries": "inner"},
            {"class": "inner", "windows": 8, "carries": "inner"},
            {"class": "unknown", "windows": 99, "carries": "outer"}]
    b = envelope_bound(rows, ["healthy", "ball", "inner"])
    assert b["recall"] == pytest.approx({"healthy": 1.0, "ball": 0.25, "inner": 1.0})
    assert b["balanced_accuracy"] == pytest.approx(2.25 / 3)
    assert b["reader"]["recall"]["ball"] == 0.0
    assert b["reader"]["balanced_accuracy"] == pytest.approx(2.0 / 3)
    with pytest.raises(ValueError, match=r"no window of the classes \['outer'\]"):
        envelope_bound(rows, ["healthy", "ball", "inner", "outer"])


def test_the_simulators_race_defects_carry_their_own_family():
    """The generator's inner- and outer-race pits (docs/model.md section 14), 1 mm on the
    6205 at 1,800 rpm, at the drive-end housing's sensor with noise at 10 dB SNR: each
    carries its own race's family. The paper's healthy bearing, noiseless, carries the outer
    race's: its balls pass the load zone at BPFO, and the contact stiffness swings with them
    (varying compliance, docs/model.md section 3); at 10 dB SNR the noise buries it, and it
    carries none."""
    from brsbench.generator import characteristic_frequencies, simulate

    fr = characteristic_frequencies("6205", 1800.0)
    freqs = {k: fr[k] for _, k in FAMILIES}
    seen = {}
    for where, snr in (("none", None), ("none", 10.0), ("inner", 10.0), ("outer", 10.0)):
        res = simulate(speed_rpm=1800.0, defect_mm=0.0 if where == "none" else 1.0,
                       defect_location="ball" if where == "none" else where,
                       duration_s=1.5, settle_s=0.2, sample_rate_hz=FS, seed=3,
                       channels=["acc_y4"], **({} if snr is None else {"snr_db": snr}),
                       rotor=dict(front_bearing="6205", rear_bearing="6205"))
        x = np.asarray(res["acc_y4"], dtype=np.float64)
        seen[where, snr] = carried(family_heights(x[: 2 * 8192].reshape(2, 8192), FS, freqs))
    assert seen == {("none", None): "outer", ("none", 10.0): NONE, ("inner", 10.0): "inner",
                    ("outer", 10.0): "outer"}


@needs_cwru
@pytest.mark.parametrize("number,family", [(97, NONE), (105, "inner"), (130, "outer"),
                                           (3005, "ball"), (222, "inner")])
def test_real_cwru_recordings_carry_the_lines_the_import_reads(number, family):
    """At the drive end, 8,192-sample windows: the healthy 97 carries none, the 0.007 in
    inner and outer races their own (by more than 20 dB), the 0.028 in ball its own; the
    0.021 in ball fault at 0 hp (222) carries the inner race's lines (README, "What the
    recordings carry")."""
    from brsbench.analysis.spectra import resample
    from brsbench.datasets.cwru import RECORDINGS, load_recording
    from brsbench.generator import characteristic_frequencies

    x, rate = load_recording(str(CWRU_DIR), number)
    if rate != FS:
        x = resample(x, rate, FS)
    n = x.size // 8192
    fr = characteristic_frequencies("6205", RECORDINGS[number].rpm)
    h = family_heights(x[: n * 8192].reshape(n, 8192), FS, {k: fr[k] for _, k in FAMILIES})
    assert carried(h) == family
    if number in (105, 130):
        assert h[family] > 20.0


def test_a_recording_too_short_to_say_carries_none_and_is_marked():
    """White noise of one 8,192-sample window carries a family in about half the draws (its
    floor unsteady); a recording of fewer than MIN_WINDOWS windows is therefore read (its
    heights kept) but said to carry none, marked short, even with a fault's lines in it."""
    from brsbench.analysis.signatures import MIN_WINDOWS

    x = impacts(FREQS["bpfo"], n=MIN_WINDOWS * 8192)
    n = len(x)
    fr = {k: np.full(n, v) for k, v in FREQS.items()}
    whole = recording_signatures(x, [1] * n, ["outer"] * n, np.full(n, FS), fr)[0]
    assert whole["carries"] == "outer" and whole["short"] is False
    part = recording_signatures(x[:MIN_WINDOWS - 1], [1] * (n - 1), ["outer"] * (n - 1),
                                np.full(n - 1, FS), {k: v[:-1] for k, v in fr.items()})[0]
    assert part["carries"] == NONE and part["short"] is True
    assert part["heights"]["outer"] > 20.0


def test_label_frequencies_read_bsf_as_half_the_ball_defect_frequency():
    """A dataset's label columns give each window's rate and lines: fb_hz is 2 BSF (the
    ball's defect frequency), so BSF is half of it; a missing column is refused by name."""
    from brsbench.analysis.signatures import label_frequencies

    labels = {"sample_rate_hz": np.full(2, FS), "bpfo_hz": np.full(2, 107.36),
              "bpfi_hz": np.full(2, 162.19), "fb_hz": np.full(2, 141.16)}
    rates, fr = label_frequencies(labels)
    assert rates.tolist() == [FS, FS] and fr["bsf"].tolist() == [70.58, 70.58]
    assert fr["bpfo"].tolist() == [107.36] * 2 and fr["bpfi"].tolist() == [162.19] * 2
    del labels["fb_hz"]
    with pytest.raises(ValueError, match=r"my import has no label columns \['fb_hz'\]"):
        label_frequencies(labels, "my import")


def test_the_lines_two_families_share_are_named():
    """On the 6205 (docs/model.md section 23) 3 BPFO lies 0.075 f_s from 2 BPFI and 2 BPFO
    0.10 f_s from 3 BSF, each within the other's 1 % search: ``family_lines`` names the line
    each shares; the fundamentals, 5 BPFO and 5 BPFI share none; a line's height is the one
    ``family_heights`` averages."""
    from brsbench.analysis.signatures import family_lines

    x = impacts(FREQS["bpfo"])
    rows = {(r["family"], r["comb"], r["k"]): r for r in family_lines(x, FS, FREQS)}
    assert rows[("outer", 1, 3)]["shared"] == ["inner 2"]
    assert rows[("inner", 1, 2)]["shared"] == ["outer 3"]
    assert rows[("outer", 1, 2)]["shared"] == ["ball 3"]
    assert rows[("ball", 1, 3)]["shared"] == ["outer 2"]
    for key in (("outer", 1, 1), ("inner", 1, 1), ("ball", 1, 1), ("ball", 2, 1),
                ("outer", 1, 5), ("inner", 1, 5)):
        assert rows[key]["shared"] == [], key
    assert rows[("outer", 1, 3)]["hz"] == pytest.approx(3 * FREQS["bpfo"])
    mean3 = np.mean([rows[("outer", 1, k)]["db"] for k in (1, 2, 3)])
    assert family_heights(x, FS, FREQS)["outer"] == pytest.approx(mean3)
    # the BPFO train's third harmonic is the line BPFI's second reads: the same height
    assert rows[("inner", 1, 2)]["db"] == pytest.approx(rows[("outer", 1, 3)]["db"], abs=1.0)
    assert len(rows) == 6 * 4 and max(r["k"] for r in rows.values()) == 6


def test_the_unshared_lines_read_on_the_6205_are_the_documented_ones():
    """docs/model.md section 23: at 8,192 samples and 12 kHz the 6205 reads BPFO on 1, 5, 7,
    BPFI on 1, 5 (no third unshared within 12 harmonics), each ball comb on 1, 2, 4, at every
    drive-end speed (CWRU's 1,730-1,797 rpm); the default reads 1-3 of each."""
    from brsbench.analysis.signatures import read_harmonics
    from brsbench.analysis.spectra import envelope_band, envelope_spectrum
    from brsbench.generator import characteristic_frequencies

    f, _ = envelope_spectrum(impacts(0.0)[:1], FS, envelope_band((2000.0, 10000.0), FS))
    for rpm in (1730.0, 1750.0, 1772.0, 1797.0):
        fr = characteristic_frequencies("6205", rpm)
        got = read_harmonics(f, {k: fr[k] for k in ("bpfo", "bpfi", "bsf")})
        assert [v for v in got["outer"].values()] == [[1, 5, 7]], rpm
        assert [v for v in got["inner"].values()] == [[1, 5]], rpm
        assert [v for v in got["ball"].values()] == [[1, 2, 4], [1, 2, 4]], rpm


def test_read_harmonics_stops_at_the_spectrums_top_and_checks_its_harmonics():
    """A family whose fundamental is the highest line the spectrum's floor allows reads that
    one line; a hair above it has none and is refused, naming the top; harmonics outside 1-10
    are refused as family_heights refuses them; a silent recording's lines are refused by
    family_lines too, not tabulated as -inf."""
    from brsbench.analysis.signatures import _top, family_lines, read_harmonics
    from brsbench.analysis.spectra import envelope_band, envelope_spectrum

    f, _ = envelope_spectrum(impacts(0.0)[:1], FS, envelope_band((2000.0, 10000.0), FS))
    top = _top(f)
    high = {"bpfo": top, "bpfi": 0.55 * top, "bsf": 0.37 * top}  # no line shared at the top
    assert read_harmonics(f, high)["outer"] == {top: [1]}
    with pytest.raises(ValueError, match=r"within 12 harmonics and the spectrum's top"):
        read_harmonics(f, {**high, "bpfo": top * (1 + 1e-9)})
    for bad in (0, 11, 2.0, True):
        with pytest.raises(ValueError, match="harmonics must be an integer in 1-10"):
            read_harmonics(f, FREQS, bad)
    with pytest.raises(ValueError, match="the envelope spectrum around them is zero"):
        family_lines(np.zeros((2, 8192)), FS, FREQS)


def test_the_default_reading_refuses_family_by_family_in_order():
    """The default reading checks each family in turn (outer, inner, ball: its frequency,
    its floor, its top harmonic), so the first family's fault is the one named."""
    x = impacts(FREQS["bpfo"])
    with pytest.raises(ValueError, match="the outer family's harmonic 3"):
        family_heights(x, FS, {**FREQS, "bpfo": 2500.0, "bpfi": 10.0})
    with pytest.raises(ValueError, match=r"the inner family's line at 10 Hz"):
        family_heights(x, FS, {**FREQS, "bpfi": 10.0, "bsf": -1.0})


def test_the_default_reading_is_pinned_on_a_constructed_train():
    """The default heights of a BPFO train (seed 0), as the reports were made: any change to
    the search, the floor's context or the harmonics moves them."""
    h = family_heights(impacts(FREQS["bpfo"]), FS, FREQS)
    assert h == pytest.approx(PINNED_BPFO_TRAIN, abs=0.01)


@pytest.mark.parametrize("family", [name for name, _ in FAMILIES])
def test_read_on_unshared_lines_a_strong_family_lifts_no_other(family):
    """Read on every harmonic, a 22 dB train lifts another family through the lines they
    share (a BPFO train puts inner at about 7 dB, past the threshold were it alone); read on
    the lines no other family shares, the others fall within 3 dB of their floor, and the
    train's own family still stands 15 dB out and is carried."""
    key = dict(FAMILIES)[family]
    x = impacts(FREQS[key])
    every = family_heights(x, FS, FREQS)
    alone = family_heights(x, FS, FREQS, unshared=True)
    assert alone[family] > 15.0 and carried(alone) == family
    assert all(v < 3.0 for k, v in alone.items() if k != family), alone
    if family == "outer":
        assert every["inner"] > STANDS_OUT_DB and every["ball"] > STANDS_OUT_DB, every
    white = family_heights(impacts(0.0), FS, FREQS, unshared=True)
    assert all(abs(v) < 3.0 for v in white.values()) and carried(white) == NONE, white


def test_unshared_reading_refuses_a_family_whose_every_line_is_shared():
    """A bearing whose BPFI equals its BPFO (no such bearing, but a typo away) leaves the
    outer family no line of its own: refused by name, not read as 0 dB."""
    x = impacts(FREQS["bpfo"])
    with pytest.raises(ValueError, match="the outer family at 107.36 Hz has no line"):
        family_heights(x, FS, {**FREQS, "bpfi": FREQS["bpfo"]}, unshared=True)
    n = len(x)
    rows = recording_signatures(x, [1] * n, ["outer"] * n, np.full(n, FS),
                                {k: np.full(n, v) for k, v in FREQS.items()}, with_unshared=True)
    assert rows[0]["heights"] == pytest.approx(family_heights(x, FS, FREQS), abs=1e-12)
    assert rows[0]["unshared"]["heights"] == pytest.approx(
        family_heights(x, FS, FREQS, unshared=True), abs=1e-12)
    assert rows[0]["unshared"]["carries"] == "outer" and "unshared_error" not in rows[0]
    # where the unshared reading is refused, the row keeps its own and says why
    same = {k: np.full(n, v) for k, v in {**FREQS, "bpfi": FREQS["bpfo"]}.items()}
    (row,) = recording_signatures(x, [1] * n, ["outer"] * n, np.full(n, FS), same,
                                  with_unshared=True)
    assert "unshared" not in row and row["unshared_error"].startswith("the outer family at")
    assert row["heights"] == pytest.approx(family_heights(x, FS, {**FREQS, "bpfi":
                                                                  FREQS["bpfo"]}))
    (plain,) = recording_signatures(x, [1] * n, ["outer"] * n, np.full(n, FS), same)
    assert "unshared" not in plain and "unshared_error" not in plain


def test_the_window_note_names_a_window_that_resolves_the_lines():
    from brsbench.analysis.signatures import window_note

    assert window_note(8192, 12000.0) is None  # 1.5 Hz bins
    assert window_note(2048, 12000.0).endswith("with window=8192 to read them")
    # the widest bin is the one said, and the window named resolves it too
    note = window_note(8192, [12000.0, 48000.0])
    assert note.startswith("8192-sample windows give 5.9 Hz bins") and "window=32768" in note
    assert window_note(32768, 48000.0) is None
