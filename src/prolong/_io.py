"""File input and output: bounded reads of input files, atomic writes, the output folder
as a unit (staged, locked, swapped in)."""

from __future__ import annotations

import json
import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = [
    "OutputFolder",
    "atomic_write",
    "folder_lock",
    "manifest",
    "read_bytes",
    "sweep_folder",
    "write_json",
    "write_text",
]


def read_bytes(path: str | Path, what: str, limit: int) -> bytes:
    """The bytes of the regular file at ``path``, at most ``limit`` of them; a ConfigError
    naming ``what`` and the path for a folder, a missing or special file (a FIFO, a
    device), one that cannot be read, or one that is larger."""
    p = Path(path)
    from prolong.errors import ConfigError

    label = f"{what} {str(p)[:200]!r}"
    try:
        st = p.stat()
    except FileNotFoundError:
        raise ConfigError(f"{label} does not exist") from None
    except OSError as exc:
        raise ConfigError(f"{label} cannot be read: {exc.strerror or exc}") from None
    if stat.S_ISDIR(st.st_mode):
        raise ConfigError(f"{label} is a folder, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise ConfigError(f"{label} is not a regular file (a FIFO, a device, ...)")
    if st.st_size > limit:
        raise ConfigError(
            f"{label} has {st.st_size:,} bytes, more than the {limit:,} a {what} may have"
        )
    try:
        with p.open("rb") as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise ConfigError(f"{label} cannot be read: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise ConfigError(f"{label} is larger than the {limit:,} bytes a {what} may have")
    return data


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | Path, writer: Callable[[Path], None]) -> Path:
    """Call ``writer(tmp_path)`` then move the result to ``path`` in one rename.

    An interrupted run leaves no partial file behind (the temporary file is removed).
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        writer(tmp_path)
        os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600; results are for sharing
        os.replace(tmp_path, target)
    except OSError as exc:  # a full disk, say: name the file the user asked for
        tmp_path.unlink(missing_ok=True)
        raise OSError(exc.errno, exc.strerror or str(exc), str(target)) from None
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    return target


def write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text``, atomically."""

    def write(p: Path) -> None:
        p.write_text(text, encoding="utf-8")

    return atomic_write(path, write)


def write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as indented JSON, atomically."""
    return write_text(path, json.dumps(obj, indent=2, sort_keys=False) + "\n")


def _sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def manifest(
    files: list[str], *, scenario: dict[str, Any], seeds: dict[str, int]
) -> dict[str, Any]:
    """What produced a set of results: versions, platform, scenario, seeds, file hashes.

    Written last, so a manifest means the files it lists are complete (their hashes say so).
    """
    import platform
    import sys
    from importlib import metadata

    versions = {}
    for pkg in ("prolong", "numpy", "scipy", "control", "daqp", "matplotlib", "typer"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = "not installed"
    return {
        "written_by": _WRITTEN_BY,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "packages": versions,
        "scenario": scenario,
        "seeds": seeds,
        "files": {Path(f).name: _sha256(Path(f)) for f in files},
    }


# ---------------------------------------------------------------- the output folder as a unit

_WRITTEN_BY = "prolong"


def _manifest_files(folder: Path) -> set[str] | None:
    """The files a manifest prolong wrote in ``folder`` lists (None: no such manifest)."""
    try:
        data = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    ours = isinstance(data, dict) and (
        data.get("written_by") == _WRITTEN_BY
        or (isinstance(data.get("packages"), dict) and "prolong" in data["packages"])
    )
    files = data.get("files") if ours else None
    return set(files) if isinstance(files, dict) else None


def _is_prolong_folder(folder: Path) -> bool:
    """``folder`` holds a manifest that prolong wrote."""
    return _manifest_files(folder) is not None


def _unlisted(folder: Path, products: tuple[str, ...] = ()) -> list[str]:
    """What ``folder`` holds beyond the files its prolong manifest lists (everything, when it
    has none) and the ``products`` (glob patterns: what its own files make, such as an
    export's build outputs): what replacing it as a whole would destroy."""
    import fnmatch

    listed = _manifest_files(folder)
    names = sorted(p.name for p in folder.iterdir())
    if listed is None:
        return names
    return [
        n
        for n in names
        if n not in listed
        and n != "manifest.json"
        and not any(fnmatch.fnmatch(n, pat) for pat in products)
    ]


def _exchange(a: Path, b: Path) -> bool:
    """Swap two folders in one atomic step (Linux ``renameat2(RENAME_EXCHANGE)``); False
    where the system or the file system cannot."""
    import ctypes
    import sys

    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    rc = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    return bool(rc == 0)


def folder_lock(out: Path, option: str = "--out") -> Any:
    """The lock of the folder ``out`` (a hidden ``.<name>.lock`` beside it), taken; a
    ConfigError when another prolong command holds it. ``release()`` it when done."""
    from filelock import FileLock, Timeout

    from prolong.errors import ConfigError

    out.parent.mkdir(parents=True, exist_ok=True)
    path = out.parent / f".{out.name}.lock"
    try:  # a folder where no lock can be made is not a busy one
        os.close(os.open(path, os.O_RDWR | os.O_CREAT, 0o666))
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None
    lock = FileLock(str(path), timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise ConfigError(
            f"{option} {str(out)!r} is being written by another prolong command; wait for it "
            "to finish or give another folder"
        ) from None
    return lock


def sweep_folder(out: Path, option: str = "--out") -> None:
    """Refuse a sweep's folder that is, or lies inside, the folder of a run (a sweep keeps
    its points there; a run replaces its folder as a whole)."""
    from prolong.errors import ConfigError

    out = Path(os.path.abspath(out))
    for folder in (out, *out.parents):
        if _is_prolong_folder(folder):
            where = "is" if folder == out else f"lies inside {str(folder)!r},"
            raise ConfigError(
                f"{option} {str(out)!r} {where} the folder of a prolong run (manifest.json), "
                "which the next run replaces as a whole; give a sweep a folder of its own"
            )


class OutputFolder:
    """The files of one command, written as a unit into the folder ``out``.

    ``with OutputFolder(out) as stage:`` takes a lock beside ``out`` (a second command
    writing to the same folder is refused, not interleaved), gives a fresh, empty folder
    beside ``out`` to write into, and on a normal exit swaps it in for ``out`` in one
    atomic step: a reader of ``out`` finds the previous complete run or the new one, never
    a mix, whenever the command is killed. On an exception the new files are dropped and
    ``out`` is left as it was. What a killed command leaves beside ``out`` (its staging
    folder) is removed by the next one.

    ``out`` must be absent, empty, or a folder prolong wrote (it holds prolong's
    ``manifest.json``): it is replaced as a whole, so a folder of other files is refused.
    """

    def __init__(
        self, out: str | Path, option: str = "--out", products: tuple[str, ...] = ()
    ) -> None:
        self.products = products  # what the folder's own files make (may be replaced)
        self.given = Path(out)
        self.out = Path(os.path.abspath(out))
        self.option = option
        self.stage = self.out
        self._lock: Any = None

    def _refuse(self, why: str) -> None:
        from prolong.errors import ConfigError

        raise ConfigError(f"{self.option} {str(self.out)!r} {why}")

    def _prefix(self, kind: str) -> str:
        return f".{self.out.name}.prolong-{kind}-"

    def _check_target(self) -> None:
        out = self.out
        if out.is_symlink():
            self._refuse("is a symbolic link; give the folder it points to")
        if out.exists() and not out.is_dir():
            self._refuse("exists and is not a folder")
        cwd = Path.cwd().resolve()
        if out.exists() and (cwd == out.resolve() or out.resolve() in cwd.parents):
            self._refuse("holds the current folder; give a folder of its own")
        for above in out.parents:  # a run inside another's folder is lost when that is replaced
            if _is_prolong_folder(above):
                self._refuse(
                    f"lies inside {str(above)!r}, a folder prolong wrote (and replaces as a "
                    "whole on its next run); give a folder outside it"
                )
        if out.is_dir() and (out / "sweep.json").is_file():
            self._refuse("holds a sweep (sweep.json, points/); give a folder of its own")
        extra = _unlisted(out, self.products) if out.is_dir() else []
        if extra:
            self._refuse(
                f"holds {extra[0][:80]!r}, which prolong did not write (its manifest.json "
                "does not list it), and would be replaced as a whole: move it out, or give an "
                "empty or new folder"
            )

    def _tidy(self) -> None:
        """Undo what a killed command left beside ``out`` (under the lock)."""
        import shutil

        parent = self.out.parent
        old = sorted(parent.glob(self._prefix("old") + "*"))
        if old and not self.out.exists():  # killed between the two renames of the fallback
            os.rename(old.pop(), self.out)
        for p in [*old, *parent.glob(self._prefix("new") + "*")]:
            shutil.rmtree(p, ignore_errors=True)

    def __enter__(self) -> Path:
        lock = folder_lock(self.out, self.option)
        self._lock = lock
        try:
            self._tidy()
            self._check_target()
            self.stage = Path(tempfile.mkdtemp(prefix=self._prefix("new"), dir=self.out.parent))
            os.chmod(self.stage, 0o777 & ~_umask())
        except BaseException:
            lock.release()
            raise
        return self.stage

    def seal(self, written: list[Any], *, scenario: dict[str, Any], seeds: dict[str, int]) -> None:
        """Write the manifest of the staged files ``written`` last (it marks the folder as
        prolong's and lists exactly what it holds); ``written`` gains it."""
        written.append(
            write_json(
                self.stage / "manifest.json",
                manifest([str(p) for p in written], scenario=scenario, seeds=seeds),
            )
        )

    def final(self, paths: list[Any]) -> list[str]:
        """Where the staged ``paths`` are once swapped in."""
        return [str(self.given / Path(p).relative_to(self.stage)) for p in paths]

    def _swap(self) -> None:
        import shutil

        if not self.out.exists():
            os.rename(self.stage, self.out)
            return
        if _exchange(self.stage, self.out):  # stage now holds the previous run
            shutil.rmtree(self.stage, ignore_errors=True)
            return
        old = Path(tempfile.mkdtemp(prefix=self._prefix("old"), dir=self.out.parent))
        os.rmdir(old)
        os.rename(self.out, old)  # a kill here is undone by the next command's _tidy
        os.rename(self.stage, self.out)
        shutil.rmtree(old, ignore_errors=True)

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        import shutil
        import signal
        import threading

        try:
            if exc_type is None:
                main = threading.current_thread() is threading.main_thread()
                if main:  # Ctrl-C cannot split the swap
                    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
                try:
                    self._swap()
                finally:
                    if main:
                        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
            else:
                shutil.rmtree(self.stage, ignore_errors=True)
        finally:
            self._lock.release()
