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
