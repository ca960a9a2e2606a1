"""A CasADi function of one input column and one output column, evaluated over many columns by C
code that CasADi generates and the machine's C compiler builds once (cached by the source's
hash), or by CasADi's own virtual machine where no compiler is found.

    fn = ColumnFunction(casadi_function)    # (n_in, 1) -> (n_out, 1), dense
    out = fn(inp)                           # inp (n_in, N) -> out (n_out, N), float64
    fn.backend                              # "c" (compiled) or "casadi" (the VM fallback)

The compiled code is the same expression graph (CasADi's code generator), so both backends give
the same numbers to rounding (tests/core/test_compiled.py). The shared library lives in
``$REENTRY_GMS_CACHE`` (default ``$XDG_CACHE_HOME/reentry_gms`` or ``~/.cache/reentry_gms``),
named by the SHA-256 of the generated source and the compiler's version, written atomically (a
second process finds it or builds its own copy). ``REENTRY_GMS_NO_COMPILE=1`` forces the VM.
A fresh machine without ``cc``/``gcc`` (or where building fails) uses the VM, ~30-60x slower
per column (bench/bench_stability.py measures both).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

#: flags of the build: the expression graph is straight-line code, -O1 builds in about a third
#: of -O2's time and runs as fast (measured)
CFLAGS = ("-O1", "-fPIC", "-shared")
_LOADED: dict[str, ctypes.CDLL] = {}


def cache_dir() -> Path:
    """Where the compiled functions are kept (module docstring)."""
    env = os.environ.get("REENTRY_GMS_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "reentry_gms"


def compiler() -> str | None:
    """The C compiler to use (``$CC``, else cc or gcc on PATH), None when there is none or
    ``REENTRY_GMS_NO_COMPILE`` is set."""
    if os.environ.get("REENTRY_GMS_NO_COMPILE"):
        return None
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name and shutil.which(name):
            return name
    return None


def _driver(name: str, n_in: int, n_out: int, sz_arg: int, sz_res: int, sz_iw: int, sz_w: int):
    """C loop over the columns: column k of the input at in + k n_in, of the output at
    out + k n_out (numpy (N, n_in) / (N, n_out) C-order arrays)."""
    return f"""
int {name}_columns(long long n, const casadi_real* in, casadi_real* out) {{
  const casadi_real* arg[{max(sz_arg, 1)}];
  casadi_real* res[{max(sz_res, 1)}];
  casadi_int iw[{max(sz_iw, 1)}];
  casadi_real w[{max(sz_w, 1)}];
  long long k;
  for (k = 0; k < n; ++k) {{
    arg[0] = in + k * {n_in};
    res[0] = out + k * {n_out};
    if ({name}(arg, res, iw, w, 0)) return 1;
  }}
  return 0;
}}
"""


def _build(fn: ca.Function, cc: str) -> ctypes.CDLL | None:
    name = fn.name()
    gen = ca.CodeGenerator(f"{name}.c", {"with_header": False, "casadi_real": "double"})
    gen.add(fn)
    src = gen.dump() + _driver(
        name, fn.nnz_in(0), fn.nnz_out(0), fn.sz_arg(), fn.sz_res(), fn.sz_iw(), fn.sz_w()
    )
    try:
        version = subprocess.run(
            [cc, "--version"], capture_output=True, text=True, timeout=30
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    digest = hashlib.sha256((src + version + " ".join(CFLAGS)).encode()).hexdigest()[:20]
    lib = cache_dir() / f"{name}_{digest}.so"
    if str(lib) in _LOADED:
        return _LOADED[str(lib)]
    if not lib.exists():
        try:
            lib.parent.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
                c_file = Path(tmp) / f"{name}.c"
                c_file.write_text(src)
                so = Path(tmp) / lib.name
                done = subprocess.run(
                    [cc, *CFLAGS, str(c_file), "-o", str(so), "-lm"],
                    capture_output=True,
                    timeout=300,
                )
                if done.returncode != 0:
                    return None
                os.replace(so, lib)
        except (OSError, subprocess.SubprocessError):
            return None
    try:
        dll = ctypes.CDLL(str(lib))
    except OSError:
        return None
    _LOADED[str(lib)] = dll
    return dll


class ColumnFunction:
    """fn (one dense column in, one dense column out) over many columns (module docstring)."""

    def __init__(self, fn: ca.Function, compile: bool = True):
        if fn.n_in() != 1 or fn.n_out() != 1:
            raise ValueError("ColumnFunction: one input and one output")
        self.fn = fn
        self.n_in, self.n_out = fn.nnz_in(0), fn.nnz_out(0)
        self._maps: dict[int, ca.Function] = {}
        cc = compiler() if compile else None
        dll = _build(fn, cc) if cc else None
        self._c = None
        if dll is not None:
            c = getattr(dll, f"{fn.name()}_columns")
            c.argtypes = (ctypes.c_longlong, ctypes.c_void_p, ctypes.c_void_p)
            c.restype = ctypes.c_int
            self._c = c
        self.backend = "c" if self._c is not None else "casadi"

    def __call__(self, inp: np.ndarray) -> np.ndarray:
        """(n_in, N) -> (n_out, N)."""
        inp = np.asarray(inp, dtype=float)
        n = inp.shape[1]
        if self._c is not None:
            cols = np.ascontiguousarray(inp.T)
            out = np.empty((n, self.n_out))
            if self._c(n, cols.ctypes.data, out.ctypes.data):
                raise FloatingPointError(f"{self.fn.name()}: evaluation failed")
            return out.T
        f = self.fn if n == 1 else self._maps.get(n)
        if f is None:
            f = self._maps[n] = self.fn.map(n)
        return f.call([inp])[0].full()
