"""The sim-to-real track on a training set built on the target's healthy history
(``brsbench-generate background_dir=...``, ``brsbench.datasets.history``).

Two things follow from a training set whose rows stand on real windows of the target:

- **its history windows are never test windows**: when the real test set is the dataset the
  history came from (by content hash), its history windows (recorded in the training set's
  manifest) are dropped from the test set, their number said in the record; a test set that
  shares a source file with the history but is another import of it (other windows, another
  rate) is refused, since its windows cannot be told apart from the history's;
- **one-class controls**: what the healthy history alone tells, without a simulation and
  without a label: an alarm above the history's 99th percentile of the window's RMS, one
  above its 99th percentile of kurtosis, and an IsolationForest on the feature models'
  features (``make_features``) whose offset is the history's 1 % contamination (its 99th
  percentile of anomaly score). Each is fitted on the history windows alone and answers the
  detect task only: healthy or not is all a model of healthy data can say.
"""

from __future__ import annotations

import numpy as np

from brsbench.errors import invalid, is_number

#: the history's percentile above which a one-class control alarms
PERCENTILE = 99.0
#: the share of each named healthy recording taken as history (``split.history_fraction``)
HISTORY_FRACTION = 0.5
#: the one-class controls' names in a record's controls, in the board's order
ONE_CLASS = ("history_rms", "history_kurtosis", "history_iforest")
#: what a record says for the tasks a one-class control cannot answer
CANNOT_ANSWER = ("a one-class control, fitted on healthy windows alone, says healthy or not: "
                 "it answers the detect task only")


def background_of(manifest: dict) -> dict | None:
    """The training set's background record (``brsbench.datasets.history``), or None for a
    dataset not built on a real history; a record of another shape (a damaged or edited
    manifest) is refused by name, before any of it is read."""
    bg = manifest.get("background")
    if bg is None:
        return None
    fix = "regenerate the training set with brsbench-generate background_dir=<the real set>"
    where = f"the training set's manifest ({manifest.get('name')!r}): background"

    def bad(key, value, expected):
        return invalid(f"{where}.{key}" if key else where, value, expected, fix)

    if not isinstance(bg, dict):
        raise bad("", bg, "a mapping")
    for key in ("path", "content_hash"):
        if not isinstance(bg.get(key), str):
            raise bad(key, bg.get(key), "a string")
    if not (is_number(bg.get("fraction")) and 0 < bg["fraction"] < 1):
        raise bad("fraction", bg.get("fraction"), "a number in (0, 1)")
    recs = bg.get("recordings")
    if not isinstance(recs, list) or not recs:
        raise bad("recordings", recs, "a non-empty list")
    for i, r in enumerate(recs):
        ok = (isinstance(r, dict) and _whole(r.get("recording"))
              and isinstance(r.get("history_windows"), list)
              and all(_whole(w) for w in r["history_windows"]))
        if not ok:
            raise bad(f"recordings[{i}]", r, "{recording: an integer, history_windows: a "
                      "list of integers, ...}")
    return bg


#: an import's conditions that say a recording is faulty (``datasets.importer``)
FAULTY = frozenset({"ball", "inner_race", "outer_race"})


