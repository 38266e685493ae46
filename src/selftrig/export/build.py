"""Compile and load an exported controller (tests, benchmarks, the Python side of main.c).

Nothing here is needed to use the generated C; it finds a C compiler, builds the shared
library with the flags of the tests, loads it through :mod:`ctypes` and wraps it as a
:class:`~selftrig.control.Controller` (so that :func:`selftrig.simulation.simulate` can run
the closed loop on the C decision).
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig.control.base import Certificate, Decision
from selftrig.errors import InfeasibleProblemError, InvalidInputError, SelfTrigError

__all__ = ["CFLAGS", "CController", "CLibrary", "CompileError", "compile_shared",
           "find_c_compiler", "run_main"]

#: flags of the tests: strict C99, every warning an error
CFLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-O2")


class CompileError(SelfTrigError, RuntimeError):
    """The C compiler failed on generated code (``.output`` holds its messages)."""

    def __init__(self, message: str, output: str = "") -> None:
        super().__init__(message)
        self.output = output


def find_c_compiler() -> str | None:
    """``$CC`` if set and found, else the first of cc, gcc, clang on PATH, else None."""
    cands = [os.environ.get("CC", ""), "cc", "gcc", "clang"]
    for c in cands:
        if c:
            path = shutil.which(c)
            if path:
                return path
    return None


def _run(cmd: list[str], what: str) -> None:
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise CompileError(f"{what} failed ({' '.join(cmd)}): {res.stderr.strip()[:2000]}",
                           res.stdout + res.stderr)


def compile_shared(directory: str | Path, prefix: str = "selftrig", *,
                   cc: str | None = None, extra: tuple[str, ...] = ()) -> Path:
    """Build ``lib<prefix>.so`` from ``<prefix>.c`` and ``<prefix>_data.c`` in ``directory``.

    Flags: :data:`CFLAGS` + ``-fPIC -shared``. Raises :class:`CompileError` (compiler
    messages in ``.output``) or InvalidInputError when no compiler is found.
    """
    d = Path(directory)
    cc = cc or find_c_compiler()
    if cc is None:
        raise InvalidInputError("no C compiler found (set $CC or install cc/gcc/clang)")
    lib = d / f"lib{prefix}.so"
    _run([cc, *CFLAGS, "-fPIC", "-shared", *extra, str(d / f"{prefix}.c"),
          str(d / f"{prefix}_data.c"), "-o", str(lib)], "compiling the shared library")
    return lib


def run_main(directory: str | Path, prefix: str = "selftrig", *,
             cc: str | None = None) -> subprocess.CompletedProcess[str]:
    """Build ``main.c`` with the library sources and run it; returns the finished process."""
    d = Path(directory)
    cc = cc or find_c_compiler()
    if cc is None:
        raise InvalidInputError("no C compiler found (set $CC or install cc/gcc/clang)")
    exe = d / "main_example"
    _run([cc, *CFLAGS, str(d / "main.c"), str(d / f"{prefix}.c"),
          str(d / f"{prefix}_data.c"), "-o", str(exe)], "compiling main.c")
    return subprocess.run([str(exe)], capture_output=True, text=True, check=False)


class _Cert(ctypes.Structure):
    _fields_ = [("binding_step", ctypes.c_int), ("binding_row", ctypes.c_int),
                ("binding_kind", ctypes.c_int), ("slack", ctypes.c_double),
                ("limiting_step", ctypes.c_int), ("boundary", ctypes.c_int)]


class CLibrary:
    """A compiled export loaded through ctypes.

    Parameters
    ----------
    lib : str or Path
        The shared library of :func:`compile_shared`.
    prefix : str
    nx, nu : int
        Dimensions of the export (checked against nothing in the library: pass the
        :class:`~selftrig.export.ExportResult`'s).
    """

    def __init__(self, lib: str | Path, prefix: str, nx: int, nu: int) -> None:
        self.path = Path(lib)
        self.dll = ctypes.CDLL(str(self.path))
        self.nx, self.nu = nx, nu
        dp = ctypes.POINTER(ctypes.c_double)
        ip = ctypes.POINTER(ctypes.c_int)
        self._cert_fn = getattr(self.dll, f"{prefix}_decide_cert")
        self._cert_fn.argtypes = [ctypes.c_int, dp, dp, ip, ctypes.POINTER(_Cert)]
        self._cert_fn.restype = ctypes.c_int
        self._dec_fn = getattr(self.dll, f"{prefix}_decide")
        self._dec_fn.argtypes = [ctypes.c_int, dp, dp, ip]
        self._dec_fn.restype = ctypes.c_int
        self._batch_fn = getattr(self.dll, f"{prefix}_hold_batch")
        self._batch_fn.argtypes = [ctypes.c_int, ctypes.c_int, dp, ip]
        self._batch_fn.restype = ctypes.c_int
        self._x = (ctypes.c_double * nx)()
        self._u = (ctypes.c_double * nu)()
        self._h = ctypes.c_int(0)
        self._c = _Cert()

    def decide(self, k: int, x: ArrayLike) -> tuple[int, int, NDArray[np.float64], _Cert]:
        """``(status, hold, u, cert)`` of ``PREFIX_decide_cert`` (u, hold meaningless
        unless status is 0)."""
        xv = np.asarray(x, dtype=np.float64).ravel()
        for i in range(self.nx):
            self._x[i] = float(xv[i])
        for i in range(self.nu):
            self._u[i] = 0.0
        self._h.value = 0
        st = self._cert_fn(int(k), self._x, self._u, ctypes.byref(self._h),
                           ctypes.byref(self._c))
        c = _Cert()
        ctypes.pointer(c)[0] = self._c
        return int(st), int(self._h.value), np.array(self._u[:], dtype=np.float64), c

    def hold_batch(self, k: int, xs: ArrayLike) -> tuple[int, NDArray[np.int32]]:
        """``PREFIX_hold_batch`` on the rows of ``xs`` (shape (n, nx)): (return, holds)."""
        X = np.ascontiguousarray(np.asarray(xs, dtype=np.float64).reshape(-1, self.nx))
        holds = np.zeros(X.shape[0], dtype=np.int32)
        ret = self._batch_fn(int(k), int(X.shape[0]),
                             X.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
                             holds.ctypes.data_as(ctypes.POINTER(ctypes.c_int)))
        return int(ret), holds


class CController:
    """The :class:`~selftrig.control.Controller` protocol around a :class:`CLibrary`.

    ``decide`` raises what the Python controller raises for the same status
    (InvalidInputError for a bad k or a non-finite x, InfeasibleProblemError outside
    X*_k or without an input).
    """

    def __init__(self, lib: CLibrary, N: int, name: str = "self-triggered[C]") -> None:
        self.lib, self.N, self.name = lib, N, name

    def decide(self, k: int, x: NDArray[np.float64]) -> Decision:
        """Decide through the C library."""
        t0 = time.perf_counter()
        st, hold, u, c = self.lib.decide(k, x)
        dt = time.perf_counter() - t0
        if st in (2, 3):
            raise InvalidInputError(f"C decision refused k={k}, x={np.asarray(x).tolist()} "
                                    f"(status {st})")
        if st != 0:
            raise InfeasibleProblemError(f"C decision: no decision at k={k} (status {st})",
                                         step=int(k), margin=float("nan"))
        cert = Certificate(binding_step=c.binding_step, binding_row=c.binding_row,
                           binding_kind="input" if c.binding_kind == 1 else "state",
                           margin=c.slack,
                           limiting_step=None if c.limiting_step < 0 else c.limiting_step)
        info: dict[str, Any] = {"boundary": True} if c.boundary else {}
        return Decision(u=u, inputs=np.tile(u, (hold, 1)), hold=hold, next_sample=k + hold,
                        certificate=cert, solve_time=dt, info=info)
