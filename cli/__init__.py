"""The console commands (``[project.scripts]`` in pyproject.toml), the roof of the package.

One module per command, each importing at its top what it runs (so ``brsbench-simulate`` loads
neither torch nor scikit-learn), and one error path for all of them:

- a user error (``brsbench.errors.USER_ERRORS``: bad input, a failed simulation, a damaged
  dataset) prints ``error: <message>`` on one line and exits 2; so does a config Hydra cannot
  compose (a misspelt key, a value of the wrong type): what Hydra writes while composing is
  held and said again as one line with the fix (a sweep, ``-m``, keeps Hydra's own lines,
  its launcher writing on the stream itself);
- Ctrl-C prints one line and exits 130, a closed output pipe exits 141 quietly;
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


#: Exit status of a command interrupted by the user (128 + SIGINT), and of one whose output
#: pipe was closed (128 + SIGPIPE), as a shell reports them.
INTERRUPTED_EXIT = 130
BROKEN_PIPE_EXIT = 141


def guarded(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """Run ``fn``; a user error becomes one line and exit status 2; Ctrl-C one line and 130
    (every file is written whole or not at all, so a rerun finishes the work); a closed output
    pipe (``| head``) a quiet exit 141."""
    try:
        return fn(*args, **kwargs)
    except USER_ERRORS as err:
        report(err)
        raise SystemExit(USER_ERROR_EXIT) from None
    except KeyboardInterrupt:
        print("interrupted: every file is written whole or not at all; rerun the same command "
              "to finish", file=sys.stderr)
        raise SystemExit(INTERRUPTED_EXIT) from None
    except BrokenPipeError:
        import os

        try:  # nothing more can be written: let the interpreter's final flush go nowhere
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        raise SystemExit(BROKEN_PIPE_EXIT) from None


#: the held stream of the command being composed, if any (module state, not a closure's: a
#: launcher pickles the task, and a stream cannot be pickled)
_HELD: list = []


def _release_held() -> None:
    for h in _HELD:
        h.release()


class _Held:
    """A stand-in for stderr while Hydra composes the config: what is written is held until
    the task starts (then passed on, and everything after it goes straight through), so that
    a composition error can be said in one line instead of Hydra's several."""

    def __init__(self, target):
        self.target, self.parts, self.passing = target, [], False

    def write(self, text: str) -> int:
        if self.passing:
            return self.target.write(text)
        self.parts.append(text)
        return len(text)

    def flush(self) -> None:
        if self.passing:
            self.target.flush()

    def text(self) -> str:
        return "".join(self.parts)

    def release(self) -> None:
        if not self.passing:
            self.passing = True
            if self.parts:
                self.target.write(self.text())
                self.parts = []

    def __getattr__(self, name: str):  # fileno, isatty, encoding...: the real stream's
        return getattr(self.target, name)


def composition_error(text: str) -> str:
    """Hydra's message about a config it could not compose, as the project's one line: its
    statement lines kept, its detail lines and its hints dropped (the '+key' one would add a
    misspelt key rather than fix it), and the fix said."""
    keep, block = [], None
    for ln in text.splitlines():
        if not ln.strip():
            continue
        if ln[0].isspace():  # a detail line: an option of the list above it, or noise
            if block is not None:
                block.append(ln.strip())
            continue
        if ln.startswith(("To append to your config", "Set the environment variable",
                          "Traceback", "Config search path")):
            block = None
            continue
        if ln.rstrip().endswith(":"):  # "Available options in 'dataset':" and its list
            block = []
            keep.append((ln.rstrip().rstrip(":"), block))
        else:
            block = None
            keep.append((ln.strip().rstrip("."), None))
    parts = [f"{head}: {', '.join(items)}" if items else head for head, items in keep
             if items is None or items]
    msg = "; ".join(parts) or "the config could not be composed"
    keys = ("the command's --cfg job prints every key and its value; README \"Configuration "
            "keys\"")
    fix = (f"check the key's spelling ({keys})" if " not in " in msg
           else f"give it a value of the key's type ({keys})" if "could not be converted" in msg
           else "choose one of the options named" if "Could not find" in msg
           else f"check the command line ({keys})")
    return f"error: {msg}; {fix}"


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
        def _app(cfg) -> None:  # (a launcher pickles it: it holds nothing of the stream)
            started.append(True)
            _release_held()  # what Hydra said while composing (its warnings) goes out now
            guarded(task, cfg)

        saved = sys.argv
        if argv is not None:
            sys.argv = [sys.argv[0], *argv]
        real_err = sys.stderr
        # a single run's composition is held, to say its error in one line; a sweep's
        # launcher (joblib, submitit) writes on the stream itself, and keeps Hydra's lines
        multirun = any(a in ("-m", "--multirun") for a in sys.argv[1:])
        held = None if multirun else _Held(real_err)
        if held is not None:
            _HELD[:] = [held]
            sys.stderr = held
        try:
            _app()
        except SystemExit as exit_:
            # Hydra exits 1 after printing an error it met while composing the config: that
            # is the user's input, not a bug in a task (a task's bug keeps its exit 1)
            if exit_.code == 1 and not started:
                if held is not None:
                    sys.stderr = real_err
                    said, held.parts = held.text(), []  # Hydra's lines, said again as one
                    print(composition_error(said), file=real_err)
                raise SystemExit(USER_ERROR_EXIT) from None
            raise
        finally:
            sys.stderr = real_err
            _release_held()
            _HELD[:] = []
            sys.argv = saved

    main.__doc__ = task.__doc__
    return main
