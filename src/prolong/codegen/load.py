"""The exported C controller, built with the system's C compiler and called from Python.

:func:`load` compiles an export (:func:`prolong.codegen.export_c`) into a shared library
and returns a :class:`CController`, whose :meth:`~CController.step` has the signature of
:meth:`GuardedController.step <prolong.control.guard.GuardedController.step>` and returns
the same :class:`~prolong.control.guard.GuardedStep`: every test of the guarded
controller can run on the C code too.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shlex
import shutil
import subprocess
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from prolong.control.constraints import SetpointLimits
from prolong.control.guard import GuardedStep, _check_shapes
from prolong.control.mpc import MPCStep, StepStatus, check_argument, real_number
from prolong.errors import ConfigError, ShapeError

__all__ = ["WARNINGS", "CController", "build_shared", "code_size", "load"]

# the flags the export is held to (tests build with them; -Werror: a warning fails), and no
# fused multiply-adds, which would part the C step from the Python one (the Makefile's STRICT)
WARNINGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-ffp-contract=off")
_STATUSES = tuple(StepStatus)  # pl_status is StepStatus's order


class _Output(ctypes.Structure):
    _fields_ = [
        ("delta_u", ctypes.c_double),
        ("u_command", ctypes.c_double),
        ("status", ctypes.c_int),
        ("clipped", ctypes.c_int),
        ("iterations", ctypes.c_int),
        ("solved", ctypes.c_int),
    ]


def _compiler() -> list[str]:
    """The C compiler to call: ``$CC`` (split as a shell would: ``ccache gcc``), else
    ``cc`` or ``gcc``."""
    given = os.environ.get("CC", "").strip()
    cc = shlex.split(given) if given else [shutil.which("cc") or shutil.which("gcc") or ""]
    if not cc[0] or shutil.which(cc[0]) is None:
        raise ConfigError(
            f"no C compiler found ({'CC=' + given if given else 'cc, gcc'}); install one or "
            "set CC to one"
        )
    return cc


def _compile(cmd: list[str]) -> None:
    """Run a compiler command; a ConfigError with its messages when it fails."""
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        why = done.stderr.strip()[:4000] or f"(no message; exit status {done.returncode})"
        raise ConfigError(f"the exported C code did not compile: {' '.join(cmd[:1])}:\n{why}")


def _cache() -> Path:
    """Where built libraries are kept: a folder of this user's under the system's
    temporary folder (the export's own folder may be read-only)."""
    import tempfile

    uid = os.getuid() if hasattr(os, "getuid") else 0
    d = Path(tempfile.gettempdir()) / f"prolong-codegen-{uid}"
    try:
        d.mkdir(mode=0o700, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot make the build folder {str(d)!r}: {exc.strerror}") from None
    if not d.is_dir():
        raise ConfigError(f"the build folder {str(d)!r} is not a folder")
    return d


def build_shared(directory: str | Path, *, flags: tuple[str, ...] = ("-O2",)) -> Path:
    """Compile the export in ``directory`` into a shared library (warnings are errors:
    :data:`WARNINGS`), kept by the hash of its sources in a build folder of this user's
    (the export's folder is only read); returns its path.

    Raises
    ------
    ConfigError
        If ``directory`` holds no export, no compiler is found, or compilation fails
        (its messages attached).
    """
    d = Path(directory)
    sources = [d / "prolong_mpc.c", d / "prolong_gi.c"]
    if not all(s.is_file() for s in sources) or not (d / "prolong_data.h").is_file():
        raise ConfigError(f"{d} holds no exported controller (run `prolong export` into it)")
    digest = hashlib.sha256()
    for name in ("prolong_mpc.c", "prolong_gi.c", "prolong_mpc.h", "prolong_gi.h",
                 "prolong_dims.h", "prolong_data.h"):  # fmt: skip
        digest.update((d / name).read_bytes())
    # a new name for new code: a process cannot load two libraries from one path
    digest.update(" ".join(flags).encode())
    lib = _cache() / f"libprolong_mpc-{digest.hexdigest()[:16]}.so"
    if lib.is_file():
        return lib
    part = lib.with_suffix(f".{os.getpid()}.part")  # (two processes may build at once)
    _compile([*_compiler(), *WARNINGS, *flags, "-fPIC", "-shared", "-o", str(part),
              *map(str, sources), "-lm"])  # fmt: skip
    os.replace(part, lib)
    return lib


def _ptr(a: np.ndarray | None) -> int | None:
    return None if a is None else a.ctypes.data


class CController:
    """The exported guarded step, in C, behind the Python controller's interface.

    Made by :func:`load`. The C controller keeps its own state (the last adjustment, the
    counters of missing and frozen samples, the prediction, the solver's active set).

    Attributes
    ----------
    horizon, n_x, n_v, n_state_rows : int
        The sizes it was exported with.
    foh : bool
        Whether the adjustment is held first-order (else zero-order).
    exported_limits : ndarray, shape (7,)
        The limits it was exported with (``set_limits`` stays inside them).
    path : Path
        The shared library loaded.

    Examples
    --------
    See :func:`load`.
    """

    def __init__(self, lib: ctypes.CDLL, path: Path) -> None:
        self._lib, self.path = lib, path
        lib.pl_controller_bytes.restype = ctypes.c_int
        lib.pl_set_rho.argtypes = [ctypes.c_void_p, ctypes.c_double]
        lib.pl_set_rho.restype = ctypes.c_int
        lib.pl_set_limits.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        lib.pl_set_limits.restype = ctypes.c_int
        lib.pl_step.argtypes = [ctypes.c_void_p] * 7
        lib.pl_step.restype = None
        lib.pl_exported_limits.restype = ctypes.POINTER(ctypes.c_double)
        dims = (ctypes.c_int * 6)()
        lib.pl_dims(dims)
        self.horizon, self.n_x, self.n_v, self._nvk, self.n_state_rows, foh = list(dims)
        self.foh = bool(foh)
        self._buf = ctypes.create_string_buffer(lib.pl_controller_bytes())
        self._c = ctypes.addressof(self._buf)
        self._out = _Output()
        self._outp = ctypes.addressof(self._out)
        lib.pl_init(ctypes.c_void_p(self._c))
        exported = lib.pl_exported_limits()
        self.exported_limits = np.array([exported[i] for i in range(7)])
        p = self.horizon
        # the layout of pl_controller's first fields (prolong_mpc.h): lim[7], rho, du_prev
        self._doubles = np.frombuffer(memoryview(self._buf), dtype=np.float64, count=9)
        lib.pl_plan.argtypes = [ctypes.c_void_p]
        lib.pl_plan.restype = ctypes.POINTER(ctypes.c_double * p)
        lib.pl_target.argtypes = [ctypes.c_void_p]
        lib.pl_target.restype = ctypes.c_double
        self._plan = np.frombuffer(lib.pl_plan(ctypes.c_void_p(self._c)).contents, dtype=np.float64)

    @property
    def du_prev(self) -> float:
        """The adjustment applied last."""
        return float(self._doubles[8])

    @property
    def limits_vector(self) -> np.ndarray:
        """The limits in force (layout of :data:`prolong.control._rules.LIMIT_FIELDS`)."""
        return self._doubles[:7].copy()

    def reset(self) -> None:
        """Back to the initial state (the limits and ρ in force are kept)."""
        self._lib.pl_reset(ctypes.c_void_p(self._c))

    def set_limits(self, limits: SetpointLimits) -> None:
        """New limits from the next step on, inside the exported ones.

        Raises
        ------
        ConfigError
            If they leave the limits the controller was exported with.
        """
        if not isinstance(limits, SetpointLimits):
            raise ConfigError(f"limits must be SetpointLimits; got {type(limits).__name__}")
        vec = np.ascontiguousarray(limits.vector()[:6])
        if self._lib.pl_set_limits(ctypes.c_void_p(self._c), vec.ctypes.data) != 0:
            e = self.exported_limits
            raise ConfigError(
                f"limits {tuple(float(x) for x in vec)} leave the exported envelope "
                f"u [{e[0]:.6g}, {e[1]:.6g}], du [{e[2]:.6g}, {e[3]:.6g}], delta "
                f"[{e[4]:.6g}, {e[5]:.6g}]: export again with the wider limits"
            )

    def step(
        self,
        y: ArrayLike | None,
        r_knots: ArrayLike,
        v_knots: ArrayLike | None = None,
        *,
        rho: float,
        r_interval_max: ArrayLike | None = None,
        r_interval_min: ArrayLike | None = None,
    ) -> GuardedStep:
        """One sample, as :meth:`GuardedController.step
        <prolong.control.guard.GuardedController.step>` (same arguments, same checks,
        same result type; ``mpc`` holds the plan when a QP was solved)."""
        rho = real_number("rho", rho)
        p, n = self.horizon, self.n_x
        _check_shapes(n, p, y, r_knots, r_interval_max, r_interval_min)
        ya = None if y is None else np.ascontiguousarray(y, dtype=np.float64).reshape(-1)
        r = np.ascontiguousarray(r_knots, dtype=np.float64).reshape(-1)
        v = None
        if v_knots is not None:
            check_argument("v_knots", v_knots)
            v = np.ascontiguousarray(v_knots, dtype=np.float64).reshape(-1)
            if v.size != self._nvk:
                raise ShapeError(
                    f"v_knots has {v.size} values; expected {self._nvk} ((p+1) x n_v, knot-major)"
                )
            if self._nvk == 0:
                v = None
        hi = None if r_interval_max is None else np.ascontiguousarray(r_interval_max, float)
        lo = None if r_interval_min is None else np.ascontiguousarray(r_interval_min, float)
        lib, c = self._lib, ctypes.c_void_p(self._c)
        lib.pl_set_rho(c, rho)
        lib.pl_step(c, _ptr(ya), _ptr(r), _ptr(v), _ptr(hi), _ptr(lo), self._outp)
        o = self._out
        status = _STATUSES[o.status]
        raw = None
        if o.solved:
            target = float(lib.pl_target(c))
            raw = MPCStep(target, self._plan.copy(), status, int(o.iterations))
        return GuardedStep(
            delta_u=float(o.delta_u),
            u_command=float(o.u_command),
            status=status,
            clipped=bool(o.clipped),
            mpc=raw,
        )


def load(directory: str | Path) -> CController:
    """Build the export in ``directory`` with the system's C compiler and load it.

    Parameters
    ----------
    directory : str or Path
        A folder written by :func:`prolong.codegen.export_c` (or ``prolong export``).

    Returns
    -------
    CController
        The C step with the Python controller's step signature.

    Raises
    ------
    ConfigError
        If the folder holds no export, or it does not compile.

    Examples
    --------
    The first-order lag of :class:`~prolong.control.SetpointMPC`'s example, in C:

    >>> import tempfile
    >>> import numpy as np
    >>> from prolong.control import SetpointLimits, SetpointMPC
    >>> from prolong.control.guard import GuardedController
    >>> from prolong.systems import LinearPlant, discretize
    >>> plant = LinearPlant(A=[[-1.0]], B_r=[[1.0]], B_v=[], C=[[1.0]], D_v=0.0)
    >>> mpc = SetpointMPC(discretize(plant, 0.1), 5, [[1.0]], 1.0,
    ...                   SetpointLimits.symmetric(1, 0.1, 0.05))
    >>> guard = GuardedController(mpc)
    >>> from prolong.codegen import export_c
    >>> with tempfile.TemporaryDirectory() as out:
    ...     _ = export_c(guard, out)
    ...     c = load(out)
    >>> a, b = guard.step([0.5], np.zeros(6), rho=1.0), c.step([0.5], np.zeros(6), rho=1.0)
    >>> round(b.delta_u, 6), b.status.value, abs(a.delta_u - b.delta_u) < 1e-12
    (-0.05, 'ok', True)
    """
    lib_path = build_shared(directory)
    return CController(ctypes.CDLL(str(lib_path)), lib_path)


def code_size(directory: str | Path, *, flags: tuple[str, ...] = ("-O2",)) -> dict[str, int]:
    """Bytes of the exported step compiled with ``flags`` for this machine: ``text`` (the
    machine code of ``prolong_mpc.o`` and ``prolong_gi.o``), ``data`` (their constant
    and initialized data: the matrices and limits) and ``ram`` (one ``pl_controller``).

    Raises
    ------
    ConfigError
        If it does not compile, or binutils' ``size`` is missing.
    """
    import tempfile

    d = Path(directory)
    tool = shutil.which("size")
    if tool is None:
        raise ConfigError("binutils' `size` is not installed: no code size to report")
    text = data = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("prolong_mpc.c", "prolong_gi.c"):
            obj = Path(tmp) / (name[:-2] + ".o")
            _compile([*_compiler(), *WARNINGS, *flags, "-c", "-o", str(obj), str(d / name)])
            listing = subprocess.run([tool, "-A", "-d", str(obj)], capture_output=True,
                                     text=True, check=True).stdout  # fmt: skip
            for line in listing.splitlines():
                parts = line.split()
                if len(parts) < 2 or not parts[1].isdigit():
                    continue
                section, size = parts[0], int(parts[1])
                if section == ".text" or section.startswith(".text."):
                    text += size
                elif section.startswith((".rodata", ".data", ".bss")):
                    data += size
    ram = load(d)._lib.pl_controller_bytes()
    return {"text": text, "data": data, "ram": int(ram)}
