"""CasADi functions compiled to machine code once per machine, with the SX virtual machine as the fallback.

The check-point kernels run 201 times per derivative evaluation, three evaluations per IPOPT iteration: CasADi's
virtual machine spends 2-3× the time of the same instructions compiled. A kernel's C code comes from CasADi's
code generator; it is compiled with the system's C compiler (``$CC``, else ``cc``) into a shared library named
by the SHA-256 of the code, the compiler flags and the CasADi version, in ``$DUAL_GRASP_KERNEL_CACHE`` (default
``$XDG_CACHE_HOME/dual_grasp/kernels``, else ``~/.cache/dual_grasp/kernels``). The first plan of a scene on a
machine compiles (~0.3 s); every later one, in any process, loads the library. ``DUAL_GRASP_COMPILE=0``, a
missing compiler or a failed compilation keep the function as it is, with one warning per reason.

``-O1`` without ``-ffast-math``: the compiled code performs the virtual machine's operations in its order, so
both give the same numbers to the last bit (the x86-64 baseline has no fused multiply-add to contract).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

import casadi as ca

FLAGS = ("-O1", "-fPIC", "-shared")
_WARNED: set[str] = set()


def cache_dir() -> Path:
    """Where compiled kernels are kept (see the module docstring)."""
    env = os.environ.get("DUAL_GRASP_KERNEL_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "dual_grasp" / "kernels"


def _warn_once(reason: str) -> None:
    if reason not in _WARNED:
        _WARNED.add(reason)
        warnings.warn(f"planner kernels run in CasADi's virtual machine (slower): {reason}", RuntimeWarning,
                      stacklevel=3)  # fmt: skip


def enabled() -> bool:
    """Whether kernels are to be compiled (``DUAL_GRASP_COMPILE`` is not "0")."""
    return os.environ.get("DUAL_GRASP_COMPILE", "1") != "0"


def compiled(f: ca.Function) -> ca.Function:
    """``f`` compiled (a CasADi external of the same name and signature), or ``f`` itself where it cannot be.

    The external has no derivatives: compile only what nothing differentiates.
    """
    if not enabled():
        return f
    compiler = shutil.which(os.environ.get("CC", "cc"))
    if compiler is None:
        _warn_once("no C compiler found (set CC, or install gcc)")
        return f
    gen = ca.CodeGenerator(f"{f.name()}.c", {"with_header": False})
    gen.add(f)
    code = gen.dump()
    key = hashlib.sha256("\n".join([code, compiler, *FLAGS, ca.__version__]).encode()).hexdigest()[:24]
    lib = cache_dir() / f"{f.name()}_{key}.so"
    if not lib.exists():
        try:
            lib.parent.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
                src, out = Path(tmp) / f"{f.name()}.c", Path(tmp) / lib.name
                src.write_text(code)
                subprocess.run([compiler, *FLAGS, str(src), "-o", str(out)], check=True, capture_output=True,
                               timeout=120)  # fmt: skip
                os.replace(out, lib)  # atomic: a process compiling the same kernel at once finds a whole library
        except (OSError, subprocess.SubprocessError) as exc:
            stderr = exc.stderr if isinstance(exc, subprocess.CalledProcessError) and exc.stderr else b""
            lines = stderr.decode(errors="replace").strip().splitlines()
            _warn_once(f"compiling {f.name()} failed ({lines[0] if lines else exc})")
            return f
    return ca.external(f.name(), str(lib))
