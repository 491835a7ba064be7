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
EXIT_INTERRUPTED = 130  # as a shell reports a command ended by Ctrl-C
# DataError, StructureError and ControllerFileError derive from ValueError; a PermissionError
# (a read-only out_dir) names its file. (Hydra reports its own composition errors of the
# command line before a @hydra.main task runs; these are the ones of compose() inside it.)
HYDRA_ERRORS = (ConfigCompositionException, OverrideParseException)
# FileExistsError / NotADirectoryError: an out_dir (or a folder in it) that is a file.
USER_ERRORS = (ValueError, PermissionError, FileExistsError, NotADirectoryError, *HYDRA_ERRORS)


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


def check_launcher(overrides) -> None:
    """Exit with one line when ``hydra/launcher=<name>`` needs a plugin that is missing.

    Hydra itself would fail deep inside with "Unknown plugin class"; call this before
    ``@hydra.main`` runs (the entry points do) with the :func:`parsed_overrides`.
    """
    import importlib.util

    for override in overrides:
        if override.key_or_group != "hydra/launcher":
            continue
        for value in override_values(override):
            if value not in LAUNCHER_EXTRAS:
                continue
            module, extra = LAUNCHER_EXTRAS[value]
            try:
                found = importlib.util.find_spec(module) is not None
            except ModuleNotFoundError:
                found = False
            if not found:
                user_error(f"hydra/launcher={value} needs its Hydra plugin: "
                           f"pip install 'ctxnet[{extra}]'")


def user_error(message: str):
    """Print ``error: message`` and exit with :data:`EXIT_USER_ERROR`."""
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(EXIT_USER_ERROR)


#: Hydra's command-line flags that take the next argument as their value.
VALUE_FLAGS = frozenset({"-cd", "--config-dir", "-cp", "--config-path", "-cn", "--config-name",
                         "-c", "--cfg", "-p", "--package", "-i", "--info",
                         "--experimental-rerun"})
#: Where a command adds config folders of its own: its group options are not all ctxnet's.
SEARCH_PATH_FLAGS = frozenset({"-cd", "--config-dir", "-cp", "--config-path"})


def parsed_overrides(argv) -> list:
    """Hydra's parse of the command-line overrides, or one line naming the one it cannot
    read (an unquoted value with a non-ASCII letter or a character of its grammar)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parser = OverridesParser.create()
    parsed = []
    after_flag = False
    for arg in argv:
        if after_flag:  # the value of -cd, --cfg, ... (a path may hold an "=")
            after_flag = False
            continue
        if arg.startswith("-"):  # Hydra's own flags (-m, --help, ...)
            after_flag = arg in VALUE_FLAGS
            continue
        if "=" not in arg and not arg.startswith("~"):
            continue
        try:
            parsed += parser.parse_overrides([arg])
        except OverrideParseException as exc:
            reason = str(exc).strip().splitlines()[0]
            key = arg.partition("=")[0]
            user_error(f"override {arg!r} cannot be read ({reason}); quote the value: "
                       f"\"{key}='...'\"")
    return parsed


def override_values(override) -> list:
    """The value(s) of one parsed override: every value of a sweep (``a,b``)."""
    if override.is_delete():
        return []
    if override.is_sweep_override():
        try:
            return list(override.sweep_string_iterator())
        except Exception:  # a range or interval sweep: no names to check
            return []
    return [override.value()]


def adds_config_folders(overrides, argv) -> bool:
    """Whether the command adds config folders of its own (``--config-dir``, ``-cp``, a
    ``hydra.searchpath`` override), whose options and keys ctxnet's checks cannot know."""
    return any(arg.split("=", 1)[0] in SEARCH_PATH_FLAGS for arg in argv) or any(
        o.key_or_group.lstrip("+") == "hydra.searchpath" for o in overrides)


def check_groups(overrides, conf_dir, argv=()) -> None:
    """One line, with the choices, for a config group option that does not exist
    (``data=nope``, ``model@networks.ctxnet=nope``); Hydra prints some 30 lines.

    Skipped where ``argv`` adds config folders (``--config-dir``, ``-cp``, a
    ``hydra.searchpath`` override): their options are the user's, and Hydra names them.
    """
    if adds_config_folders(overrides, argv):
        return
    for override in overrides:
        group = override.key_or_group
        folder = Path(conf_dir) / group
        if group.startswith("hydra") or not folder.is_dir():
            continue
        choices = sorted(p.stem for p in folder.glob("*.yaml"))
        key = group + (f"@{override.package}" if override.package else "")
        for value in override_values(override):
            if isinstance(value, str) and value not in choices:
                user_error(f"{key}={value}: no such option in conf/{group}/; choose from "
                           f"{', '.join(choices)}")


