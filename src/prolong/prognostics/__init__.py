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
    "HOUR",
    "PRESETS",
    "HazardZone",
    "MeasurementNoise",
    "RULEstimate",
    "RULStatus",
    "WindingInsulationModel",
    "WindingParameters",
    "WindingState",
    "calibrate_c0",
    "calibrate_table_7_3",
    "confidence_level",
    "crossing_time",
    "delta_t_rul",
    "failure_probability",
    "life_under_periodic_duty_h",
    "periodic_damage_rate",
    "periodic_thermal_orbit",
    "preset",
    "pui",
    "rli",
    "rul_from_bounds",
    "rul_from_samples",
]
