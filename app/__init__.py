"""HPT4M application: the CLI verbs and the viser workbench (imports hpt4m, never the reverse)."""

import os as _os

_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy loads: see hpt4m/__init__.py
