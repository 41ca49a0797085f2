"""The closed-loop simulator in C (sim.c), its build (build.py) and loader (run.py)."""

from .build import DEFAULT_CFLAGS, STRICT_CFLAGS, HarnessBuildError, build_harness
from .loader import Harness, load_harness, simulate

__all__ = ["DEFAULT_CFLAGS", "STRICT_CFLAGS", "Harness", "HarnessBuildError", "build_harness",
           "load_harness", "simulate"]
