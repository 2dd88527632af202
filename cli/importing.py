"""``brsbench-import``: real recordings as a dataset in the schema of a generated one."""

from __future__ import annotations

from omegaconf import OmegaConf

from brsbench.datasets.importer import import_recordings

from . import hydra_command
from .generate import overrides_command


def run(cfg) -> None:
    """``brsbench-import``: real recordings as a dataset in the schema of a generated one."""
    report = import_recordings(OmegaConf.to_container(cfg, resolve=True),
                               command=overrides_command("brsbench-import"))
    print(f"{report.out_dir}: {report.rows} windows from {report.recordings} recordings "
          f"(dataset hash {report.dataset_hash}); manifest.json and README.md written")


main = hydra_command("import", run)
