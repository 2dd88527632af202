"""brsbench.datasets: labelled Parquet shards of simulated vibration, from Hydra sweeps.

``write_dataset`` (the ``brsbench-generate`` job) writes shards, a manifest and a dataset card;
``open_dataset`` reads them back as a ``pyarrow.dataset`` with the schema and the shards checked;
``load_windows`` gives numpy arrays; ``brsbench.datasets.torch.ShardedWindows`` feeds torch.
"""

if __name__ != "brsbench.datasets":
    raise ImportError(
        f"this folder is the package 'brsbench.datasets', imported here as {__name__!r}; "
        "install the project (pip install -e .) and write 'import brsbench.datasets' so that "
        "Hugging Face's 'datasets' is not shadowed")

from .read import (  # noqa: E402
    CorruptShardError,
    dataset_meta,
    load_windows,
    open_dataset,
    read_labels,
    read_table,
)
from .sweep import SimPoint, build_points  # noqa: E402
from .write import DatasetExistsError, WriteReport, write_dataset  # noqa: E402

__all__ = [
    "CorruptShardError",
    "DatasetExistsError",
    "SimPoint",
    "WriteReport",
    "build_points",
    "dataset_meta",
    "load_windows",
    "open_dataset",
    "read_labels",
    "read_table",
    "write_dataset",
]
