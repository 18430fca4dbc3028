"""``prolong`` as a command (the console script and ``python -m prolong``).

Ctrl-C while the command is still importing its libraries (numpy, numba, typer, ...) ends
it with one line and exit code 130, like Ctrl-C anywhere later (``prolong.cli.main``):
the default handler would print a traceback from whichever import it interrupted. Once the
command has finished, Ctrl-C is ignored: the exit code is the command's. (Importing this
module sets that guard: it is the command's entry point, not part of the library's API.
Only the interpreter's own start, before it reads this file, is unguarded: a Ctrl-C in the
first ~20 ms, while Python imports its ``site`` module, ends the process as Python does.)
"""

from __future__ import annotations

import _signal  # type: ignore[import-not-found]  # built in: the guard is set before even the enum module loads
import os
import sys


def _interrupted_at_start(signum: int, frame: object) -> None:
    sys.stderr.write("prolong: interrupted\n")
    sys.stderr.flush()
    os._exit(130)  # nothing is written yet: no output to tidy


_signal.signal(_signal.SIGINT, _interrupted_at_start)  # only when run as the command


def main() -> None:
    """Import the command with Ctrl-C guarded, then run it."""
    import signal  # (the guard of import time is already set, above)

    from prolong.cli import main as cli
    from prolong.cli import on_interrupt

    code: int | str | None = 0
    try:
        signal.signal(signal.SIGINT, on_interrupt)
        cli()
    except KeyboardInterrupt:  # in the instant before the command's own handling starts
        sys.stderr.write("prolong: interrupted\n")
        code = 130
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int | str | None) else 1
    finally:  # the command has finished: a late Ctrl-C does not undo its exit code, nor
        # does the alarm that would raise again one a library's finalizer swallowed
        # (prolong.cli._unraisable): under its default action it would kill the process
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        if hasattr(signal, "setitimer"):
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, signal.SIG_IGN)
    if code == 130:
        # CPython exits by SIGINT (-2, not 130) once a Ctrl-C has escaped any code it ran
        # through PyRun_String (an extension's import, say), even if caught later
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    sys.exit(code)


if __name__ == "__main__":
    main()
