"""How the entry points report a user's mistake: one clear line, no traceback.

The project's own errors (:class:`ctxnet.data.DataError`,
:class:`ctxnet.boxes.StructureError`, a setting refused with a ``ValueError`` that names
the key, file, subject or box; a ``PermissionError`` such as a read-only ``out_dir``) and
Hydra's composition errors raised inside a task (an override of a key that does not exist,
or that does not parse, given to a script composing with Hydra's compose API) are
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

from hydra.errors import (
    ConfigCompositionException,
    InstantiationException,
    OverrideParseException,
)

EXIT_USER_ERROR = 2
# DataError, StructureError and ControllerFileError derive from ValueError; a PermissionError
# (a read-only out_dir) names its file. (Hydra reports its own composition errors of the
# command line before a @hydra.main task runs; these are the ones of compose() inside it.)
HYDRA_ERRORS = (ConfigCompositionException, OverrideParseException)
USER_ERRORS = (ValueError, PermissionError, *HYDRA_ERRORS)


def report_user_errors(task):
    """Decorate a Hydra task function (below ``@hydra.main``) as the module doc says."""
    @functools.wraps(task)
    def wrapper(*args, **kwargs):
        shown = warnings.formatwarning
        warnings.formatwarning = one_line_warning
        try:
            try:
                return task(*args, **kwargs)
            except InstantiationException as exc:
                # hydra.utils.instantiate wraps what a constructor refused (ProtocolConfig,
                # a data source): the cause is the user's error, the wrapper a multi-line
                # "Error in call to target" that would exit with status 1.
                if isinstance(exc.__cause__, USER_ERRORS):
                    raise exc.__cause__ from None
                raise
        except USER_ERRORS as exc:
            if os.environ.get("HYDRA_FULL_ERROR") == "1":
                raise
            print(f"error: {error_message(exc)}", file=sys.stderr)
            print("(set HYDRA_FULL_ERROR=1 for the traceback)", file=sys.stderr)
            raise SystemExit(EXIT_USER_ERROR) from None
        finally:
            warnings.formatwarning = shown
    return wrapper


def error_message(exc: BaseException) -> str:
    """The message of a user error; for Hydra's, with the first line of its cause.

    Hydra says which override failed (``Could not override 'model.lr'``) and its cause
    why (``Key 'lr' is not in struct``); both are needed to mend the command.
    """
    text = str(exc).strip()
    if isinstance(exc, OverrideParseException):  # its message lacks the override itself
        text = f"override {exc.override!r}: {text}"
    cause = exc.__cause__
    if isinstance(exc, HYDRA_ERRORS) and cause is not None and str(cause).strip():
        first, *rest = text.splitlines() or [""]
        text = "\n".join([f"{first} ({str(cause).strip().splitlines()[0]})", *rest])
    return text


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
