"""Signal statistics of a dataset per condition, and a regression check against a baseline.

``summarize`` reads a dataset shard by shard and gives, per condition group (speed, defect
size, clearance, SNR) and channel: the mean and standard deviation over windows of the RMS,
kurtosis, skewness, crest factor and peak-to-peak; the share of energy in ``N_BANDS`` equal
bands (log10); and from the group's mean envelope spectrum (band-passed 2-10 kHz, Hilbert) the
amplitudes at fs, fc and fb and the frequency of the fb peak. ``compare`` lists what moved
beyond the tolerances of ``TOLERANCES``. ``brsbench-stats summarize|compare`` runs both.

Why these tolerances hold across machines while a small physics change breaks them
-------------------------------------------------------------------------------------
A dataset is a deterministic function of its config: the same machine and library versions
give the same bytes, and the measurement noise is the same everywhere (numpy's generators are
bit-stable across platforms). Another machine may differ in the last bits of libm and of the
FFT; the adaptive integrator may then accept a step the other rejected, after which the two
runs differ by about the integrator's own error (every step within ``rtol = 1e-8``). Changing
the integrator itself is a larger perturbation of the same kind, so it bounds what a machine
can do: on the ``tiny`` preset, halving the tolerances, doubling them or switching to rk4
used at most 1.4 % of the RMS tolerance, 4.3 % of peak-to-peak's, 1.4 % of kurtosis', 2 % of
the band shares' and 14 % of the envelope lines' (lines near the noise floor move most). A 5 %
change of one physics parameter exceeds them: the bearing damping ``c_n`` moves the RMS by
3.1 times its tolerance, the shaft stiffness ``k34`` by 6.1 times (2 % of ``c_n`` still 1.3
times). The tests repeat both measurements. Two regimes need care: in a chaotic speed band
(12,000-15,000 rpm with the default rotor) round-off grows to the attractor's size and only
statistics pooled over many windows stay put, so a baseline there needs long records; and
statistics near zero (skewness of a symmetric signal, lines at the noise floor) carry
absolute floors, listed beside them. The fb peak frequency is compared where the baseline's
fb line stands out of its spectrum (``FB_PROMINENCE``), to a quarter of a bin.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from typing import Any

import numpy as np
import pyarrow.parquet as pq

from brsbench.errors import UserError
from brsbench.analysis.spectra import (ENVELOPE_BAND_HZ, band_energies, envelope_spectrum,
                                       refined_peak, time_statistics)

from . import shards as S
from .read import open_dataset, read_manifest, windows_array
from .schema import LOCATION_COLUMN

FORMAT = "brsbench-stats"
#: The summary's file name beside a dataset's manifest (written when the dataset completes).
STATS = "stats.json"
VERSION = 1
#: The condition of a group: windows that share these labels are pooled. Axes a sweep draws
#: from a range (``sweep.drawn``) are left out: every simulation would be its own group.
GROUP_BY = ("speed_rpm", "defect_mm", "clearance_um", "snr_db")


def group_by(config: dict) -> tuple[str, ...]:
    """The grouping labels of a dataset: ``GROUP_BY`` without its drawn axes, and the
    defect's location after the size where the sweep places defects beyond the ball (its
    config then holds ``sweep.defect_location``, and its rows the column)."""
    sweep = config.get("sweep", {})
    drawn = set(sweep.get("drawn") or ())
    by = [k for k in GROUP_BY if k not in drawn]
    if "defect_location" in sweep:
        by.insert(by.index("defect_mm") + 1 if "defect_mm" in by else 0, LOCATION_COLUMN)
    return tuple(by)
#: Time statistics summarised (mean and std over windows).
TIME_KEYS = ("rms", "kurtosis", "skewness", "crest", "peak_to_peak")
N_BANDS = 8
LINES = ("fs", "fc", "fb")

#: (rtol, atol) per statistic: drift when ``|new - base| > atol + rtol |base|``. The envelope
#: lines' ``atol`` is a fraction of the group's channel RMS; the fb peak's, of a bin.
TOLERANCES: dict[str, tuple[float, float]] = {
    "rms": (0.005, 0.0),
    "peak_to_peak": (0.005, 0.0),
    "kurtosis": (0.02, 0.0),
    "crest": (0.02, 0.0),
    "skewness": (0.02, 0.05),  # near 0 for symmetric signals: an absolute floor
    "band_share_log10": (0.0, 0.05),  # log10 of the energy share of each band
    "env_fs": (0.02, 5e-4),  # envelope line amplitudes; atol x the channel's RMS
    "env_fc": (0.02, 5e-4),
    "env_fb": (0.02, 5e-4),
    "fb_peak_hz": (0.0, 0.25),  # x the envelope spectrum's bin width
}
#: The fb peak frequency is compared only where the baseline's fb line stands this far
#: (amplitude ratio) above the median of its envelope spectrum: elsewhere it is noise.
FB_PROMINENCE = 3.0


def _key(keys: tuple, values: tuple) -> str:
    return " ".join(f"{k}={_num(v)}" for k, v in zip(keys, values))


def _num(v: float | str) -> str:
    if isinstance(v, str):  # a defect's location
        return v
    return "inf" if v == math.inf else f"{v:g}"


def _json_num(v: float | str) -> float | str:
    if isinstance(v, str):
        return v
    return "inf" if v == math.inf else ("-inf" if v == -math.inf else float(v))


class _Group:
    __slots__ = ("n", "sims", "sums", "sq", "bands", "env", "line_sums", "lines")

    def __init__(self, n_ch: int, n_bins: int):
        self.n = 0
        self.sims: set = set()
        self.sums = np.zeros((len(TIME_KEYS), n_ch))
        self.sq = np.zeros((len(TIME_KEYS), n_ch))
        self.bands = np.zeros((n_ch, N_BANDS))
        self.env = np.zeros((n_ch, n_bins))
        self.line_sums = np.zeros((len(LINES), n_ch))
        self.lines = None


#: the one NaN of every group key: a label a dataset does not know (an imported recording's
#: clearance and SNR, an unknown one's width) is one value, so its windows pool as any others
#: (NaN != NaN would make each window a group of its own)
_NAN = math.nan


def _order(values: tuple) -> tuple:
    """A group key's sort key: NaN after every number."""
    return tuple((1, 0.0) if v is _NAN else (0, v) for v in values)


