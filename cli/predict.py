"""``brsbench-predict``: a saved model applied to every window of a dataset."""

from __future__ import annotations

import os

import pyarrow as pa
import pyarrow.parquet as pq

from brsbench.files import atomic_path, write_json_atomic
from brsbench.models.persist import predict_dataset

from . import hydra_command


def check_out_dir(out_dir: str) -> None:
    """Refuse an ``out_dir`` that is, or lies under, a file: it could never be written."""
    path = os.path.abspath(out_dir)
    while not os.path.exists(path):
        path = os.path.dirname(path)
    if not os.path.isdir(path):
        raise NotADirectoryError(f"out_dir={out_dir}: {path} is a file, not a folder; pass "
                                 "out_dir=<a folder> for predictions.parquet and summary.json")


def run(cfg) -> None:
    """``brsbench-predict``: a saved model applied to every window of a dataset."""
    from omegaconf import OmegaConf

    from brsbench.config import PredictConfig, load as load_config

    # every key typed and checked, an unknown one (a '+history_recording=[3]' Hydra would
    # append) refused by name, before anything is read
    cfg = load_config(PredictConfig, OmegaConf.to_container(cfg, resolve=True,
                                                            throw_on_missing=False))
    from brsbench.errors import invalid

    for key, what in (("model", "a results JSON of brsbench-bench ... save_model=true, or its "
                       ".model folder"), ("data_dir", "a dataset (brsbench-import or -generate)")):
        if getattr(cfg, key) in ("", "???"):
            raise invalid(key, getattr(cfg, key), what, f"pass {key}=<path>")
    check_out_dir(cfg.out_dir)  # before the prediction, not after all its work
    recordings = None if cfg.history_recordings is None else list(cfg.history_recordings)
    cols, summary = predict_dataset(cfg.model, cfg.data_dir, adabn=cfg.adabn,
                                    module=cfg.module, history_recordings=recordings,
                                    history_fraction=cfg.history_fraction,
                                    other_target=cfg.other_target)
    os.makedirs(cfg.out_dir, exist_ok=True)
    with atomic_path(os.path.join(cfg.out_dir, "predictions.parquet")) as tmp:
        pq.write_table(pa.table(cols), tmp)
    write_json_atomic(os.path.join(cfg.out_dir, "summary.json"), summary)
    names = [k[2:] for k in cols if k.startswith("p_")]
    print(f"{summary['model']} ({summary['task']}) on {summary['dataset']['name']}: "
          f"{summary['windows']} windows"
          + (f", balanced accuracy {summary['balanced_accuracy']:.3f} over "
             f"{summary['windows_scored']}{_one_class(summary)}"
             if "balanced_accuracy" in summary else ""))
    if summary.get("history_windows_left_out"):
        print(f"({summary['history_windows_left_out']} windows of the history, which set its "
              "alarm, are marked history and left out of the votes and the scores, as the "
              "board leaves them out" + (", besides those left out above"
                                         if summary.get("adapted_windows_left_out") or
                                         summary.get("training_background_windows") else "")
              + ")")
    t = summary.get("adapted_to")
    if t is not None:
        where = ("batch-norm statistics re-estimated on these windows" if t["readapted_by_adabn"]
                 else "applied as it was adapted (other_target=true)" if not t["named"]
                 else "these windows' import" if t["same_import"]
                 else "the import its run scored" if t["run_test_import"]
                 else "another import, applied as adapted there (other_target=true)")
        print(f"(adapted, {t['adaptation']}, "
              + (f"to {t['windows']} unlabelled windows of {t['name']!r}, {t['path']}"
                 if t["named"] else "to an import its model.json does not name")
              + f": {where})")
        if summary.get("adapted_windows_left_out"):
            print(f"({summary['adapted_windows_left_out']} windows it was adapted to, the "
                  "first half of each recording, are marked adapted_window and left out of "
                  "the votes and the score, as its run left them out)")
    if summary.get("training_background_windows"):
        print(f"({summary['training_background_windows']} windows the model trained on, its "
              f"training set's healthy background from {summary['training_background_files']}, "
              "are marked training_background and left out of the votes and the score)")
    _votes(summary["recordings"], names)
    if summary.get("envelope_note"):
        print(f"({summary['envelope_note']})")
    h = summary.get("history")
    if h is not None:
        print(f"\nUnder the history threshold (recordings {h['history_recordings']}, their "
              f"first {100 * h['fraction']:.0f} %: {h['history_windows']} windows, "
              f"{h['history_called_healthy']:.2f} of them called healthy), the other windows"
              + (f" (the history's AUROC against them, healthy against the rest, a detection "
                 f"figure read with no label of theirs: {h['auroc_against_target']:.3f})"
                 if h.get("auroc_against_target") is not None else "")
              + (f": balanced accuracy {h['balanced_accuracy']:.3f} over {h['windows_scored']}"
                 f"{_one_class(h)}" if "balanced_accuracy" in h else ""))
        _votes(h["recordings"], names)
    print(f"wrote {cfg.out_dir}/predictions.parquet and {cfg.out_dir}/summary.json")


def _one_class(scores: dict) -> str:
    """What a balanced accuracy over windows of one labelled class is."""
    if scores.get("classes_scored") != 1:
        return ""
    return (" (of one labelled class: the share of its windows called that class, on healthy "
            "windows one less the false-alarm rate; no balance between classes)")


def _votes(recordings: list[dict], names: list[str]) -> None:
    """Each recording's shares and vote, and the family its envelope carries (its lines, read
    by no model: docs/model.md section 23)."""
    env = any("envelope" in r for r in recordings)
    print("| recording | true | windows | " + " | ".join(names) + " | vote |"
          + (" envelope carries |" if env else ""))
    print("|---|---|---|" + "---|" * len(names) + "---|" + ("---|" if env else ""))
    for r in recordings:
        print(f"| {r['recording']} | {r['true'] or '-'} | {r['windows']} | "
              + " | ".join(f"{r['shares'][n]:.2f}" for n in names) + f" | {r['vote']} |"
              + (f" {_envelope_cell(r)} |" if env else ""))


def _envelope_cell(r: dict) -> str:
    """The family a recording's envelope carries, marked too short to say, and the family
    its unshared lines carry where that differs (the first then rests on a shared line)."""
    cell = f"{r.get('envelope', '-')}{' (too short)' if r.get('envelope_short') else ''}"
    alone = r.get("envelope_unshared")
    if "envelope" in r and alone is not None and alone != r["envelope"] \
            and not r.get("envelope_short"):
        cell += f" (unshared lines: {alone})"
    return cell


main = hydra_command("predict", run, config_path="pkg://brsbench.conf.apps")
