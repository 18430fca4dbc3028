"""What the exported C step costs (``prolong bench``), beside its peers on the same steps.

The guarded X-38 step of the bench (FOH, the current limit, ρ = 1e3) is recorded over a
closed loop on its sampled model; then the same inputs go through

* the exported C step, timed by ``clock_gettime`` inside a compiled loop (no Python in
  between), at ``-O2``;
* the numba kernel of the Python controller (:func:`prolong.control._kernel.guard_step`,
  the compiled step ``prolong run`` uses), in a compiled loop too;
* DAQP's C solver (what ``lmpc``'s generated code calls) on the same QPs, timed by
  DAQP's own clock (``solve_time``): it solves the QP only, the C step also forms it and
  guards it. ``lmpc`` itself needs a Julia it downloads when imported, which this
  machine's closed network refuses, so its generated code is not run here.
"""

from __future__ import annotations

import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from prolong.codegen.export import export_c
from prolong.codegen.load import WARNINGS, _compiler, code_size

__all__ = ["bench_c"]

_HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "prolong_mpc.h"

static pl_controller ctl;

int main(int argc, char **argv)
{
    FILE *f = fopen(argv[1], "rb");
    long steps = strtol(argv[2], 0, 10), k, repeats = strtol(argv[3], 0, 10), rep;
    int row = PL_NX + (PL_P + 1) + 2 * PL_P, worst = 0;
    double *in = malloc(sizeof(double) * (size_t)(row * steps));
    long *ns = malloc(sizeof(long) * (size_t)steps);
    double total = 0.0;
    pl_output out;
    struct timespec a, b, c;
    if (argc != 4 || !f || !in || !ns || fread(in, sizeof(double), (size_t)(row * steps), f)
        != (size_t)(row * steps)) {
        return 2;
    }
    for (rep = 0; rep < repeats; ++rep) {
        pl_init(&ctl);
        pl_set_rho(&ctl, 1e3);
        clock_gettime(CLOCK_MONOTONIC, &c);
        for (k = 0; k < steps; ++k) {
            const double *x = in + row * k;
            clock_gettime(CLOCK_MONOTONIC, &a);
            pl_step(&ctl, x, x + PL_NX, 0, x + PL_NX + PL_P + 1, x + PL_NX + 2 * PL_P + 1, &out);
            clock_gettime(CLOCK_MONOTONIC, &b);
            ns[k] = (b.tv_sec - a.tv_sec) * 1000000000L + (b.tv_nsec - a.tv_nsec);
            if (out.iterations > worst) {
                worst = out.iterations;
            }
        }
        clock_gettime(CLOCK_MONOTONIC, &b);
        total += (double)((b.tv_sec - c.tv_sec) * 1000000000L + (b.tv_nsec - c.tv_nsec));
    }
    for (k = 0; k < steps; ++k) {
        printf("%ld\n", ns[k]);
    }
    printf("%.1f %d %g\n", total / (double)(repeats * steps), worst, out.delta_u);
    return 0;
}
"""


def _record(steps: int) -> tuple[Any, np.ndarray]:
    """The bench's guarded step in closed loop on its sampled model: its inputs, one row
    a step: ``[x, r knots, r_hi, r_lo]``."""
    from prolong.bench import _guarded_factory
    from prolong.experiments._common import PLANT, TS, sine
    from prolong.simulation.closed_loop import _Schedule, _zero_load

    guard = _guarded_factory()
    p, model = guard.horizon, guard.mpc.model
    sched = _Schedule.over(sine(), _zero_load, TS, 20, steps, p, 1)
    x, du = PLANT.steady_state([0.0]), 0.0
    rows = []
    for k in range(steps):
        r, v, r_hi, r_lo = sched.preview(k)
        rows.append(np.concatenate([x, r, r_hi, r_lo]))
        st = guard.step(x, r, v, rho=1e3, r_interval_max=r_hi, r_interval_min=r_lo)
        x = model.Ad @ x + model.Br0[:, 0] * (r[0] + du) + model.Br1[:, 0] * (r[1] + st.delta_u)
        du = st.delta_u
    return guard.fresh(), np.array(rows)


def _numba_ns(guard: Any, rows: np.ndarray, repeats: int) -> float:
    """Mean ns per step of the numba guarded step over ``rows`` (a compiled loop)."""
    from prolong._jit import njit
    from prolong.control import _kernel

    @njit()
    def loop(rows, n, p, C, L, W, IW, G, out):  # type: ignore[no-untyped-def]
        empty = np.zeros(0)
        du = 0.0
        for k in range(rows.shape[0]):
            row = rows[k]
            y = row[:n]
            r = row[n : n + p + 1]
            hi = row[n + p + 1 : n + 2 * p + 1]
            lo = row[n + 2 * p + 1 :]
            code, du_new, _, _, _ = _kernel.guard_step(
                y, empty, False, r, empty, hi, lo, du, 1e3, C, L, W, IW, G
            )
            du = du_new if code == 0 else du
        out[0] = du

    n, p = guard.mpc.pred.n_x, guard.horizon
    best = np.inf
    for _ in range(repeats + 1):  # the first call compiles
        g = guard.fresh()
        C, L, W, IW, G = g.compiled_data()
        out = np.zeros(1)
        t0 = time.perf_counter_ns()
        loop(rows, n, p, C, L, W.copy(), IW.copy(), G.copy(), out)
        best = min(best, (time.perf_counter_ns() - t0) / rows.shape[0])
    return float(best)


def _daqp_us(steps: int) -> float:
    """Median µs of DAQP's C solve (its own clock) on the bench's p = 5 QPs."""
    import daqp

    from prolong.bench import _record as record_qps

    m, qps, _ = record_qps(5, steps)
    d = daqp.Model()
    q0 = qps[0]
    d.setup(np.ascontiguousarray(m.hessian(1e3)), q0.f, np.ascontiguousarray(m._A),
            q0.upper, q0.lower, m._solver._sense)  # fmt: skip
    out = []
    for q in qps:
        d.update(f=q.f, bupper=q.upper, blower=q.lower)
        out.append(d.solve()[3]["solve_time"])
    return float(np.median(out[min(100, steps // 10) :])) * 1e6


def bench_c(steps: int = 10_000, repeats: int = 5) -> dict[str, Any]:
    """The C step's cost at p = 5 against the numba step and DAQP's C solve; the worst
    iteration count seen; the code, data and RAM sizes."""
    guard, rows = _record(steps)
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        export_c(guard, d)
        (d / "time_steps.c").write_text(_HARNESS)
        exe = d / "time_steps"
        subprocess.run([*_compiler(), *WARNINGS, "-O2", "-o", str(exe), "time_steps.c",
                        "prolong_mpc.c", "prolong_gi.c", "-lm"], cwd=d, check=True,
                       capture_output=True)  # fmt: skip
        (d / "rows.bin").write_bytes(np.ascontiguousarray(rows, dtype="<f8").tobytes())
        done = subprocess.run([str(exe), str(d / "rows.bin"), str(steps), str(repeats)],
                              capture_output=True, text=True, check=True)  # fmt: skip
        sizes = code_size(d)
    lines = done.stdout.split()
    per_step = np.array([float(v) for v in lines[:steps]]) / 1e3
    mean_ns, worst = float(lines[steps]), int(lines[steps + 1])
    numba_ns = _numba_ns(guard, rows, repeats)
    daqp_us = _daqp_us(min(steps, 2000))
    c_us = float(np.median(per_step[min(100, steps // 10) :]))
    return {
        "c_step_us_p5": c_us,
        "c_step_mean_us_p5": mean_ns / 1e3,
        "c_step_max_us_p5": float(per_step.max()),
        "numba_step_us_p5": numba_ns / 1e3,
        "c_over_numba_p5": (mean_ns / 1e3) / (numba_ns / 1e3),
        "daqp_c_solve_us_p5": daqp_us,
        "c_over_daqp_p5": c_us / daqp_us,
        "c_worst_iterations_p5": worst,
        "c_text_bytes": sizes["text"],
        "c_data_bytes": sizes["data"],
        "c_ram_bytes": sizes["ram"],
    }
