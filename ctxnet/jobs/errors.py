"""How the entry points report a user's mistake: one clear line, no traceback.

The project's own errors (:class:`ctxnet.data.DataError`,
:class:`ctxnet.boxes.StructureError`, a setting refused with a ``ValueError`` that names
the key, file, subject or box) are printed as ``error: <message>`` on stderr, with a hint
how to see the traceback, and the command exits with status 2. With ``HYDRA_FULL_ERROR=1``
in the environment (Hydra's own switch) the exception propagates with its full traceback.
Anything else (a bug) keeps its traceback.
"""

from __future__ import annotations

import functools
import os
import sys

EXIT_USER_ERROR = 2
USER_ERRORS = (ValueError,)  # DataError, StructureError, ControllerFileError derive from it


def report_user_errors(task):
    """Decorate a Hydra task function (below ``@hydra.main``) as the module doc says."""
    @functools.wraps(task)
    def wrapper(*args, **kwargs):
        try:
            return task(*args, **kwargs)
        except USER_ERRORS as exc:
            if os.environ.get("HYDRA_FULL_ERROR") == "1":
                raise
            print(f"error: {exc}", file=sys.stderr)
            print("(set HYDRA_FULL_ERROR=1 for the traceback)", file=sys.stderr)
            raise SystemExit(EXIT_USER_ERROR) from None
    return wrapper
