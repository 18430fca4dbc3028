"""Ctrl-C at any moment prints one line (#24, item 4): ``prolong: interrupted``, exit 130, no
traceback from a library's finalizer, during numba's first compilation or after it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

_HALF_BUILT = """
import os, signal, sys
{install}

class HalfBuilt:  # llvmlite's ObjectRef: __del__ needs what __init__ had not set yet
    def __init__(self):
        os.kill(os.getpid(), signal.SIGINT)  # the interrupt lands inside the constructor
        self._as_parameter_ = 1

    def __del__(self):
        self._as_parameter_

try:
    HalfBuilt()
except KeyboardInterrupt:
    print("interrupted")
"""


@pytest.mark.parametrize("ours", [True, False])
def test_a_finalizer_of_what_the_interrupt_cut_prints_nothing(ours):
    """The mechanism, deterministically: with Python's own handler the half-built object's
    finalizer prints "Exception ignored in ..." and a traceback; with the command's, nothing."""
    install = (
        "from prolong.cli import on_interrupt; signal.signal(signal.SIGINT, on_interrupt)"
        if ours
        else "signal.signal(signal.SIGINT, signal.default_int_handler)"
    )
    r = subprocess.run(
        [sys.executable, "-c", _HALF_BUILT.format(install=install)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.stdout.strip() == "interrupted"
    if ours:
        assert r.stderr == ""
    else:  # the control: the case is real
        assert "Exception ignored" in r.stderr and "AttributeError" in r.stderr


def _kernels(cache: Path) -> int:
    return sum(1 for _ in cache.rglob("*.nbi"))


@pytest.mark.parametrize("after_kernels", [1, 8])
def test_ctrl_c_during_the_first_compilation_prints_one_line(tmp_path, after_kernels):
    """A cold numba cache (its own folder): Ctrl-C once numba has written ``after_kernels``
    kernels, i.e. while it compiles the next ones. Waits on that event, not on a guessed time;
    the only limit is a generous timeout on the whole run."""
    cache = tmp_path / "numba"
    cache.mkdir()
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    p = subprocess.Popen(
        [sys.executable, "-m", "prolong", "run", "--out", str(tmp_path / "out")],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    deadline = time.monotonic() + 600
    while p.poll() is None and _kernels(cache) < after_kernels and time.monotonic() < deadline:
        time.sleep(0.02)
    assert p.poll() is None, "the run ended before it had compiled the kernels"
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=300)
    assert err == "prolong: interrupted\n", err
    assert p.returncode == 130
    assert not (tmp_path / "out").exists()


_SWALLOWED_AT_THE_END = """
import sys, time
import prolong.cli as cli
import prolong.__main__ as entry


class Lock:  # filelock's BaseFileLock: a Ctrl-C landing in its __del__ cannot be raised there
    def __del__(self):
        raise KeyboardInterrupt


def command(argv=None):
    sys.unraisablehook = cli._unraisable  # as the real command sets it
    Lock()  # the interrupt is swallowed; the hook raises it again from a 10 ms alarm


cli.main = command
try:
    entry.main()  # the command returns at once, with exit code 0
except SystemExit as exc:
    code = exc.code
time.sleep(0.2)  # the alarm would have gone off by now
print("alive", code)
"""


def test_an_interrupt_a_finalizer_swallowed_at_the_end_does_not_kill_the_finished_command():
    """Found by a review: Ctrl-C landing in filelock's __del__ just after the last file was
    written set the 10 ms alarm that raises it again; the command had ended with 0, and the
    alarm killed the process (exit -14) during shutdown. The finished command keeps its code."""
    r = subprocess.run(
        [sys.executable, "-c", _SWALLOWED_AT_THE_END], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 0, (r.returncode, r.stderr)
    assert r.stdout.strip() == "alive 0" and r.stderr == "", r.stderr
