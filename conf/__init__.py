"""The Hydra configs of brsbench, shipped inside the package (``pkg://brsbench.conf``)."""