def split_history(test_dir: str, recordings, fraction, labels: dict, manifest: dict,
                  content: str, prefix: str = "split.") -> dict:
    """The healthy history a user names on the real test set itself
    (``split.history_recordings``, ``split.history_fraction``): of each named recording, the
    windows whose index is below ``floor(fraction * its windows)`` (its start in time, as
    ``background_fraction`` takes it), in the shape of a background record (``background_of``)
    so that the same code drops them from the test set and fits the one-class controls on
    them. The recordings are the user's word that the machine was healthy then: no class label
    of the test set is read, but a recording the import itself calls faulty (its table's
    ``condition``) contradicts that word and is refused, as is one whose source file another
    recording reads too (another channel of it) unless both are named. Refused by key
    (``prefix`` + the key: ``split.`` for the bench, none for ``brsbench-predict``): an empty
    or unknown recording, a fraction outside (0, 1), one that leaves a recording no history
    window."""
    fix_r = "name the healthy recordings of the dataset by their recording number"
    if isinstance(recordings, (int, str)) or not hasattr(recordings, "__iter__"):
        recordings = [recordings]
    recordings = list(recordings)
    if not recordings or not all(_whole(r) for r in recordings) or len(set(recordings)) < len(
            recordings):
        raise invalid(f"{prefix}history_recordings", recordings,
                      "a list of distinct recording numbers", fix_r + ", e.g. [97]")
    if not (is_number(fraction) and 0 < fraction < 1):
        raise invalid(f"{prefix}history_fraction", fraction, "a number in (0, 1)",
                      "the share of each history recording's windows, from its start, taken "
                      "as history (0.5 by default); the rest stays for testing")
    if "recording" not in labels:
        raise invalid(f"{prefix}history_recordings", recordings,
                      "recordings of a real import (brsbench-import)",
                      f"{test_dir!r} has no recording column (a generated dataset); name "
                      "healthy recordings of an import of the machine")
    rec = np.asarray(labels["recording"]).astype(np.int64)
    win = np.asarray(labels["window_index"]).astype(np.int64)
    present = sorted(set(rec.tolist()))
    sha = {int(src["recording"]): src.get("sha256") for src in manifest.get("sources", [])
           if "recording" in src}
    cond = (np.asarray(labels["condition"]).astype(str) if "condition" in labels
            else np.full(len(rec), "unknown"))
    out = []
    for r in recordings:
        sel = rec == r
        if not sel.any():
            raise invalid(f"{prefix}history_recordings", recordings,
                          f"recordings of {test_dir!r} (it holds {present})",
                          f"recording {r} is not in it; " + fix_r)
        said = sorted(set(cond[sel].tolist()) & FAULTY)
        if said:  # the user's own table calls it faulty: two words that cannot both hold
            raise invalid(f"{prefix}history_recordings", recordings,
                          "recordings the import does not call faulty (healthy, or unknown)",
                          f"recording {r} is imported as {said[0]}; a history is the machine "
                          "known healthy: name its healthy recordings, or correct the "
                          "recording's condition in the import's table")
        n_hist = int(np.floor(fraction * sel.sum()))
        if n_hist == 0:
            raise invalid(f"{prefix}history_fraction", fraction,
                          f"a share that keeps a window of recording {r} ({int(sel.sum())} "
                          "windows) as history",
                          f"raise {prefix}history_fraction to at least {1.0 / sel.sum():.3g}")
        siblings = sorted(o for o, h in sha.items() if h is not None and h == sha.get(int(r))
                          and o != int(r) and o not in recordings and o in present)
        if siblings:  # another reading of the same stretch of time: it would be tested
            raise invalid(f"{prefix}history_recordings", recordings,
                          "every recording of a named one's source file",
                          f"recording {siblings[0]} is another reading of recording {r}'s file "
                          "(the same sha256: another channel of it), whose same windows would "
                          f"stay in the test set; name both ({sorted([int(r), *siblings])}), "
                          "or import one reading of the file")
        hist = sorted(int(i) for i in np.sort(win[sel])[:n_hist])
        out.append({"recording": int(r), "sha256": sha.get(int(r)), "windows": int(sel.sum()),
                    "history_windows": hist})
    return {"path": test_dir, "content_hash": content, "fraction": float(fraction),
            "recordings": out, "source": f"{prefix}history_recordings"}


def named_history(path: str, recordings, fraction, labels: dict, manifest: dict,
                  class_names, prefix: str = "split.") -> dict:
    """``split_history`` for a model of ``class_names``, ``fraction`` None meaning
    ``HISTORY_FRACTION``: refused by key for a model without a healthy class, whose decision a
    healthy history cannot set (the bench's ``split.history_recordings`` and
    ``brsbench-predict``'s ``history_recordings`` alike)."""
    from .data import content_hash

    if "healthy" not in class_names:
        raise invalid(f"{prefix}history_recordings", recordings,
                      "unset for a model without a healthy class",
                      f"its classes are {list(class_names)}: a healthy history sets the "
                      "healthy decision, so use a training set with healthy rows, or leave it "
                      "out")
    return split_history(path, recordings, HISTORY_FRACTION if fraction is None else fraction,
                         labels, manifest, content_hash(manifest), prefix=prefix)


