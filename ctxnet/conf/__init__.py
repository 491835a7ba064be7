"""The Hydra configuration of ctxnet, shipped inside the package.

Entry points compose from ``pkg://ctxnet.conf``, so they work from any directory after a
plain (non-editable) ``pip install``; the repository's top-level ``conf`` is a link here.
Groups mirror the code: ``data/``, ``features/``, ``structure/``, ``classifier/``,
``model/``, ``encoder/``, ``trainer/``, ``pretrain/``, ``protocol/``, ``online/`` and
``hydra/launcher/``.
"""

from pathlib import Path

#: The folder of the configuration files (for ``hydra.initialize_config_dir``).
CONF_DIR = Path(__file__).resolve().parent
