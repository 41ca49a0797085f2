"""The SymPy C backend: :func:`generate` writes ``NAME.h``, ``NAME.c`` and a
``Makefile`` for a :class:`~symbolic.derive.Derivation` (see ``backend.py``;
printer options in ``config.py``, the C99 printer in ``printer.py``, the CSE
bodies in ``body.py``, templates in ``templates/``)."""

from .backend import generate
from .config import SympyConfig

__all__ = ["generate", "SympyConfig"]
