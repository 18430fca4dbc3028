"""Fault-growth models (Appendix E), damage integration, hazard zone, RUL bounds, RLI/PUI."""

from prolong.prognostics.calibration import calibrate_c0, calibrate_table_7_3
from prolong.prognostics.hazard import (
    HazardZone,
    RULEstimate,
    RULStatus,
    confidence_level,
    crossing_time,
    delta_t_rul,
    failure_probability,
    pui,
    rli,
    rul_from_bounds,
    rul_from_samples,
)
from prolong.prognostics.periodic import (
    life_under_periodic_duty_h,
    periodic_damage_rate,
    periodic_thermal_orbit,
)
from prolong.prognostics.phm import (
    DISSERTATION_CURRENT_SIGMA,
    PHMModule,
    PrognosticInput,
    RULPrediction,
    WindingPHM,
    error_bound,
)
from prolong.prognostics.presets import PROGNOSTIC_PRESETS, PrognosticPreset, prognostic_preset
from prolong.prognostics.winding import (
    HOUR,
    PRESETS,
    MeasurementNoise,
    WindingInsulationModel,
    WindingParameters,
    WindingState,
    preset,
)

__all__ = [
    "DISSERTATION_CURRENT_SIGMA",
    "HOUR",
    "PRESETS",
    "PROGNOSTIC_PRESETS",
    "HazardZone",
    "MeasurementNoise",
    "PHMModule",
    "PrognosticInput",
    "PrognosticPreset",
    "RULEstimate",
    "RULPrediction",
    "RULStatus",
    "WindingInsulationModel",
    "WindingPHM",
    "WindingParameters",
    "WindingState",
    "calibrate_c0",
    "calibrate_table_7_3",
    "confidence_level",
    "crossing_time",
    "delta_t_rul",
    "error_bound",
    "failure_probability",
    "life_under_periodic_duty_h",
    "periodic_damage_rate",
    "periodic_thermal_orbit",
    "preset",
    "prognostic_preset",
    "pui",
    "rli",
    "rul_from_bounds",
    "rul_from_samples",
]