def _accumulate(groups: dict, table, channels: list[str], rate: float, by: tuple) -> None:
    labels = {k: table.column(k).to_numpy() for k in (*by, "sim_id", "fs_hz", "fc_hz", "fb_hz")}
    keys = list(zip(*([_NAN if v != v else v for v in labels[k].tolist()] for k in by)))
    x = windows_array(table, channels)
    for lo in range(0, len(x), 1024):  # blocks keep the float64 temporaries small
        blk = x[lo:lo + 1024]
        st = time_statistics(blk)
        tvals = np.stack([st[k] for k in TIME_KEYS])  # (keys, rows, ch)
        bands = band_energies(blk, N_BANDS)  # (rows, ch, bands)
        _, env = envelope_spectrum(blk, rate, ENVELOPE_BAND_HZ)  # (rows, ch, bins)
        rows = np.arange(len(blk))
        amps = np.empty((len(LINES), len(blk), len(channels)))
        for j, line in enumerate(LINES):  # each window's own line, the largest of 3 bins
            k = np.clip(np.round(labels[f"{line}_hz"][lo:lo + len(blk)] * blk.shape[-1] / rate)
                        .astype(int), 1, env.shape[-1] - 2)
            amps[j] = np.maximum(np.maximum(env[rows, :, k - 1], env[rows, :, k]),
                                 env[rows, :, k + 1])
        for r in range(len(blk)):
            i = lo + r
            g = groups.get(keys[i])
            if g is None:
                g = groups[keys[i]] = _Group(len(channels), env.shape[-1])
                g.lines = {n: float(labels[f"{n}_hz"][i]) for n in LINES}
            elif g.lines is not None and g.lines["fb"] != labels["fb_hz"][i]:
                g.lines = None  # speeds differ within the group: no common lines
            g.n += 1
            g.sims.add(int(labels["sim_id"][i]))
            g.sums += tvals[:, r]
            g.sq += tvals[:, r] ** 2
            g.bands += bands[r]
            g.env += env[r]
            g.line_sums += amps[:, r]


def summarize(path: str) -> dict:
    """The statistics of the dataset at ``path`` (local or URI), as a JSON-ready dict."""
    open_dataset(path)  # checks the manifest, the shards and the schema
    loc, manifest = read_manifest(path)
    return summarize_shards(loc, manifest)


def _shard_groups(loc: S.Location, file: str, channels: list[str], rate: float,
                  by: tuple) -> dict:
    groups: dict = {}
    cols = [*channels, *by, "sim_id", "fs_hz", "fc_hz", "fb_hz"]
    with loc.fs.open_input_file(loc.path(file)) as f:
        pf = pq.ParquetFile(f)
        for rg in range(pf.num_row_groups):
            _accumulate(groups, pf.read_row_group(rg, columns=cols), channels, rate, by)
    return groups


