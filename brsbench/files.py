"""Writing local files so that none is ever half-written: a hidden temporary in the same
folder, renamed into place once complete (``os.replace`` is atomic on one filesystem).

Datasets, which may live on any ``pyarrow.fs`` filesystem, use the same temporary names through
``brsbench.datasets.shards``.
"""

from __future__ import annotations

import contextlib
import json
import os
import uuid
from typing import Any, Iterator


def temp_name(final: str) -> str:
    """A hidden, unique temporary name beside ``final``: ``<dir>/.<name>.tmp-<12 hex>``."""
    head, _, tail = final.rpartition("/")
    return f"{head + '/' if head else ''}.{tail}.tmp-{uuid.uuid4().hex[:12]}"


@contextlib.contextmanager
def atomic_path(path: str) -> Iterator[str]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``, on any error
    (an interrupt included) it is removed and ``path`` is left as it was."""
    path = os.path.abspath(path)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = temp_name(path)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_text_atomic(path: str, text: str) -> None:
    with atomic_path(path) as tmp, open(tmp, "w") as f:
        f.write(text)


def json_text(obj: Any) -> str:
    """The project's JSON layout: sorted keys, two-space indent, a final newline."""
    return json.dumps(obj, indent=2, sort_keys=True, default=float) + "\n"


def write_json_atomic(path: str, obj: Any) -> None:
    write_text_atomic(path, json_text(obj))
