"""Fig. 6.3: operations and wall time per MPC iteration vs prediction horizon (§6.3.2.3).

Random stable systems in reachable (controllable) canonical form, ``n_x = 1..5``, 30 per
size, one reference input, one measured disturbance, one output. Floating-point
operations are counted from the algorithm (leading terms): the linear term
``2 p n_θ``, the bounds ``6 p``, the unconstrained solve ``2 p²`` and ``6 p²`` per
active-set iteration (a factor update and the constraint residuals), with the
iterations the solver reports: the compiled Goldfarb-Idnani solver (warm start) up to
p = 40, daqp beyond. Wall time is the median of the whole ``step`` on this
machine.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prolong.control.constraints import SetpointLimits
from prolong.control.mpc import SetpointMPC
from prolong.experiments.base import Comparison, ExperimentResult
from prolong.systems.discretize import discretize
from prolong.systems.linear import LinearPlant

ID, TITLE, SECTION = "Figure 6.3", "Operations per MPC iteration vs horizon", "6.3.2.3"


@dataclass(frozen=True)
class Config:
    sizes: tuple[int, ...]
    systems: int
    horizons: tuple[int, ...]
    steps: int
    Ts: float = 0.1


FULL = Config((1, 2, 3, 4, 5), 30, (2, 4, 6, 8, 10, 15, 20, 30, 40, 50), 40)
QUICK = Config((1, 3, 5), 3, (2, 10, 30), 15)


def random_system(n: int, rng: np.random.Generator) -> LinearPlant:
    """Reachable canonical form with negative real poles, unit DC gain, a random disturbance."""
    poles = -rng.uniform(0.5, 20.0, n)
    a = np.poly(poles)  # monic characteristic polynomial, highest power first
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1] = -a[1:][::-1]
    B = np.zeros((n, 1))
    B[-1, 0] = a[-1]  # DC gain 1 from r to x_0
    C = np.zeros((1, n))
    C[0, 0] = 1.0
    return LinearPlant(
        A=A, B_r=B, B_v=rng.normal(0, 1, (n, 1)) * a[-1], C=np.eye(n), D_v=np.zeros((n, 1))
    )


def _time_one(
    plant: LinearPlant, p: int, cfg: Config, rng: np.random.Generator
) -> tuple[float, float]:
    model = discretize(plant, cfg.Ts, "zoh")
    n = plant.n_x
    Q = np.zeros((n, n))
    Q[0, 0] = 1.0
    lim = SetpointLimits.symmetric(1.0, 0.2, 0.05)
    mpc = SetpointMPC(model, p, Q, 1.0, lim)
    n_theta = mpc.pred.n_theta
    x = np.zeros(n)
    du = 0.0
    times, flops = [], []
    w = 2 * np.pi * rng.uniform(0.05, 0.5)
    for k in range(cfg.steps):
        r = 0.9 * np.sin(w * cfg.Ts * (k + np.arange(p + 1)))
        t0 = time.perf_counter()
        step = mpc.step(x, r, du_prev=du, rho=10.0)
        times.append(time.perf_counter() - t0)
        flops.append(2 * p * n_theta + 6 * p + 2 * p * p + 6 * p * p * step.iterations)
        du = step.delta_u
        x = model.Ad @ x + model.Br0[:, 0] * (r[0] + du)
    return float(np.median(flops)), float(np.median(times[1:] or times))


def run(config: Config, rng: np.random.Generator) -> ExperimentResult:
    cols: dict[str, np.ndarray] = {"horizon": np.array(config.horizons, dtype=float)}
    for n in config.sizes:
        fl = np.zeros((config.systems, len(config.horizons)))
        tm = np.zeros_like(fl)
        for s in range(config.systems):
            plant = random_system(n, rng)
            for j, p in enumerate(config.horizons):
                fl[s, j], tm[s, j] = _time_one(plant, p, config, rng)
        cols[f"flops_nx{n}"] = fl.mean(axis=0)
        cols[f"time_us_nx{n}"] = 1e6 * tm.mean(axis=0)
    j5 = config.horizons.index(min(config.horizons, key=lambda p: abs(p - 5)))
    comps = [
        Comparison(
            f"wall time per step, n_x = {max(config.sizes)}, p = {config.horizons[j5]}",
            None,
            float(cols[f"time_us_nx{max(config.sizes)}"][j5]),
            "µs",
            "",
            "this machine, whole step (Python), median",
        )
    ]
    return ExperimentResult(
        ID,
        TITLE,
        SECTION,
        comps,
        tables={"operations": cols},
        notes="The dissertation counts MATLAB quadprog's operations and "
        "finds growth 'logarithmic' in p; with a dual active-set solver the count "
        "grows with p² per iteration, and the iterations with how much the active "
        "set changes from one step to the next (the compiled solver, up to p = 40, "
        "starts from the last step's active set; daqp runs beyond). Fig. 6.3 prints "
        "no numbers to compare.",
    )


def render(result: ExperimentResult, outdir: Path) -> list[Path]:
    from prolong.plotting.figures import Panel, Series, line_figure, save_png_svg

    c = result.tables["operations"]
    h = c["horizon"]
    sizes = [k.removeprefix("flops_nx") for k in c if k.startswith("flops_nx")]
    fig = line_figure(
        [
            Panel(
                [Series(h, c[f"flops_nx{n}"], f"n_x = {n}", "o-") for n in sizes],
                "prediction horizon p",
                "floating-point operations per iteration",
                "(a) counted operations",
                yscale="log",
                legend="upper left",
            ),
            Panel(
                [Series(h, c[f"time_us_nx{n}"], f"n_x = {n}", "o-") for n in sizes],
                "prediction horizon p",
                "wall time per step [µs]",
                "(b) measured time",
                yscale="linear",
                legend="upper left",
            ),
        ],
        title=f"{ID}: {TITLE}",
    )
    return save_png_svg(fig, outdir / "figure_6_3")