def _merge(into: dict, part: dict) -> None:
    for key, g in part.items():
        h = into.get(key)
        if h is None:
            into[key] = g
            continue
        h.n += g.n
        h.sims |= g.sims
        if h.lines != g.lines:
            h.lines = None
        for name in ("sums", "sq", "bands", "env", "line_sums"):
            setattr(h, name, getattr(h, name) + getattr(g, name))


def summarize_shards(loc: S.Location, manifest: dict, n_threads: int | None = None) -> dict:
    """``summarize`` over the shards a manifest lists (the dataset writer's entry point).
    Conditions are ``group_by(config)``; the envelope lines are each window's own (at its
    fs, fc, fb), averaged; the fb peak is that of the group's mean envelope spectrum, where
    the group has one speed (None otherwise).
    Shards are read and reduced on ``n_threads`` threads (default: every core; numpy, scipy
    and Arrow release the GIL) and merged in the manifest's order, so the sums, and the
    summary's bytes, do not depend on the thread count."""
    import os
    from concurrent.futures import ThreadPoolExecutor

    cfg = manifest["config"]
    channels, rate, window = list(cfg["channels"]), float(cfg["sample_rate_hz"]), int(cfg["window"])
    by = group_by(cfg)
    groups: dict = {}
    files = [shard["file"] for shard in manifest["shards"]]
    with ThreadPoolExecutor(max_workers=n_threads or os.cpu_count() or 1) as pool:
        for part in pool.map(lambda f: _shard_groups(loc, f, channels, rate, by), files):
            _merge(groups, part)
    freqs = np.fft.rfftfreq(window, 1.0 / rate)
    df = float(freqs[1])
    out = []
    for values in sorted(groups, key=_order):
        g = groups[values]
        mean = g.sums / g.n
        std = np.sqrt(np.maximum(g.sq / g.n - mean ** 2, 0.0))
        env = g.env / g.n
        per_ch = {}
        for c, name in enumerate(channels):
            d: dict[str, Any] = {k: {"mean": float(mean[j, c]), "std": float(std[j, c])}
                                 for j, k in enumerate(TIME_KEYS)}
            d["band_share_log10"] = [float(v) for v in np.log10(g.bands[c] / g.n + 1e-12)]
            for j, line in enumerate(LINES):
                d[f"env_{line}"] = float(g.line_sums[j, c] / g.n)
            d["fb_peak_hz"] = d["fb_prominence"] = None
            if g.lines is not None:  # one speed: the peak of the group's mean spectrum
                floor = float(np.median(env[c, 1:])) or 1e-300
                d["fb_peak_hz"], kp = refined_peak(freqs, env[c], g.lines["fb"], 0.03)
                d["fb_prominence"] = float(env[c, kp] / floor)
            per_ch[name] = d
        out.append({"key": _key(by, values),
                    "condition": {k: _json_num(v) for k, v in zip(by, values)},
                    "windows": g.n, "simulations": len(g.sims),
                    "lines_hz": g.lines, "channels": per_ch})
    return {"format": FORMAT, "version": VERSION,
            "dataset": {k: manifest.get(k) for k in ("name", "dataset_hash", "rows",
                                                     "simulations", "generator_version")},
            "sample_rate_hz": rate, "window": window, "channels": channels,
            "group_by": list(by), "n_bands": N_BANDS, "bin_hz": df,
            "envelope_band_hz": list(ENVELOPE_BAND_HZ), "groups": out}


def write_summary(summary: dict, path: str) -> None:
    """Write a summary as JSON, atomically, in the format of a dataset's ``stats.json``
    (``path``: a local path or a URI ``pyarrow.fs`` opens)."""
    parent, _, name = str(path).rstrip("/").rpartition("/")
    loc = S.locate(parent or ".")
    S.write_json_atomic(loc, loc.path(name), summary)


def load_summary(path: str) -> dict:
    """A summary written by ``brsbench-stats summarize`` (or a dataset's ``stats.json``),
    every field the comparison reads checked: a damaged or edited one is refused naming the
    file and the field, never a traceback."""
    again = "the summary is damaged: summarize the baseline dataset again"
    try:
        with open(path) as f:
            d = json.load(f)
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise UserError(f"{path} is not a brsbench-stats summary (not JSON: "
                        f"{getattr(err, 'msg', err.__class__.__name__)}); {again}") from None
    if not isinstance(d, dict):
        raise UserError(f"{path} is not a brsbench-stats summary (a JSON "
                        f"{type(d).__name__}); {again}")
    if d.get("format") != FORMAT:
        raise UserError(f"{path} is not a brsbench-stats summary (format {d.get('format')!r}); "
                        "make one with brsbench-stats summarize DATASET --out FILE")
    if d.get("version") != VERSION:
        raise UserError(f"{path} is a version {d.get('version')} summary, this brsbench reads "
                        f"version {VERSION}; summarize the baseline dataset again")
    _check_summary(d, path, again)
    return d


