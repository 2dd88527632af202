"""``brsbench-generate``: write a dataset, or one shard of it (``shard.index=``)."""

from __future__ import annotations

import shlex

from hydra.core.hydra_config import HydraConfig
from omegaconf import OmegaConf

from brsbench.datasets import write_dataset

from . import hydra_command


def overrides_command(name: str, shard_count: int | None = None) -> str:
    """The command line that makes this output. A job of a multirun over shards stands for the
    whole multirun: its own ``shard.index=N`` becomes ``-m 'shard.index=range(0,count)'``."""
    task = list(HydraConfig.get().overrides.task)
    per_shard = any(o.startswith("shard.index=") for o in task)
    task = [o for o in task if not o.startswith("shard.index=")]
    if per_shard and shard_count is not None:
        return " ".join([name, "-m", *(shlex.quote(o) for o in task),
                         shlex.quote(f"shard.index=range(0,{shard_count})")])
    return " ".join([name, *(shlex.quote(o) for o in task)])


def run(cfg) -> None:
    """``brsbench-generate``: write a dataset, or one shard of it (``shard.index=``)."""
    report = write_dataset(OmegaConf.to_container(cfg, resolve=True),
                           command=overrides_command("brsbench-generate", cfg.shard.count))
    done = "complete: manifest.json and README.md written" if report.complete else \
        "waiting for the other shards"
    print(f"{report.out_dir}: shards written {report.written}, verified and skipped "
          f"{report.skipped}; {report.rows} rows in {report.seconds:.1f} s "
          f"({report.simulate_seconds:.1f} s simulating); {done}")
    if report.summary:
        print(report.summary)


main = hydra_command("generate", run)
