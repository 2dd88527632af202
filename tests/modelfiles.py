"""Helpers of the tests that run brsbench-predict on a saved model folder and edit its
model.json as a crafter would (tests/models/test_persist.py, test_coral.py)."""

import json
import os

from brsbench.cli.predict import main as predict_main
from brsbench.models import persist


def cli(capsys, *args, out=False):
    """``brsbench-predict args`` as the console runs it: ``(exit status, stderr)``, with
    ``out`` ``(exit status, stderr, stdout)``."""
    capsys.readouterr()
    try:
        predict_main(list(args))
        code = 0
    except SystemExit as exit_:
        code = exit_.code
    said = capsys.readouterr()
    return (code, said.err.strip(), said.out) if out else (code, said.err.strip())


def reseal(folder):
    """Recompute a folder's digest over its (crafted) description and state file, as a
    deliberate crafter would: the field and state checks behind the digest must hold alone."""
    path = os.path.join(folder, "model.json")
    with open(path) as fh:
        desc = json.load(fh)
    kind = desc.get("kind") if desc.get("kind") in persist.STATE_FILE else "sklearn"
    state = os.path.join(folder, persist.STATE_FILE[kind])
    if "digest" in desc and os.path.isfile(state):
        desc["digest"] = persist.description_digest(desc, persist._file_sha256(state))
    with open(path, "w") as fh:
        json.dump(desc, fh)


def edit_json(folder, fn, sealed=True):
    """Edit a model.json; ``sealed``: with its digest recomputed (``reseal``)."""
    path = os.path.join(folder, "model.json")
    with open(path) as fh:
        desc = json.load(fh)
    fn(desc)
    with open(path, "w") as fh:
        json.dump(desc, fh)
    if sealed:
        reseal(folder)