def _check_summary(d: dict, path: str, again: str) -> None:
    def need(ok: bool, where: str, what: str) -> None:
        if not ok:
            raise UserError(f"{path}: {where} is missing or not {what}; {again}")

    def num(v) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool)

    channels = d.get("channels")
    need(isinstance(channels, list) and all(isinstance(c, str) for c in channels), "channels",
         "a list of channel names")
    for key in ("sample_rate_hz", "window", "bin_hz"):
        need(num(d.get(key)), key, "a number")
    need(isinstance(d.get("group_by"), list), "group_by", "a list of label names")
    need(isinstance(d.get("groups"), list), "groups", "a list of groups")
    for i, g in enumerate(d["groups"]):
        where = f"groups[{i}]"
        need(isinstance(g, dict) and isinstance(g.get("key"), str), f"{where}.key", "a string")
        need(num(g.get("windows")), f"{where}.windows", "a number")
        need(isinstance(g.get("channels"), dict), f"{where}.channels", "a mapping")
        for ch in channels:
            c = g["channels"].get(ch)
            need(isinstance(c, dict), f"{where}.channels.{ch}", "a channel's statistics")
            for k in TIME_KEYS:
                need(isinstance(c.get(k), dict) and num(c[k].get("mean")),
                     f"{where}.channels.{ch}.{k}.mean", "a number")
            band = c.get("band_share_log10")
            need(isinstance(band, list) and all(num(v) for v in band),
                 f"{where}.channels.{ch}.band_share_log10", "a list of numbers")
            for line in LINES:
                need(num(c.get(f"env_{line}")), f"{where}.channels.{ch}.env_{line}", "a number")
            for k in ("fb_prominence", "fb_peak_hz"):
                need(c.get(k) is None or num(c.get(k)), f"{where}.channels.{ch}.{k}",
                     "a number or null")


def _values(ch: dict, rms: float) -> dict[str, tuple[list, float, float]]:
    """statistic -> (values, rtol, atol) of one channel of one group."""
    out = {}
    for k in TIME_KEYS:
        rt, at = TOLERANCES[k]
        out[k] = ([ch[k]["mean"]], rt, at)
    rt, at = TOLERANCES["band_share_log10"]
    out["band_share_log10"] = (ch["band_share_log10"], rt, at)
    for line in LINES:
        rt, at = TOLERANCES[f"env_{line}"]
        out[f"env_{line}"] = ([ch[f"env_{line}"]], rt, at * rms)
    return out


def compare(baseline: dict, current: dict) -> list[dict]:
    """What drifted from ``baseline`` to ``current``: one dict per statistic out of tolerance
    (group, channel, statistic, band index, baseline, current, tolerance), and one per group or
    channel present on one side only. Empty when they agree."""
    drift: list[dict] = []
    def layout(s):
        return (f"{s['channels']} @ {s['sample_rate_hz']:g} Hz x {s['window']}, by "
                f"{'/'.join(s['group_by'])}")

    if layout(baseline) != layout(current):
        drift.append({"group": "*", "channel": "*", "statistic": "layout",
                      "baseline": layout(baseline), "current": layout(current),
                      "tolerance": "equal"})
        return drift
    base_groups = {g["key"]: g for g in baseline["groups"]}
    cur_groups = {g["key"]: g for g in current["groups"]}
    for key in sorted(set(base_groups) ^ set(cur_groups)):
        drift.append({"group": key, "channel": "*", "statistic": "group",
                      "baseline": "present" if key in base_groups else "absent",
                      "current": "present" if key in cur_groups else "absent",
                      "tolerance": "same groups"})
    bin_hz = baseline["bin_hz"]
    for key in sorted(set(base_groups) & set(cur_groups)):
        bg, cg = base_groups[key], cur_groups[key]
        if bg["windows"] != cg["windows"]:
            drift.append({"group": key, "channel": "*", "statistic": "windows",
                          "baseline": bg["windows"], "current": cg["windows"],
                          "tolerance": "equal"})
        for ch in baseline["channels"]:
            b, c = bg["channels"][ch], cg["channels"][ch]
            rms = abs(b["rms"]["mean"])
            bv, cv = _values(b, rms), _values(c, rms)
            if b["fb_prominence"] is not None and c["fb_peak_hz"] is not None and \
                    b["fb_prominence"] >= FB_PROMINENCE:
                rt, at = TOLERANCES["fb_peak_hz"]
                bv["fb_peak_hz"] = ([b["fb_peak_hz"]], rt, at * bin_hz)
                cv["fb_peak_hz"] = ([c["fb_peak_hz"]], rt, at * bin_hz)
            for stat, (vals, rt, at) in bv.items():
                for i, (x0, x1) in enumerate(zip(vals, cv[stat][0])):
                    tol = at + rt * abs(x0)
                    if not abs(x1 - x0) <= tol:
                        drift.append({"group": key, "channel": ch,
                                      "statistic": stat + (f"[{i}]" if len(vals) > 1 else ""),
                                      "baseline": x0, "current": x1, "tolerance": tol})
    return drift


