"""The table of step statuses in docs/safety.md matches the code: every status is in the table, and
each cause the table names, constructed here, gives that status (issue 15)."""

import re
from pathlib import Path

import numpy as np
import pytest

from prolong.control import StepStatus
from prolong.control.guard import GuardConfig, GuardedController
from prolong.control.qp import QPSolution, QPStatus
from prolong.experiments._common import PLANT, mpc

README = Path(__file__).resolve().parents[2] / "docs" / "safety.md"
X0 = PLANT.steady_state([0.0])
R0 = np.zeros(6)
V0 = np.zeros((6, 1))


def _table() -> dict[str, str]:
    text = README.read_text(encoding="utf-8")
    block = text[text.index("| status | cause |") :].split("\n\n")[0]
    rows = {}
    for line in block.splitlines()[2:]:
        cell, cause = line.split("|")[1:3]
        for name in re.findall(r"`([a-z_]+)`", cell):
            rows[name] = cause.strip()
    return rows


def test_every_status_is_in_the_readme_table():
    assert set(_table()) == {s.value for s in StepStatus}


def _after_one_good_step(**config):
    g = GuardedController(mpc("foh", current_limit=True), GuardConfig(**config))
    g.step(X0, R0, V0, rho=1e3)
    return g


class _Failing:
    def __init__(self, H, A, soft):
        pass

    def set_hessian(self, H):
        pass

    def solve(self, f, lb, ub, A_lb, A_ub):
        return QPSolution(np.zeros(f.size), QPStatus.FAILED, 0, 1)


class _Infeasible(_Failing):
    def solve(self, f, lb, ub, A_lb, A_ub):
        return QPSolution(np.zeros(f.size), QPStatus.INFEASIBLE, 0, 1)


def _cases():
    moved = X0 + 1e-6
    return {
        "ok": lambda: _after_one_good_step().step(moved, R0, V0, rho=1e3),
        "nominal": lambda: _after_one_good_step().step(moved, R0, V0, rho=0.0),
        # a reference swinging ±57 deg every 20 ms: no Δu keeps the current within 20 A
        "state_limit_relaxed": lambda: _after_one_good_step().step(
            moved, np.array([0.0, 1, -1, 1, -1, 1]), V0, rho=1e3
        ),
        "predicted_state": lambda: _after_one_good_step().step(None, R0, V0, rho=1e3),
        "fallback_measurement": lambda: _after_one_good_step(max_missing=0).step(
            None, R0, V0, rho=1e3
        ),
        "fallback_input (NaN reference)": lambda: _after_one_good_step().step(
            moved, np.full(6, np.nan), V0, rho=1e3
        ),
        "fallback_input (absurd load)": lambda: _after_one_good_step().step(
            moved, R0, np.full((6, 1), 1e300), rho=1e3
        ),
        "fallback_input (absurd rho)": lambda: _after_one_good_step().step(
            moved, R0, V0, rho=1e300
        ),
        "fallback_input (NaN rho)": lambda: _after_one_good_step().step(
            moved, R0, V0, rho=float("nan")
        ),
        "fallback_solver": lambda: GuardedController(
            mpc("foh", current_limit=True, solver_factory=_Failing)
        ).step(X0, np.full(6, 0.1), V0, rho=1e3),
        "fallback_infeasible": lambda: GuardedController(
            mpc("foh", current_limit=True, solver_factory=_Infeasible)
        ).step(X0, np.full(6, 0.1), V0, rho=1e3),
        "fallback_deadline": lambda: GuardedController(
            mpc("foh"), GuardConfig(deadline_s=0.5), clock=iter(np.arange(0, 100, 1.0)).__next__
        ).step(X0, np.full(6, 0.1), V0, rho=1e3),
    }


@pytest.mark.parametrize("case", list(_cases()))
def test_each_cause_in_the_table_gives_its_status(case):
    status = case.split(" ")[0]
    assert status in _table()
    assert _cases()[case]().status.value == status
