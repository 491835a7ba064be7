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