def generators_line(baseline: dict, current: dict) -> str:
    """Which generator wrote each side (the manifests' ``generator_version``): a kernel change
    moves signals, so a comparison across versions says so before its table."""
    vb, vc = ((s.get("dataset") if isinstance(s.get("dataset"), dict) else {}).get(
        "generator_version", "unknown") for s in (baseline, current))
    hb, hc = ((s.get("dataset") if isinstance(s.get("dataset"), dict) else {}).get(
        "dataset_hash") for s in (baseline, current))
    configs = ("" if hb == hc or None in (hb, hc) else
               f"; of different configs (dataset hash {hb} against {hc}: what drifted below "
               "may be the config's change, not the generator's)")
    if vb == vc:
        return f"both written by brsbench {vb}" + configs
    return (f"written by different generators: baseline brsbench {vb}, current brsbench {vc} "
            "(what drifted below may be the generator's change)" + configs)


def drift_table(drift: list[dict]) -> str:
    """The drift as a Markdown table (``no drift`` when empty)."""
    if not drift:
        return "no drift: every statistic within its tolerance"
    lines = ["| group | channel | statistic | baseline | current | change | tolerance |",
             "|---|---|---|---|---|---|---|"]
    for d in drift:
        b, c, t = d["baseline"], d["current"], d["tolerance"]
        if isinstance(b, float) and isinstance(c, float):
            rel = f"{(c - b) / abs(b):+.2%}" if b else f"{c - b:+.3g}"
            lines.append(f"| {d['group']} | {d['channel']} | {d['statistic']} | {b:.6g} | "
                         f"{c:.6g} | {rel} | {t:.3g} |")
        else:
            lines.append(f"| {d['group']} | {d['channel']} | {d['statistic']} | {b} | {c} | | "
                         f"{t} |")
    return "\n".join(lines)


def card_table(summary: dict) -> list[str]:
    """The summary for the dataset card: per defect size and SNR (pooled over the other
    conditions, weighted by windows), each channel's RMS and kurtosis and the fb line."""
    # a dataset that places defects beyond the ball keeps its locations apart
    keys = (("defect_mm", LOCATION_COLUMN, "snr_db")
            if LOCATION_COLUMN in summary.get("group_by", ()) else ("defect_mm", "snr_db"))
    pooled: dict = defaultdict(lambda: defaultdict(lambda: np.zeros(4)))
    for g in summary["groups"]:
        cond = tuple(g["condition"].get(k, "drawn") for k in keys)
        for ch, d in g["channels"].items():
            pooled[cond][ch] += g["windows"] * np.array(
                [d["rms"]["mean"], d["kurtosis"]["mean"], d["env_fb"], 1.0])
    chans = summary["channels"]
    head = "| " + " | ".join(keys) + " | " + " | ".join(
        f"{c} RMS | {c} kurtosis | {c} envelope at fb" for c in chans) + " |"
    lines = [head, "|" + "---|" * len(keys) + "---|" * (3 * len(chans))]

    def order(cond):  # sizes up (locations in their order); SNR from clean to the noisiest
        def num(v):
            return math.inf if v == "inf" else (-1.0 if v == "drawn" else float(v))
        return (num(cond[0]), *cond[1:-1], -num(cond[-1]))

    for cond in sorted(pooled, key=order):
        cells = []
        for ch in chans:
            s = pooled[cond][ch]
            cells += [f"{s[0] / s[3]:.4g}", f"{s[1] / s[3]:.2f}", f"{s[2] / s[3]:.3g}"]
        shown = [v if isinstance(v, str) else _num(v) for v in cond]
        lines.append("| " + " | ".join(shown) + " | " + " | ".join(cells) + " |")
    return lines
