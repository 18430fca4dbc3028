"""The ``prolong`` command as a user runs it: a subprocess of the installed entry point."""

import subprocess
import sys


def prolong(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """``prolong ARGS...``, output captured as text."""
    return subprocess.run(
        [sys.executable, "-m", "prolong", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def cpu_seconds(pid: int) -> float:
    """CPU time (user + system) the process ``pid`` has used so far, from ``/proc``: how far a
    process has got, whatever else the machine is doing (wall time is not)."""
    import os

    fields = open(f"/proc/{pid}/stat").read().rpartition(")")[2].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def wait_for_cpu(proc: subprocess.Popen, seconds: float, timeout: float = 900) -> None:
    """Wait until ``proc`` has used ``seconds`` of CPU time (or has ended, or ``timeout``
    seconds of wall time have passed)."""
    import time

    deadline = time.monotonic() + timeout
    while proc.poll() is None and time.monotonic() < deadline:
        try:
            if cpu_seconds(proc.pid) >= seconds:
                return
        except (OSError, IndexError):  # it ended between poll() and the read
            return
        time.sleep(0.02)
