"""The reconfiguration efficiency η of (7.4): one definition for the supervisor and the report.

η compares the state cost J_x of (7.2) with and without reconfiguration. With Q selecting
the fault-driving state, ρ and Q cancel:

    η = 1 - Σ_k x_s[k]² / Σ_k x_nom,s[k]²

over the MPC's samples ``k`` of one window: the sampled cost (7.2) is defined on, and what
the supervisor measures online. The supervisor applies it to each evaluation window (the
last ``period`` samples), the report of a run (``prolong run``) to the samples of the
steady window; both give the same number for the same window. On a continuous plant the
current between samples enters the RMS figures and the PHM, not η: the fine grid's
reduction of the mean-square driver is ``1 - (rms_reconfigured / rms_nominal)²`` of the
report (they differ most where a zero-order hold makes current spikes the samples miss).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["efficiency"]


def efficiency(x: ArrayLike, x_nominal: ArrayLike) -> float:
    """η of (7.4) from the driver's samples with (``x``) and without (``x_nominal``)
    reconfiguration over the same window; 0.0 when the nominal cost is 0 (undefined:
    callers that report η say so, see :func:`prolong.analysis.efficiency.eta_undefined`).
    """
    den = float(np.sum(np.square(x_nominal)))
    return 1.0 - float(np.sum(np.square(x))) / den if den > 0 else 0.0
