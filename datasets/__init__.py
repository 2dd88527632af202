"""brsbench.datasets: labelled Parquet shards of simulated vibration (Hydra sweeps)."""

if __name__ != "brsbench.datasets":
    raise ImportError(
        f"this folder is the package 'brsbench.datasets', imported here as {__name__!r}; "
        "install the project (pip install -e .) and write 'import brsbench.datasets' so that "
        "Hugging Face's 'datasets' is not shadowed")
