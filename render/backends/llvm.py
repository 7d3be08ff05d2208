"""Where Dr.Jit finds LLVM: a system library (libllvm19 from apt), else the one a wheel ships.

Mitsuba's llvm variants need LLVM >= 16 and Dr.Jit loads it once, when it is first imported. The PyPI wheel
`llvm-nanobind` (the `llvm` extra, Python >= 3.12) carries libLLVM 21: when DRJIT_LIBLLVM_PATH is not set
and such a wheel is installed, Dr.Jit is pointed at its library, so a fresh venv renders with llvm_ad_rgb
without a system LLVM. Called before the first `import drjit` / `import mitsuba`.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path


def bundled_llvm() -> Path | None:
    """The libLLVM that an installed llvm-nanobind wheel ships beside its `llvm` package, if any (found, not
    imported: the package itself is for Python >= 3.12)."""
    try:
        spec = importlib.util.find_spec("llvm")
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    libs = Path(next(iter(spec.submodule_search_locations))).parent / "llvm_nanobind.libs"
    found = sorted(libs.glob("libLLVM*.so*")) if libs.is_dir() else []
    return found[-1] if found else None


def use_bundled_llvm() -> None:
    if "DRJIT_LIBLLVM_PATH" in os.environ or "drjit" in sys.modules:
        return  # the user's choice, or too late: Dr.Jit has looked already
    lib = bundled_llvm()
    if lib is not None:
        os.environ["DRJIT_LIBLLVM_PATH"] = str(lib)
