"""``brsbench-bifurcation out_dir=DIR``: Poincare sections over speeds, motion classes and the
diagram (the paper's figure 3)."""

from __future__ import annotations

import time

from omegaconf import OmegaConf

from brsbench.analysis.bifurcation import write_bifurcation

from . import hydra_command


def run(cfg) -> None:
    """``brsbench-bifurcation out_dir=DIR``: Poincare sections over speeds, motion classes and
    the diagram (the paper's figure 3)."""
    t = time.perf_counter()
    res = write_bifurcation(OmegaConf.to_container(cfg, resolve=True))
    s = res["sections"]
    print(f"{len(s.speeds_rpm)} speeds x {s.section.shape[2]} revolutions in "
          f"{time.perf_counter() - t:.1f} s\n")
    print(res["ranges"])
    print("\nwrote " + ", ".join(res["paths"].values()))


main = hydra_command("bifurcation", run)
