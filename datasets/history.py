"""The target's healthy history as the background of a generated dataset (``background_dir``).

For a user with months of healthy recordings of their own machine and no labelled fault:
every row of the dataset is a real healthy window of the target, and a defective row adds the
simulated defect's contribution at the sensor (docs/model.md section 15):

    row = real window + s * (defective simulation - healthy simulation)

the two simulations of one point sharing its seed, rotor, randomised keys, sensor path and
measurement chain, so that everything but the defect cancels. The difference is taken without
the chain's additive parts (background noise, tones: they would cancel, and float32 would keep
their rounding) and without white noise (``sweep.snr_db`` must be ``[inf]``): the real window
already carries the target's noise. The chain's linear parts (gain, roll-off) stay, applied
to both runs alike. ``s``, the severity factor, is drawn log-uniformly in
``background_severity`` per simulation; a healthy row is a real window and nothing else.

Background windows are never test windows: each healthy recording of ``background_dir`` is
split in time, its first ``background_fraction`` of windows (by window index) the history
this module draws from, the rest left for testing. The manifest records the background's path,
content hash and the windows used (``history_record``); the sim-to-real step drops them from a
test set of the same real dataset (``brsbench.models.history``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from brsbench.config import GenerateConfig
from brsbench.errors import UserError, invalid

#: the label columns a history-based dataset adds, with their types: the real window each row
#: stands on (its recording and window index in background_dir) and the severity factor (0 for
#: a healthy row: nothing is added)
EXTRA = [("background_recording", "int32"), ("background_window", "int32"),
         ("background_severity", "double")]
#: the measurement chain's keys that stay in the difference: the linear ones
LINEAR_CHAIN = ("gain_db", "rolloff_hz", "rolloff_order")
#: the stream of a simulation's severity and background draws, beside its seed (the
#: simulation's own SeedSequence children are left as they are)
STREAM = 0x48495354


@dataclass
class Background:
    """The history of a real dataset: its healthy recordings' first windows, in the channel
    order of the generated dataset."""

    path: str
    name: str
    dataset_hash: str
    content_hash: str
    fraction: float
    windows: np.ndarray  # (n, n_channels, window) float32: every history window
    recording: np.ndarray  # (n,) the recording of each
    window_index: np.ndarray  # (n,) its window index in that recording
    recordings: list  # per healthy recording: recording, source_file, windows, history

    def record(self) -> dict:
        """What the manifest says of the history: enough to find every window used."""
        return {"path": self.path, "name": self.name, "dataset_hash": self.dataset_hash,
                "content_hash": self.content_hash, "fraction": self.fraction,
                "recordings": self.recordings}


def history_split(recording: np.ndarray, window_index: np.ndarray, healthy: np.ndarray,
                  fraction: float) -> np.ndarray:
    """The rows of a real dataset that are history: of each healthy recording, the windows
    whose index is below ``floor(fraction * its windows)``."""
    out = np.zeros(len(recording), dtype=bool)
    for r in np.unique(recording[healthy]):
        sel = healthy & (recording == r)
        n_hist = int(math.floor(fraction * sel.sum()))
        out |= sel & (window_index < n_hist)
    return out


def check_config(cfg: GenerateConfig) -> None:
    """What a history-based dataset refuses: white noise (the real window carries the noise)
    and randomised additive parts of the chain (they are not applied)."""
    lo, hi = (list(cfg.background_severity) + [None, None])[:2]
    if len(cfg.background_severity) != 2 or lo > hi:
        raise invalid("background_severity", list(cfg.background_severity),
                      "[low, high] with 0 < low <= high",
                      "give the severity factor's range, e.g. background_severity=[0.5,2.0]")
    finite = [s for s in cfg.sweep.snr_db if not math.isinf(s)]
    if finite:
        raise invalid("sweep.snr_db", list(cfg.sweep.snr_db), "[inf] with background_dir",
                      "the real background windows carry the target's own noise; pass "
                      "sweep.snr_db=[inf]")
    for r in cfg.randomize:
        group, _, name = r.key.partition(".")
        if group == "measurement" and name.split("[")[0] not in LINEAR_CHAIN:
            raise invalid("randomize", r.key, f"no additive measurement key with background_dir "
                          f"(only {['measurement.' + k for k in LINEAR_CHAIN]})",
                          "the real windows carry the background and tones; remove the "
                          "entry from randomize")


def linear_chain(m):
    """The measurement chain without its additive parts: the gain and the roll-off."""
    return dataclasses.replace(m, background_rms=0.0, shaft_tone_rms=0.0, line_tone_rms=0.0,
                               tones_rms=[0.0] * len(m.tones_rms),
                               background_shaft_modulation=[])


def load_background(cfg: GenerateConfig) -> Background:
    """The history of ``cfg.background_dir``, checked against the dataset to generate: a
    finished real dataset at its sample rate and window, holding its channels, with at least
    one healthy recording long enough for one history window."""
    from .read import content_hash, dataset_meta, load_windows, open_verified

    path = cfg.background_dir
    fix = ("import the target's healthy recordings with brsbench-import (README \"Real "
           "recordings\") and pass background_dir=<its out_dir>")
    if path in (None, "", "???"):
        raise invalid("background_dir", path, "the path of a real dataset", fix)
    try:
        ds, manifest = open_verified(path, key="background_dir")
    except FileNotFoundError as err:
        raise UserError(f"{err}; {fix}") from None
    meta = dataset_meta(ds)
    if not (meta.get("real") and manifest.get("real")):
        raise invalid("background_dir", path, "a real dataset (made by brsbench-import)",
                      f"{path} is synthetic ({manifest.get('name')!r}); {fix}")
    rate = float(meta["config"]["sample_rate_hz"])
    if abs(rate - cfg.sample_rate_hz) > 1e-9 * rate:
        raise UserError(f"background_dir={path!r} is sampled at {rate:g} Hz and sample_rate_hz="
                        f"{cfg.sample_rate_hz:g}; import it again with brsbench-import "
                        f"sample_rate_hz={cfg.sample_rate_hz:g}, or generate with "
                        f"sample_rate_hz={rate:g}")
    if int(meta["window"]) != cfg.window:
        raise UserError(f"background_dir={path!r} has windows of {int(meta['window'])} samples "
                        f"and window={cfg.window}; import it again with brsbench-import "
                        f"window={cfg.window}, or generate with window={int(meta['window'])}")
    missing = [c for c in cfg.channels if c not in meta["channels"]]
    if missing:
        raise UserError(f"background_dir={path!r} has channels {list(meta['channels'])} and "
                        f"channels={list(cfg.channels)}; import the sensor under {missing} "
                        f"(brsbench-import channel={missing[0]}), or generate with "
                        f"channels={list(meta['channels'])}")
    x, table = load_windows(ds, channels=list(cfg.channels))
    labels = {k: np.asarray(v) for k, v in table.to_pydict().items()}
    healthy = labels["condition"] == "healthy"
    if not healthy.any():
        raise invalid("background_dir", path, "a real dataset with a healthy recording",
                      f"its conditions are "
                      f"{sorted(set(np.asarray(labels['condition']).astype(str).tolist()))}; "
                      "import the "
                      "target's healthy recordings")
    rec, win = labels["recording"].astype(np.int64), labels["window_index"].astype(np.int64)
    hist = history_split(rec, win, healthy, cfg.background_fraction)
    sha = {int(src["recording"]): src.get("sha256") for src in manifest.get("sources", [])}
    recordings = []
    for r in np.unique(rec[healthy]):
        sel = healthy & (rec == r)
        n_hist = int((hist & sel).sum())
        if n_hist == 0:
            raise invalid("background_fraction", cfg.background_fraction,
                          f"a share that keeps a window of recording {int(r)} "
                          f"({int(sel.sum())} windows) as history",
                          f"raise background_fraction to at least {1.0 / sel.sum():.3g}")
        recordings.append({"recording": int(r),
                           "source_file": str(labels["source_file"][sel][0]),
                           "sha256": sha.get(int(r)),
                           "windows": int(sel.sum()),
                           "history_windows": sorted(int(i) for i in win[hist & sel])})
    order = np.lexsort((win[hist], rec[hist]))
    rows = np.flatnonzero(hist)[order]
    return Background(path=path, name=manifest["name"], dataset_hash=manifest["dataset_hash"],
                      content_hash=content_hash(manifest), fraction=cfg.background_fraction,
                      windows=np.ascontiguousarray(x[rows]), recording=rec[rows],
                      window_index=win[rows], recordings=recordings)


def draws(seed: int, n_windows: int, n_pool: int, severity: tuple[float, float]
          ) -> tuple[float, np.ndarray]:
    """A simulation's severity factor (log-uniform in ``severity``) and the history windows
    (indices into the pool) its windows stand on: distinct while the pool allows."""
    rng = np.random.default_rng([int(seed), STREAM])
    lo, hi = severity
    s = float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    idx = rng.choice(n_pool, n_windows, replace=n_pool < n_windows)
    return s, idx


def compose(bg: Background, seed: int, n_windows: int, window: int, severity,
            contribution: np.ndarray | None) -> tuple[np.ndarray, dict, float]:
    """One simulation's record (channels x n_windows * window, float32): the history windows
    its seed draws, each plus ``s`` times its part of ``contribution`` (the defective minus the
    healthy run; None for a healthy point: the real windows alone, ``s`` reported as 0); with
    the per-window label columns."""
    s, idx = draws(seed, n_windows, len(bg.windows), tuple(severity))
    base = bg.windows[idx]  # (n_windows, n_channels, window)
    if contribution is None:
        s = 0.0
        out = base
    else:
        c = contribution[:, :n_windows * window].reshape(len(contribution), n_windows, window)
        out = (base.astype(np.float64) + s * c.transpose(1, 0, 2)).astype(np.float32)
    record = np.ascontiguousarray(out.transpose(1, 0, 2).reshape(out.shape[1], -1))
    cols = {"background_recording": bg.recording[idx].astype(np.int32),
            "background_window": bg.window_index[idx].astype(np.int32)}
    return record, cols, s
