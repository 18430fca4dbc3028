"""Preloaded on every Dask worker of a local sweep: the worker ignores Ctrl-C.

A terminal sends Ctrl-C to every process of its group; the sweep's own process then keeps
what finished and stops the cluster. Without this each worker would also print a traceback.
"""

from __future__ import annotations

import signal
import threading
from typing import Any


def dask_setup(worker: Any) -> None:
    """Called by distributed when the worker starts."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
