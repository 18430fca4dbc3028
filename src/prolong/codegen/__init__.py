"""The guarded set-point MPC as dependency-free C, proven equal to Python.

:func:`export_c` writes the step of a :class:`~prolong.control.guard.GuardedController`
(the plausibility checks, the reference's saturation, the QP formed from the current
state, the dual active-set solve warm-started from the last step, the relaxed problem of
:mod:`prolong.control.soft`, the envelope, every fallback with its status) as C99 sources
with the scenario's matrices and limits as ``static const`` data; :func:`load` builds
them with the system's C compiler and returns a :class:`CController` with the Python
controller's step signature. docs/embedded.md says what runs where.
"""

from prolong.codegen.export import ExportedC, export_c
from prolong.codegen.load import CController, load

__all__ = ["CController", "ExportedC", "export_c", "load"]
