"""brsbench.models: classifiers that detect and size ball defects, and their leaderboard."""

if __name__ != "brsbench.models":
    raise ImportError(
        f"this folder is the package 'brsbench.models', imported here as {__name__!r}; "
        "install the project (pip install -e .) and write 'import brsbench.models'")
