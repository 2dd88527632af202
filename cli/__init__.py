"""The console commands (``[project.scripts]`` in pyproject.toml), the roof of the package.

One module per command, each importing at its top what it runs (so ``brsbench-simulate`` loads
neither torch nor scikit-learn), and one error path for all of them:

- a user error (``brsbench.errors.USER_ERRORS``: bad input, a failed simulation, a damaged
  dataset) prints ``error: <message>`` on one line and exits 2; so does a config Hydra cannot
  compose (a misspelt key, a value of the wrong type), which Hydra reports itself;
- anything else is a bug and keeps its traceback (exit 1).

The folder ``cli/`` is mapped to ``brsbench.cli`` (pyproject.toml): the commands are the top
floor and live apart from the foundation in ``brsbench/`` (config, errors, files) that every
floor imports (README, "Layout").
"""

from __future__ import annotations

if __name__ != "brsbench.cli":
    raise ImportError(
        f"this folder is the package 'brsbench.cli', imported here as {__name__!r}; install the "
        "project (pip install -e .) and write 'import brsbench.cli'")

import sys
from typing import Any, Callable

from brsbench.config import register_configs
from brsbench.errors import USER_ERRORS

#: Exit status of a user error.
USER_ERROR_EXIT = 2


def report(err: BaseException) -> None:
    """Print a user error as one line on stderr."""
    text = " ".join(str(err).split())
    print(f"error: {text}", file=sys.stderr)


def guarded(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """Run ``fn``; a user error becomes one line and exit status 2."""
    try:
        return fn(*args, **kwargs)
    except USER_ERRORS as err:
        report(err)
        raise SystemExit(USER_ERROR_EXIT) from None


def hydra_command(config_name: str, task: Callable[[Any], None],
                  config_path: str = "pkg://brsbench.conf") -> Callable[..., None]:
    """A console entry point running ``task(cfg)`` on the Hydra config ``config_name`` of
    ``config_path`` (``brsbench.conf``), with the project's error path."""

    def main(argv: list[str] | None = None) -> None:
        import hydra

        register_configs()
        started = []

        @hydra.main(config_path=config_path, config_name=config_name,
                    version_base="1.3")
        def _app(cfg) -> None:
            started.append(True)
            guarded(task, cfg)

        saved = sys.argv
        if argv is not None:
            sys.argv = [sys.argv[0], *argv]
        try:
            _app()
        except SystemExit as exit_:
            # Hydra exits 1 after printing an error it met while composing the config: that
            # is the user's input, not a bug in a task (a task's bug keeps its exit 1)
            if exit_.code == 1 and not started:
                raise SystemExit(USER_ERROR_EXIT) from None
            raise
        finally:
            sys.argv = saved

    main.__doc__ = task.__doc__
    return main