def _whole(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def history_mask(bg: dict, labels: dict) -> np.ndarray:
    """The rows of the background's own real dataset (its labels) that are history windows."""
    rec = np.asarray(labels["recording"]).astype(np.int64)
    win = np.asarray(labels["window_index"]).astype(np.int64)
    out = np.zeros(len(rec), dtype=bool)
    for r in bg["recordings"]:
        out |= (rec == r["recording"]) & np.isin(win, r["history_windows"])
    return out


def check_test_history(bg: dict, test_dir: str, manifest_r: dict, content: str) -> bool:
    """Whether the real test set ``test_dir`` (its manifest, its content hash) is the
    history's own dataset (whose history windows must then be dropped). Refuses one that
    holds a history recording's source file in another import."""
    if content == bg["content_hash"]:
        return True
    mine = {r.get("sha256") for r in bg["recordings"]} - {None}
    shared = sorted(s["file"] for s in manifest_r.get("sources", []) if s.get("sha256") in mine)
    if shared:
        raise invalid("split.test_dir", test_dir,
                      "the real dataset the history came from, or one without its recordings",
                      f"it holds the history's source file(s) {shared} in another import than "
                      f"background_dir={bg['path']} (content {bg['content_hash']}), so its "
                      "history windows cannot be dropped; test on that import itself")
    return False


class OneClassControls:
    """The three one-class controls, fitted on healthy windows alone (``fit(X)``: no label
    is taken). ``thresholds_``: the RMS and kurtosis alarms' thresholds (the history's
    ``PERCENTILE`` of each) and the forest's offset; ``score(X)``: per control, a score that
    grows with the evidence of a fault, and its alarm (score above threshold)."""

    def __init__(self, sample_rate_hz: float = 25600.0, percentile: float = PERCENTILE,
                 random_state: int = 0):
        self.sample_rate_hz = sample_rate_hz
        self.percentile = percentile
        self.random_state = random_state

    @staticmethod
    def _stats(X) -> dict:
        from .sim2real import control_features

        f = control_features(np.asarray(X))
        return {"history_rms": f["rms"][:, 0], "history_kurtosis": f["kurtosis"][:, 0]}

    def _features(self, X, freqs) -> np.ndarray:
        import sklearn

        with sklearn.config_context(enable_metadata_routing=True):
            return self.features_.transform(X, freqs=np.asarray(freqs, dtype=np.float64))

    def fit(self, X, freqs):
        """Fit on healthy windows ``X`` and their characteristic frequencies ``freqs`` (``(n,
        len(LINE_COLUMNS))``, Hz); no label."""
        import sklearn
        from sklearn.ensemble import IsolationForest

        from .classical import features

        X = np.asarray(X)
        self.thresholds_ = {k: float(np.percentile(v, self.percentile))
                            for k, v in self._stats(X).items()}
        with sklearn.config_context(enable_metadata_routing=True):
            self.features_ = features(self.sample_rate_hz).fit(
                X[:2], freqs=np.asarray(freqs, dtype=np.float64)[:2])
        self.forest_ = IsolationForest(contamination=1.0 - self.percentile / 100.0,
                                       random_state=self.random_state)
        self.forest_.fit(self._features(X, freqs))
        self.thresholds_["history_iforest"] = float(-self.forest_.offset_)
        self.n_history_ = int(len(X))
        return self

    def score(self, X, freqs) -> dict[str, np.ndarray]:
        out = self._stats(X)
        out["history_iforest"] = -self.forest_.score_samples(self._features(X, freqs))
        return out


def one_class_record(task: str, controls: OneClassControls | None, test_x: np.ndarray,
                     freqs: np.ndarray, y: np.ndarray) -> dict:
    """The one-class controls' scores on the test windows: detect only (balanced accuracy of
    the alarm, AUROC of the score); for another task, why there is none."""
    from sklearn.metrics import roc_auc_score

    from .tasks import balanced_accuracy

    if task != "detect":
        return {"note": CANNOT_ANSWER}
    out = {}
    for name, s in controls.score(test_x, freqs).items():
        alarm = (s > controls.thresholds_[name]).astype(int)
        rec = {"balanced_accuracy": balanced_accuracy(y, alarm),
               "threshold": controls.thresholds_[name], "one_class": True}
        if len(np.unique(y)) == 2:
            rec["auroc"] = float(roc_auc_score(y, s))
        out[name] = rec
    return out
