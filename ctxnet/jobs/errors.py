"""How the entry points report a user's mistake: one clear line, no traceback.

The project's own errors (:class:`ctxnet.data.DataError`,
:class:`ctxnet.boxes.StructureError`, a setting refused with a ``ValueError`` that names
the key, file, subject or box; a ``PermissionError`` such as a read-only ``out_dir``) are
printed as ``error: <message>`` on stderr, with a hint
how to see the traceback, and the command exits with status 2. With ``HYDRA_FULL_ERROR=1``
in the environment (Hydra's own switch) the exception propagates with its full traceback.
Anything else (a bug) keeps its traceback. Warnings (a tiny test part, a subject lacking
a class...) are printed as one line each, ``warning: <message>``, without the source line
Python would show.
"""

from __future__ import annotations

import functools
import os
import sys
import warnings
from pathlib import Path

EXIT_USER_ERROR = 2
# DataError, StructureError and ControllerFileError derive from ValueError; a PermissionError
# (a read-only out_dir) names its file.
USER_ERRORS = (ValueError, PermissionError)


def report_user_errors(task):
    """Decorate a Hydra task function (below ``@hydra.main``) as the module doc says."""
    @functools.wraps(task)
    def wrapper(*args, **kwargs):
        shown = warnings.formatwarning
        warnings.formatwarning = one_line_warning
        try:
            return task(*args, **kwargs)
        except USER_ERRORS as exc:
            if os.environ.get("HYDRA_FULL_ERROR") == "1":
                raise
            print(f"error: {exc}", file=sys.stderr)
            print("(set HYDRA_FULL_ERROR=1 for the traceback)", file=sys.stderr)
            raise SystemExit(EXIT_USER_ERROR) from None
        finally:
            warnings.formatwarning = shown
    return wrapper


def one_line_warning(message, category, filename, lineno, line=None) -> str:
    """``warning: <message>`` (``warnings.formatwarning`` for the entry points)."""
    kind = "" if category is UserWarning else f" ({category.__name__})"
    return f"warning{kind}: {message}\n"


# Launcher plugins the shipped configs name, and the extra that installs each.
LAUNCHER_EXTRAS = {"submitit_slurm": ("hydra_plugins.hydra_submitit_launcher", "slurm"),
                   "submitit_local": ("hydra_plugins.hydra_submitit_launcher", "slurm")}


def check_launcher(argv) -> None:
    """Exit with one line when ``hydra/launcher=<name>`` needs a plugin that is missing.

    Hydra itself would fail deep inside with "Unknown plugin class"; call this before
    ``@hydra.main`` runs (the entry points do).
    """
    import importlib.util

    for arg in argv:
        key, _, value = arg.partition("=")
        if key.lstrip("+~") == "hydra/launcher" and value in LAUNCHER_EXTRAS:
            module, extra = LAUNCHER_EXTRAS[value]
            try:
                found = importlib.util.find_spec(module) is not None
            except ModuleNotFoundError:
                found = False
            if not found:
                print(f"error: hydra/launcher={value} needs its Hydra plugin: "
                      f"pip install 'ctxnet[{extra}]'", file=sys.stderr)
                raise SystemExit(EXIT_USER_ERROR)


def check_out_dir(argv) -> None:
    """Exit with one line when ``out_dir=...`` on the command line cannot be written.

    Hydra creates the folder (and ``.hydra/`` in it) before any of our code runs and
    would fail with a traceback; only an explicit ``out_dir`` can be checked this early
    (the default one lies under the working directory).
    """
    for arg in argv:
        key, _, value = arg.partition("=")
        if key.lstrip("+~") != "out_dir" or not value or "${" in value:
            continue
        path = Path(value).expanduser().absolute()
        existing = next(p for p in (path, *path.parents) if p.exists())
        if not existing.is_dir():
            problem = f"{existing} is a file, not a folder"
        elif not os.access(existing, os.W_OK | os.X_OK):
            problem = f"{existing} is not writable"
        else:
            continue
        print(f"error: out_dir={value}: {problem}; choose another out_dir", file=sys.stderr)
        raise SystemExit(EXIT_USER_ERROR)


def entry_point(hydra_main):
    """``hydra_main`` (a ``@hydra.main`` function) after the command-line checks that Hydra
    itself would fail on before the task starts: a missing launcher plugin
    (:func:`check_launcher`) and an ``out_dir`` that cannot be written (:func:`check_out_dir`).
    """
    @functools.wraps(hydra_main)
    def run():
        check_launcher(sys.argv[1:])
        check_out_dir(sys.argv[1:])
        try:
            return hydra_main()
        except BrokenPipeError:  # `--help | head`: the reader left, say nothing more
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            raise SystemExit(1) from None
    return run