def check_out_dir(argv, overrides=None) -> None:
    """Exit with one line when ``out_dir=...`` on the command line cannot be written.

    Hydra creates the folder (and ``.hydra/`` in it) before any of our code runs and
    would fail with a traceback; only an explicit ``out_dir`` can be checked this early
    (the default one lies under the working directory). Every value of a sweep is checked,
    quoted ones as Hydra reads them.
    """
    for override in parsed_overrides(argv) if overrides is None else overrides:
        if override.key_or_group != "out_dir":
            continue
        for value in override_values(override):
            if not isinstance(value, str) or not value or "${" in value:
                continue
            path = Path(value).expanduser().absolute()
            existing = next(p for p in (path, *path.parents) if p.exists())
            if not existing.is_dir():
                problem = f"{existing} is a file, not a folder"
            elif not os.access(existing, os.W_OK | os.X_OK):
                problem = f"{existing} is not writable"
            else:
                continue
            user_error(f"out_dir={value}: {problem}; choose another out_dir")


#: Flags under which there is no single config of ctxnet's to check: another config's name,
#: help (nothing is run) and a multirun (each job composes its own values).
NOT_ONE_CONFIG_FLAGS = frozenset({"-cn", "--config-name", "-h", "--help", "--hydra-help",
                                  "-m", "--multirun"})


def check_composes(overrides, conf_dir, config_name: str, argv=()) -> None:
    """One line (:func:`error_message`) where the overrides do not compose with
    ``config_name``: a value of the wrong type (``protocol.n_folds=ten``) or a key that does
    not exist (``nonexistent_key=1``), which Hydra would report in five lines with status 1.

    Composed here with Hydra's compose API, without the ``hydra.*`` overrides (Hydra's own
    settings, checked by Hydra). Skipped for sweeps and multiruns (each job composes its
    own values), ``--help``, inside a running Hydra app, and where the command chooses
    another config or adds config folders (:func:`adds_config_folders`).
    """
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    if (any(arg.split("=", 1)[0] in NOT_ONE_CONFIG_FLAGS for arg in argv)
            or any(o.is_sweep_override() for o in overrides)
            or adds_config_folders(overrides, argv) or GlobalHydra.instance().is_initialized()):
        return
    ours = [o.input_line for o in overrides
            if not o.key_or_group.lstrip("+~").startswith("hydra")]
    try:
        with initialize_config_dir(config_dir=str(conf_dir), version_base="1.3"):
            compose(config_name, overrides=ours)
    except HYDRA_ERRORS as exc:
        message = " ".join(error_message(exc).split("\n"))
        culprit = next((o for o in overrides if o.input_line in message
                        or f"'{o.key_or_group}'" in message), None)
        if (config_name == "evaluate" and culprit is not None
                and culprit.key_or_group.startswith("model.")):
            rest = culprit.input_line.split(".", 1)[1]
            message = (f"{culprit.input_line}: evaluate.py has no model key; a network's "
                       f"settings are networks.<name>.<key>, e.g. networks.ctxnet.{rest}")
        user_error(message)


def entry_point(hydra_main, config_name: str):
    """``hydra_main`` (a ``@hydra.main`` function) after the command-line checks that Hydra
    itself would fail on before the task starts, each in one line: an override it cannot
    parse (:func:`parsed_overrides`), a missing launcher plugin (:func:`check_launcher`),
    a config group option that does not exist (:func:`check_groups`), an ``out_dir``
    that cannot be written (:func:`check_out_dir`) and overrides that do not compose with
    ``config_name`` (the ``@hydra.main`` one; :func:`check_composes`). Ctrl-C ends it with
    one line too.
    """
    from importlib.resources import files

    @functools.wraps(hydra_main)
    def run():
        argv = sys.argv[1:]
        overrides = parsed_overrides(argv)
        check_launcher(overrides)
        conf = Path(str(files("ctxnet.conf")))
        check_groups(overrides, conf, argv)
        check_out_dir(argv, overrides)
        check_composes(overrides, conf, config_name, argv)
        try:
            return hydra_main()
        except BrokenPipeError:  # `--help | head`: the reader left, say nothing more
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            raise SystemExit(1) from None
        except KeyboardInterrupt:
            if os.environ.get("HYDRA_FULL_ERROR") == "1":
                raise
            print("interrupted: every file already written is whole (each is written at "
                  "once); evaluate.py run again resumes from its finished cells",
                  file=sys.stderr)
            raise SystemExit(EXIT_INTERRUPTED) from None
    return run
