"""Fault injection: 10^5 randomized closed-loop steps, no limit of Table 7.1 exceeded."""

import numpy as np
import pytest

from prolong.experiments import faults


@pytest.mark.campaign
def test_campaign_of_1e5_steps_never_leaves_the_envelope(full_campaigns):
    """1e5 guarded steps (4e4 in the short form) with every kind of sensor and solver fault."""
    runs = 40 if full_campaigns else 16
    result = faults.run(
        faults.FaultCampaignConfig(runs=runs, steps_per_run=2500), np.random.default_rng(2026)
    )
    assert result.steps == runs * 2500
    assert result.worst_violation == 0.0 and result.runs_with_violation == 0
    c = result.counts
    # every kind of fault was exercised and answered by its own fallback
    for status in (
        "predicted_state",
        "fallback_measurement",
        "fallback_solver",
        "fallback_deadline",
        "setpoint_clipped",
    ):
        assert c.get(status, 0) > 100, (status, c)
    assert c.get("ok", 0) > 0.5 * result.steps


def test_campaign_on_the_continuous_plant():
    result = faults.run(
        faults.FaultCampaignConfig(runs=3, steps_per_run=500, mode="continuous"),
        np.random.default_rng(7),
    )
    assert result.worst_violation == 0.0
    assert result.steps == 1500
