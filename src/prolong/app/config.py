"""The scenario's typed configuration: one frozen pydantic model per section.

A scenario file is read once, here, into a :class:`ScenarioConfig`: every key a typed,
documented field (``config.mpc.Ts``, ``config.constraints.state_max["i_m"]``) with its
default and its check, so that a misspelt key is an error mypy sees, not a ``KeyError`` at
run time. The models are the one definition of the scenario's keys: the reader
(:func:`read_section`), the generated reference of ``docs/scenario.md``, the published JSON
Schema (:func:`scenario_json_schema`) and the bad-input corpus all come from them.

Sub-tables keyed by the plant's signals (``[mpc.weights]``, ``[constraints.state_max]``,
``[sensors.state_noise]``, ``[load]``) are checked against the built plant's names, given
as the validation context ``{"states": ..., "disturbances": ...}``.

Every error is one line naming the key and its value (:func:`read_section` translates
pydantic's errors), a :class:`~prolong.errors.ConfigError`.
"""

from __future__ import annotations

import functools
import math
import typing
from collections.abc import Mapping, Sequence
from typing import Annotated, Any, Literal

import annotated_types
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PrivateAttr,
    TypeAdapter,
    ValidationError,
    ValidationInfo,
)
from pydantic_core import ErrorDetails, PydanticCustomError

from prolong._validation import HUGE
from prolong.app.schema import Key, Table, unknown_key, where
from prolong.errors import ConfigError

__all__ = [
    "FAULT_MODELS",
    "TINY",
    "ArrheniusFault",
    "BallScrewPlant",
    "ChannelTable",
    "Constraints",
    "DCMotorPlant",
    "FaultConfig",
    "Load",
    "MPCSettings",
    "Mission",
    "ParametricPlant",
    "PhaseTable",
    "PlantConfig",
    "Population",
    "PowerLawFault",
    "Prognostics",
    "PythonFault",
    "PythonPlant",
    "ReferenceConfig",
    "Safety",
    "ScenarioConfig",
    "Section",
    "Sensors",
    "Simulation",
    "StateSpacePlant",
    "SupervisorSettings",
    "X38Plant",
    "cross_checks",
    "describe",
    "read_load",
    "read_section",
    "read_value",
    "scenario_json_schema",
    "toml_kind",
    "window_samples",
]

# the magnitudes a scenario number may have: beyond them squares, reciprocals and products
# of the run (weights 1/x², mean squares, time grids) overflow or vanish, and no physical
# quantity in any unit needs them (HUGE is the kernel's "absurd input" too)
TINY = 1.0 / HUGE


def _magnitude(v: float) -> float:
    if v != 0.0 and not TINY <= abs(v) < HUGE:
        raise PydanticCustomError(
            "magnitude", f"its magnitude must lie in [{TINY:g}, {HUGE:g}) (or be 0)"
        )
    return v


_MAG = AfterValidator(_magnitude)


def _plant_bands(v: Any) -> Any:
    """``[population] plant_bands``: one of its words, or a table of relative bands (checked
    here, entry by entry: a union's error would name the words only)."""
    words = ("declared", "table_d1", "none")
    if isinstance(v, str):
        if v not in words:
            raise PydanticCustomError(
                "bands", "must be 'declared', 'table_d1', 'none' or a table of relative bands"
            )
        return v
    if not isinstance(v, dict):
        raise PydanticCustomError("bands", "expected a text or a table of relative bands")
    for k, band in v.items():
        ok = isinstance(band, int | float) and not isinstance(band, bool)
        if not (ok and math.isfinite(band) and 0.0 <= band < 1.0):
            raise PydanticCustomError("bands", f"{k} = {band!r}: a relative band in [0, 1)")
    return {str(k): float(b) for k, b in v.items()}


Number = Annotated[float, _MAG]
NonNegative = Annotated[float, Field(ge=0), _MAG]
Positive = Annotated[float, Field(gt=0), _MAG]
UnitInterval = Annotated[float, Field(ge=0, lt=1), _MAG]  # a relative bound or a probability
Count = Annotated[int, Field(ge=0, le=2**63 - 1)]  # a seed or a count


def _signals(kind: str, *, listed: bool = False) -> AfterValidator:
    """Keys of a sub-table (``listed``: entries of a list, distinct, at least one) must be
    signals of the plant (``kind``: states, disturbances)."""

    def check(value: Any, info: ValidationInfo) -> Any:
        names = (info.context or {}).get(kind)
        if listed and (not value or len(set(value)) != len(value)):
            raise PydanticCustomError("names", "needs distinct names, at least one")
        if names is None:  # validated without a plant (the schema's own tests)
            return value
        items = {n: n for n in value} if listed else value
        for name, v in items.items():
            if name not in names:
                raise PydanticCustomError(
                    "signal",
                    "'{name}' is not one of the plant's {kind}: {names}",
                    {
                        "name": name,
                        "value": value if listed else v,
                        "kind": kind,
                        "names": ", ".join(names) or "none",
                        "listed": listed,
                    },
                )
        return value

    mark = AfterValidator(check)
    if not listed:
        _TABLES.append(mark)
    return mark


_TABLES: list[AfterValidator] = []  # the marks of sub-tables keyed by the plant's signals
NonNegativeStates = Annotated[dict[str, NonNegative], _signals("states")]
PositiveStates = Annotated[dict[str, Positive], _signals("states")]


class Section(BaseModel):
    """A scenario section: frozen, strict (``"5"`` is not 5, ``true`` is not 1), no unknown
    key, every number finite and of a sane magnitude."""

    model_config = ConfigDict(
        extra="forbid",
        frozen=True,
        strict=True,
        allow_inf_nan=False,
        use_attribute_docstrings=True,
    )


class ReferenceConfig(Section):
    """``[reference]``: the command of the production loop, in the set-point's unit."""

    kind: Literal["sine", "ramp", "aperiodic", "csv"] = "sine"
    """sine | ramp | aperiodic | csv"""
    frequency_hz: Positive = 2.0
    """sine frequency [Hz]"""
    amplitude: NonNegative | None = None
    """sine / aperiodic amplitude [set-point unit]"""
    phase_deg: Number = 0.0
    """sine phase [deg]"""
    offset: Number = 0.0
    """constant offset added to sine / ramp [set-point unit]"""
    scale: NonNegative = 1.0
    """multiplies the whole reference (a channel's share, a phase)"""
    slope: Number | None = None
    """ramp slope [set-point unit / s]"""
    bandwidth_hz: Positive = 3.0
    """aperiodic: highest frequency [Hz]"""
    seed: Count = 0
    """aperiodic: random seed"""
    rolloff: NonNegative = 0.0
    """aperiodic: amplitudes fall as f^-rolloff"""
    path: str | None = None
    """csv: file of (t [s], value) rows, relative to the scenario"""
    prefilter_hz: Positive | None = None
    """the command through a first-order low-pass of this cutoff [Hz], started at rest on its
    first value (a smoother duty: prolong compare's prefilter)"""


class MPCSettings(Section):
    """``[mpc]``: the set-point MPC of Chapter 6."""

    horizon: Annotated[int, Field(gt=0, le=500)] = 5
    """prediction horizon p"""
    rho: NonNegative = 1.0e4
    """adaptation parameter rho (fixed)"""
    Ts: Annotated[float, Field(gt=0, le=10.0), _MAG] = 0.02
    """MPC sample time [s]"""
    hold: Literal["zoh", "foh"] | None = None
    """how Δu is applied and predicted between samples (default foh on the continuous
    plant, zoh on the discrete)"""
    cost: Literal["samples", "integrated"] = "samples"
    """state cost"""
    weights: NonNegativeStates = {}
    """Q' of (7.6): weight per state"""
    normalize: PositiveStates = {}
    """normalizing value per state (default state_max)"""


class Constraints(Section):
    """``[constraints]``: Table 7.1's limits, in the set-point's unit."""

    setpoint_max: Positive | None = None
    """|u| limit [set-point unit]"""
    du_max: Positive | None = None
    """|Δu| limit [set-point unit]"""
    rate_max: Positive | None = None
    """|Δu change per sample| limit [set-point unit]"""
    enforce_state_limits: bool = True
    """enforce state_max in the MPC (soft)"""
    state_max: PositiveStates = {}
    """|state| limit per state (soft)"""


ShortName = Annotated[str, Field(min_length=1, max_length=60)]
AmbientK = Annotated[float, Field(gt=100, le=1000), _MAG]  # a plausible ambient [K]


class PhaseTable(Section):
    """``[[mission.phases]]``: one phase of the mission (docs/hierarchy.md); its other keys
    are ``[reference]`` keys, the phase's own command (read against ``[reference]``)."""

    model_config = ConfigDict(extra="allow")

    name: ShortName
    """unique"""
    fraction: Annotated[float, Field(gt=0, le=1), _MAG]
    """of the mission time; the fractions sum to 1"""
    priority: Annotated[int, Field(ge=1, le=1000)] = 1
    """1 = highest; mission adaptation scales the largest numbers first"""
    min_scale: Annotated[float, Field(gt=0, le=1), _MAG] = 1.0
    """how far the phase's demand may be scaled"""

    @property
    def reference(self) -> dict[str, Any]:
        """The ``[reference]`` keys the phase sets (the file's vocabulary)."""
        return dict(self.model_extra or {})


class ChannelTable(Section):
    """``[[channels]]``: one actuator of the scenario's plant (docs/hierarchy.md)."""

    name: ShortName
    """unique"""
    initial_damage: Annotated[float, Field(ge=0, lt=1), _MAG] | None = None
    """life fraction L already consumed (default [prognostics] initial_damage)"""
    ambient_K: AmbientK | None = None
    """ambient temperature of this actuator [K] (default the fault's own)"""
    effectiveness: Annotated[float, Field(gt=0, le=1e6), _MAG] = 1.0
    """e_i, effect per unit set-point (normalized to sum 1)"""
    share: Annotated[float, Field(gt=0, le=1), _MAG] | None = None
    """nominal share of the command (all or none; they sum to 1; default e_i)"""
    plant: dict[str, Any] = {}
    """merged into [plant]: this actuator's own parameters (not model, mode, substeps)"""
    constraints: dict[str, Any] = {}
    """merged into [constraints]: this actuator's own limits"""


class Mission(Section):
    """``[mission]``: what the RUL must cover."""

    t_mission_h: Positive = 4700.0
    """mission time the RUL must cover [h]"""
    phases: list[PhaseTable] | None = None
    """[[mission.phases]]: name, fraction, priority, min_scale and [reference] keys"""


class Prognostics(Section):
    """``[prognostics]``: the PHM module's bounds (Chapter 5)."""

    beta: Annotated[float, Field(gt=0, lt=0.5), _MAG] = 0.025
    """type-II error; CL = 1 - 2 beta"""
    initial_damage: Annotated[float, Field(ge=0, lt=1), _MAG] = 0.0
    """life fraction L already consumed (every fault mode)"""
    driver_error_bound: UnitInterval | None = None
    """relative driver error bound e (7.12)"""
    driver_sigma: NonNegative | None = None
    """relative driver sigma: e = z(1-beta) sigma"""
    bound_rule: Literal["gain", "envelope"] = "gain"
    """gain | envelope ((5.33) as printed)"""
    estimator: Literal["particle_filter", "model"] | None = None
    """prolong mission's PHM: a particle filter over the damage and the fault's parameters
    from the sensors (an Arrhenius-thermal fault), or the model-based predictor
    dead-reckoning the damage; default the filter where it applies, else the model"""
    particles: Annotated[int, Field(ge=20, le=1_000_000)] = 1000
    """particle filter: particles"""


class DriftEntry(Section):
    """One ``[[population.drift]]`` entry: a plant parameter of the true actuator scaled by
    ``(1 + per_damage min(L, damage_cap)) (1 + per_kelvin ΔT)`` as it runs."""

    parameter: str
    """the plant parameter (a registered plant's field, a state-space entry "A[row,col]",
    "B_r[row]" or "B_v[row,col]" by signal names, a Python factory's keyword argument)"""
    per_damage: Annotated[float, Field(ge=-10, le=10), _MAG] = 0.0
    """relative change per unit damage L"""
    per_kelvin: Annotated[float, Field(ge=-10, le=10), _MAG] = 0.0
    """relative change per kelvin of the fault's mean temperature rise"""
    damage_cap: Annotated[float, Field(gt=0, le=100), _MAG] = 1.5
    """the damage beyond which it no longer changes"""


class Population(Section):
    """``[population]``: the actuators ``prolong mission`` draws."""

    gain_band: UnitInterval = 0.10
    """prolong mission (an Arrhenius-thermal fault): 95 % band of its thermal gain
    (relative) of the drawn actuators and the particle filter's prior"""
    activation_band: UnitInterval = 0.02
    """likewise, of the activation temperature (relative)"""
    tau_band: UnitInterval = 0.10
    """likewise, of the thermal time constant"""
    ambient_band_K: Annotated[float, Field(ge=0, le=100), _MAG] = 10.0
    """likewise, of the ambient temperature [K]"""
    fault_bands: dict[str, UnitInterval] = {}
    """95 % bands (relative) of further fault parameters, by field name (e.g. k_per_s of a
    power-law wear)"""
    plant_bands: Annotated[
        Literal["declared", "table_d1", "none"] | dict[str, UnitInterval],
        BeforeValidator(_plant_bands),
    ] = "declared"
    """the plant's parameters drawn from the 95 % bands the plant declares (Table D.1 for
    the X-38; "table_d1" says the same), kept nominal ("none"), or a table of relative
    bands by parameter name"""
    drift: list[DriftEntry] | None = None
    """how the true plant drifts with damage and temperature ([[population.drift]]); default
    the plant's preset (the X-38: copper R(T), k_t and k_e lost with L), else none"""
    self_heating_per_K: Annotated[float, Field(ge=0, le=1), _MAG] | None = None
    """an Arrhenius fault's heating grows by this per kelvin of rise (copper: 0.00393);
    default the plant's preset (the X-38: copper), else 0"""
    window_periods: Annotated[int, Field(gt=0, le=100)] = 2
    """reference periods in a fast window"""
    jump_fraction: Annotated[float, Field(gt=0, le=0.5), _MAG] = 0.10
    """a jump: this fraction of the life the rate leaves"""
    horizon_factor: Annotated[float, Field(ge=1, le=100), _MAG] = 3.0
    """missions run to failure or this many times the mission"""


class Sensors(Section):
    """``[sensors]``: what the loop and the PHM measure, and how badly."""

    driver_noise: NonNegative = 0.0
    """σ of the PHM's sensor of the fault's driver [driver unit]"""
    temperature: bool = False
    """a sensor of the fault's temperature (the winding's) is fitted"""
    temperature_noise_K: NonNegative = 2.0
    """σ of its samples [K]"""
    state_noise: NonNegativeStates = {}
    """σ of the loop's sensor of each state [state unit]"""
    measured: Annotated[list[str], _signals("states", listed=True)] | None = None
    """the states the loop's sensors measure (default all); the others are estimated by the
    observer (5.12)"""
    observer_speedup: Annotated[float, Field(ge=1, le=20), _MAG] = 3.0
    """the observer's poles: the model's slow ones this much faster"""
    dropout_probability: UnitInterval = 0.0
    """chance a sample of the loop's sensors is lost"""
    nan_probability: UnitInterval = 0.0
    """chance a sample of the loop's sensors reads NaN"""


class SupervisorSettings(Section):
    """``[supervisor]``: the supervisor of Fig. 4.5 and its adaptation law."""

    law: Literal["inflection", "rul_tracking", "off"] = "off"
    """inflection (7.10)-(7.11) | rul_tracking (4.18) | off"""
    period: Annotated[int, Field(gt=0, le=100_000)] | None = None
    """samples between evaluations (N of 7.10); or give window_s"""
    window_s: Positive | None = None
    """evaluation window [s]: a whole number of samples; default one period of a sine,
    else 0.5 s"""
    horizon_s: Positive | None = None
    """duty the PHM sees at each evaluation [s], >= the window; default the window (for an
    aperiodic reference: one period of its slowest component)"""
    rho0: Positive = 1.0
    """rho when reconfiguration starts"""
    rho_min: Positive = 1.0
    """Table 7.2"""
    rho_max: Positive = 1.0e5
    """Table 7.2"""
    gain: Positive = 1.0
    """gamma_rho, Table 7.2"""
    variance: NonNegative = 1.0e-2
    """sigma_w^2, Table 7.2"""
    threshold: NonNegative = 1.0e-3
    """epsilon_eta, Table 7.2"""
    factor: Positive = 1.5
    """rul_tracking: largest geometric step of rho"""
    margin: NonNegative = 0.02
    """band above the mission: rul_tracking lowers rho beyond (1 + margin) t_mission; the
    production loop gets the duty back when the unadjusted duty leaves that much"""
    patience: Annotated[int, Field(gt=0, le=10_000)] = 4
    """evaluations with the mission missed and rho not rising (> 1 %) before the Δu bounds
    widen or the tier is exhausted"""
    du_start: Annotated[float, Field(gt=0, le=1.0), _MAG] = 1.0
    """fraction of [constraints] du_max adopted when reconfiguration starts (e+ of 4.14)"""
    du_growth: Positive = 2.0
    """factor the Δu bounds widen by (> 1)"""
    phm_input: Literal["measured", "theorem_5_4"] = "measured"
    """x_m of (4.16): the measured state, or x_nominal + Δx̂ of Theorem 5.4 (5.27)"""
    seed: Count = 0
    """seed of the random step of (7.10)"""


class Safety(Section):
    """``[safety]``: the guard around the MPC."""

    max_missing: Count = 3
    """missing samples replaced by the model's prediction"""
    max_frozen: Annotated[int, Field(gt=0)] = 5
    """identical samples before a sensor counts as frozen"""
    deadline_ms: Positive | None = None
    """longest allowed MPC solve [ms] (off by default)"""


class Simulation(Section):
    """``[simulation]``: the run."""

    duration_s: Annotated[float, Field(gt=0, le=3600.0), _MAG] = 5.0
    """length of the run [s]"""
    steady_from_s: NonNegative = 1.0
    """start of the steady part for eta [s]"""


# --------------------------------------------------------------------------------- [plant]
class PlantConfig(Section):
    """``[plant]``: the keys every model has."""

    model: str = "x38_ema"
    """x38_ema | dc_motor | ball_screw | statespace | python"""
    mode: Literal["continuous", "discrete"] = "continuous"
    """plant simulation"""
    substeps: Annotated[int, Field(gt=0, le=100_000)] = 100
    """fine steps per sample (continuous)"""


class ParametricPlant(PlantConfig):
    """A registered plant whose parameters dataclass the file may override."""

    parameters: dict[str, Any] = {}
    """entries of the plant's parameters dataclass (checked by it)"""


class X38Plant(ParametricPlant):
    """The X-38 rudder EMA of Appendix D."""

    model: Literal["x38_ema"] = "x38_ema"
    """x38_ema"""


class DCMotorPlant(ParametricPlant):
    """The DC motor speed loop."""

    model: Literal["dc_motor"]
    """dc_motor"""


class BallScrewPlant(ParametricPlant):
    """The ball-screw feed axis."""

    model: Literal["ball_screw"]
    """ball_screw"""


class _Roles(PlantConfig):
    tracked: str | None = None
    """the state that follows the set-point"""
    units: dict[str, Any] = {}
    """unit per signal (text)"""
    long_names: dict[str, Any] = {}
    """long name per signal (text)"""
    plausible_range: dict[str, Any] = {}
    """[lo, hi] per state"""


class StateSpacePlant(_Roles):
    """A plant written in the scenario (its matrices are checked when it is built)."""

    model: Literal["statespace"]
    """statespace"""
    # the matrices and names are checked when the plant is built (their shapes depend on
    # each other): the builder's messages name the expected shape
    states: Any = None
    """state names (a list)"""
    A: Any = None
    """n x n matrix (a list of rows)"""
    B_r: Any = None
    """n x 1 matrix: the set-point's input"""
    B_v: Any = None
    """n x m matrix: the disturbances' inputs"""
    disturbances: Any = []
    """disturbance names"""
    setpoint: str = "r"
    """name of the set-point input"""


class PythonPlant(_Roles):
    """A plant made by a Python factory."""

    model: Literal["python"]
    """python"""
    factory: str | None = None
    """package.module:function or file.py:function"""
    parameters: dict[str, Any] = {}
    """keyword arguments of the factory"""


# --------------------------------------------------------------------------------- [fault]
class FaultConfig(Section):
    """``[fault]`` / ``[[fault]]``: the keys every fault model has."""

    model: str
    """arrhenius_thermal | power_law_wear | python"""
    name: Annotated[str, Field(min_length=1, max_length=60)] | None = None
    """name of the mode"""
    driver: str | None = None
    """the state that drives the fault"""
    hazard: list[Any] | None = None
    """[H_lb, H_ub] of the damage"""


class ArrheniusFault(FaultConfig):
    """An Arrhenius-thermal fault (a thermal state, an Arrhenius rate)."""

    model: Literal["arrhenius_thermal"]
    """arrhenius_thermal"""
    preset: Literal["dissertation_table_7_3", "as_printed", "as_printed_seconds"] | None = None
    """winding preset of App. E"""
    insulation_class: str | None = None
    """IEC 60085 thermal class (Y, A, E, B, F, H, N, R)"""
    life_h: Positive = 20_000.0
    """life at the class temperature [h]"""
    halving_K: Positive = 10.0
    """temperature rise that halves the life [K]"""
    tau_s: Positive | None = None
    """thermal time constant [s]"""
    gain_K_per_unit2: Positive | None = None
    """temperature rise per unit mean square driver [K/unit^2]"""
    activation_K: Positive | None = None
    """activation temperature E_a/k_B [K]"""
    c0_s: Positive | None = None
    """Arrhenius life constant [s]"""
    ambient_K: AmbientK = 300.0
    """ambient temperature [K]"""


class PowerLawFault(FaultConfig):
    """Wear under load, ``dL/dt = k |d|^m``."""

    model: Literal["power_law_wear"]
    """power_law_wear"""
    k_per_s: Positive | None = None
    """rate constant [1/(s unit^m)]"""
    rated_driver: Positive | None = None
    """driver of the rating [unit]"""
    rated_life_h: Positive | None = None
    """life at the rated driver [h]"""
    exponent: Annotated[float, Field(gt=0, le=20), _MAG] = 3.0
    """m of |d|^m (ISO 281: 3 for ball bearings)"""


class PythonFault(FaultConfig):
    """A fault model from a Python factory (or a NASA ProgPy model)."""

    model: Literal["python"]
    """python"""
    factory: str | None = None
    """package.module:function or file.py:function"""
    parameters: dict[str, Any] | None = None
    """keyword arguments of the factory"""
    input: str | None = None
    """ProgPy: the input the driver feeds"""
    event: str | None = None
    """ProgPy: the event whose state is 1 - L"""
    other_inputs: dict[str, Number] | None = None
    """ProgPy: a constant for each of the model's other inputs (every one must be given)"""


#: the fault models by ``[fault] model``
FAULT_MODELS: dict[str, type[FaultConfig]] = {
    "arrhenius_thermal": ArrheniusFault,
    "power_law_wear": PowerLawFault,
    "python": PythonFault,
}
Fault = Annotated[ArrheniusFault | PowerLawFault | PythonFault, Field(discriminator="model")]


Plant = Annotated[
    X38Plant | DCMotorPlant | BallScrewPlant | StateSpacePlant | PythonPlant,
    Field(discriminator="model"),
]
Load = dict[str, Number]  # [load]: one constant per disturbance of the plant


class ScenarioConfig(BaseModel):
    """Every section of a scenario, typed, the defaults filled in, in the plant's units.

    Attributes
    ----------
    plant : PlantConfig
        One of :class:`X38Plant`, :class:`DCMotorPlant`, :class:`BallScrewPlant`,
        :class:`StateSpacePlant`, :class:`PythonPlant` (``[plant] model`` says which).
    load : dict
        ``[load]``: the constant value of each disturbance, in its unit.
    reference, mpc, constraints, mission, prognostics, population, sensors, supervisor, \
safety, simulation : Section
        The other sections.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")
    _signals: dict[str, tuple[str, ...]] = PrivateAttr(default_factory=dict)

    plant: Plant
    reference: ReferenceConfig
    load: Load
    mpc: MPCSettings
    constraints: Constraints
    mission: Mission
    prognostics: Prognostics
    population: Population
    sensors: Sensors
    supervisor: SupervisorSettings
    safety: Safety
    simulation: Simulation

    @property
    def hold(self) -> str:
        """``[mpc] hold``; by default ``foh`` on the continuous plant, ``zoh`` on the
        discrete."""
        if self.mpc.hold is not None:
            return self.mpc.hold
        return "foh" if self.plant.mode == "continuous" else "zoh"

    @classmethod
    def of(cls, signals: Mapping[str, Sequence[str]], **sections: Any) -> ScenarioConfig:
        """The configuration of validated ``sections`` on a plant with these ``signals``
        (``{"states": ..., "disturbances": ...}``), the cross-checks passed
        (:func:`cross_checks`)."""
        out = cls(**sections)
        out._signals = {k: tuple(v) for k, v in signals.items()}
        cross_checks(out)
        return out

    @property
    def signals(self) -> Mapping[str, tuple[str, ...]]:
        """The plant's signal names the sub-tables are checked against."""
        return self._signals

    def replace(self, **sections: Any) -> ScenarioConfig:
        """A copy with the given keys of the given sections changed (``replace(mpc={"rho":
        10.0})``), checked as a file's would be: each key, the sub-tables' names against
        the plant's signals, the cross-checks (:func:`cross_checks`).

        Raises
        ------
        ConfigError
            A section that does not exist, changes that are not a mapping of keys, a key
            or a combination the reader would refuse.
        """
        update: dict[str, Any] = {}
        for name, changes in sections.items():
            if name == "plant" or (
                name == "mission" and isinstance(changes, Mapping) and "phases" in changes
            ):
                what = "[plant]" if name == "plant" else "[mission] phases"
                raise ConfigError(
                    f"replace cannot change {what}: the system (and the tiers) are built from "
                    "it when the scenario is read; change the file or dict and read it again"
                )
            if name not in type(self).model_fields:
                raise ConfigError(
                    f"no section [{name}]; sections: {', '.join(type(self).model_fields)}"
                )
            if not isinstance(changes, Mapping):
                raise ConfigError(
                    f"replace({name}=...) takes a mapping of keys to values; got {changes!r:.60}"
                )
            current = getattr(self, name)
            if isinstance(current, Section):
                data = {**current.model_dump(), **changes}
                update[name] = read_section(name, type(current), data, context=self._signals)
            else:  # [load]
                dist = self._signals.get("disturbances", tuple(current))
                update[name] = read_load({**current, **changes}, dist, {})
        out = self.model_copy(update=update)
        cross_checks(out)
        return out


def _require(value: Any, section: str, key: str, model: str, why: str) -> None:
    if value is None:
        raise ConfigError(
            f"{where(section, key, with_value=False)}: required for plant model {model!r} ({why})"
        )


def cross_checks(c: ScenarioConfig) -> None:
    """What no single key decides: durations, bounds in order, keys given together; a
    one-line ConfigError naming the key otherwise."""
    model = c.plant.model
    sim, sup, ref, prog, Ts = c.simulation, c.supervisor, c.reference, c.prognostics, c.mpc.Ts
    if sim.steady_from_s >= sim.duration_s:
        raise ConfigError(
            f"scenario key [simulation] steady_from_s = {sim.steady_from_s!r}: must be "
            f"shorter than duration_s = {sim.duration_s!r}"
        )
    if sim.duration_s < Ts:
        raise ConfigError(
            f"scenario key [simulation] duration_s = {sim.duration_s!r}: shorter than one "
            f"sample Ts = {Ts!r}"
        )
    if sup.law != "off" and not sup.rho_min < sup.rho_max:
        raise ConfigError(
            f"scenario key [supervisor] rho_max = {sup.rho_max!r}: must exceed "
            f"rho_min = {sup.rho_min!r}"
        )
    if ref.kind == "csv" and not ref.path:
        raise ConfigError("scenario key [reference] path: required when kind = 'csv'")
    if ref.kind in ("sine", "aperiodic"):
        _require(ref.amplitude, "reference", "amplitude", model, "in the set-point's unit")
    if ref.kind == "ramp":
        _require(ref.slope, "reference", "slope", model, "in the set-point's unit per second")
    for key in ("setpoint_max", "du_max", "rate_max"):
        why = "Table 7.1's limits, in the set-point's unit"
        _require(getattr(c.constraints, key), "constraints", key, model, why)
    if prog.driver_error_bound is not None and prog.driver_sigma is not None:
        raise ConfigError(
            "scenario key [prognostics] driver_sigma: give driver_error_bound or driver_sigma, "
            "not both"
        )
    if prog.driver_sigma is not None:
        from scipy.stats import norm

        e = float(norm.ppf(1.0 - prog.beta)) * prog.driver_sigma
        if not e < 1.0:
            raise ConfigError(
                f"{where('prognostics', 'driver_sigma', prog.driver_sigma)}: with beta = "
                f"{prog.beta!r} the error bound z(1 - beta) sigma = {e:.3g} is not below 1"
            )
    _supervisor_checks(c)


def _supervisor_checks(c: ScenarioConfig) -> None:
    sup, Ts = c.supervisor, c.mpc.Ts
    if sup.period is not None and sup.window_s is not None:
        raise ConfigError(
            "scenario key [supervisor] window_s: give window_s (seconds) or period (samples), "
            "not both"
        )
    if sup.window_s is not None:
        n = sup.window_s / Ts
        if round(n) < 1 or abs(n - round(n)) > 1e-6 * max(1.0, n):
            raise ConfigError(
                f"{where('supervisor', 'window_s', sup.window_s)}: must be a whole number "
                f"of samples Ts = {Ts!r} ({n:.4g} here)"
            )
        if round(n) > 100_000:
            raise ConfigError(
                f"{where('supervisor', 'window_s', sup.window_s)}: at most 100,000 samples"
            )
    if sup.horizon_s is not None:
        n = sup.horizon_s / Ts
        if abs(n - round(n)) > 1e-6 * max(1.0, n) or round(n) > 10_000_000:
            raise ConfigError(
                f"{where('supervisor', 'horizon_s', sup.horizon_s)}: must be a whole number "
                f"of samples Ts = {Ts!r} ({n:.4g} here), at most 1e7"
            )
        window = window_samples(c)
        if round(n) < window:
            raise ConfigError(
                f"{where('supervisor', 'horizon_s', sup.horizon_s)}: must be at least the "
                f"evaluation window ({window} samples, {window * Ts:g} s)"
            )
    if sup.law == "rul_tracking" and not sup.factor > 1.0:
        raise ConfigError(
            f"{where('supervisor', 'factor', sup.factor)}: must be > 1 (the geometric step)"
        )
    if not 1.05 <= sup.du_growth < 1e6:
        raise ConfigError(
            f"{where('supervisor', 'du_growth', sup.du_growth)}: must lie in [1.05, 1e6) "
            "(the bounds widen by it)"
        )
    if not sup.rho_min <= sup.rho0 <= sup.rho_max:
        raise ConfigError(
            f"{where('supervisor', 'rho0', sup.rho0)}: must lie in [rho_min, rho_max] = "
            f"[{sup.rho_min:g}, {sup.rho_max:g}]"
        )
    if sup.law == "rul_tracking" and sup.margin < 1e-3:
        raise ConfigError(
            f"{where('supervisor', 'margin', sup.margin)}: rul_tracking needs a band above "
            "the mission of at least 1e-3 (with none it cannot hold still)"
        )
    if sup.law == "rul_tracking" and sup.factor > 1e3:
        raise ConfigError(f"{where('supervisor', 'factor', sup.factor)}: at most 1e3")


DEFAULT_WINDOW_S = 0.5  # the supervisor's window for a reference without a period [s]


def window_samples(c: ScenarioConfig) -> int:
    """The supervisor's evaluation window in samples: ``[supervisor] window_s`` or
    ``period``; by default one period of a sine reference (the duty the PHM takes as
    repeating; 25 samples for the X-38 case), else :data:`DEFAULT_WINDOW_S`."""
    sup, Ts, ref = c.supervisor, c.mpc.Ts, c.reference
    if sup.window_s is not None:
        return round(sup.window_s / Ts)
    if sup.period is not None:
        return int(sup.period)
    if ref.kind == "sine":
        return max(1, round(1.0 / (ref.frequency_hz * Ts)))
    return max(1, round(DEFAULT_WINDOW_S / Ts))


#: the sections of :class:`ScenarioConfig` with a fixed set of keys, by name
SECTIONS: dict[str, type[Section]] = {
    "reference": ReferenceConfig,
    "mpc": MPCSettings,
    "constraints": Constraints,
    "mission": Mission,
    "prognostics": Prognostics,
    "population": Population,
    "sensors": Sensors,
    "supervisor": SupervisorSettings,
    "safety": Safety,
    "simulation": Simulation,
}


# -------------------------------------------------------------------------------- reading
def read_section(
    section: str,
    model: type[Section],
    data: Mapping[str, Any],
    *,
    context: Mapping[str, Sequence[str]] | None = None,
    known: Sequence[str] = (),
    unknown_context: str = "",
) -> Any:
    """``model`` validated from ``data``, the section ``[section]`` of a scenario.

    Parameters
    ----------
    section : str
        The section's name, for messages.
    model : type
        The section's model.
    data : mapping
        Its keys as the file gives them.
    context : mapping, optional
        The plant's signal names: ``{"states": (...), "disturbances": (...)}``.
    known : sequence of str
        Further keys the section knows (a plant's aliases), listed for an unknown key.
    unknown_context : str
        Added to an unknown key's message (`` for model 'dc_motor'``).

    Returns
    -------
    Section
        The validated model.

    Raises
    ------
    ConfigError
        One line naming the first bad key and its value.
    """
    try:
        return model.model_validate(dict(data), context=dict(context or {}))
    except ValidationError as exc:
        err = exc.errors()[0]
        raise ConfigError(_message(section, model, err, data, known, unknown_context)) from None


def _message(
    section: str,
    model: type[Section],
    err: ErrorDetails,
    data: Mapping[str, Any],
    known: Sequence[str],
    unknown_context: str,
) -> str:
    loc, kind, value = err["loc"], err["type"], err["input"]
    key = str(loc[0]) if loc else ""
    sub = _entry_model(model, key)
    if len(loc) > 2 and isinstance(loc[1], int) and sub is not None:  # a table of a list
        entries = data.get(key)
        entry = entries[loc[1]] if isinstance(entries, list) and loc[1] < len(entries) else {}
        label = f"{section}.{key} #{loc[1] + 1}"  # counted from 1, as [[channels]] are
        if kind == "missing":
            return f"scenario key [{label}] {loc[2]}: required"
        inner: ErrorDetails = {**err, "loc": loc[2:]}
        return _message(label, sub, inner,
                        entry if isinstance(entry, dict) else {}, (), "")  # fmt: skip
    if kind == "missing":
        return f"{where(section, key, with_value=False)}: required"
    if kind == "extra_forbidden":
        names = [*model.model_fields, *(k for k in known if k not in model.model_fields)]
        return str(unknown_key(section, key, value, names, unknown_context))
    ctx = err.get("ctx") or {}
    if kind == "signal" and ctx.get("listed"):
        return f"{where(section, key, ctx['value'])}: {err['msg']}"
    if kind == "signal":
        return f"{where(f'{section}.{key}', str(ctx['name']), ctx['value'])}: {err['msg']}"
    if len(loc) > 1 and isinstance(loc[1], int):  # an entry of a list
        entry = _TEXTS.get(kind, str(err["msg"]))
        return f"{where(section, key, data.get(key))}: entry {loc[1]}: {entry}"
    if len(loc) > 1:  # an entry of a sub-table
        label, name = f"{section}.{key}", str(loc[1])
    else:
        label, name = section, key
    text = _TEXTS.get(kind)
    if kind in _BOUNDS:
        text = _bounds(model, loc, ctx)
    elif kind == "literal_error":
        text = "must be one of " + str(ctx.get("expected", "")).replace(" or ", ", ")
    elif kind == "float_type" and isinstance(value, int) and not isinstance(value, bool):
        text = "must be finite"  # an integer beyond any float
    elif kind in ("too_short", "too_long"):
        n = ctx.get("min_length" if kind == "too_short" else "max_length")
        text = "must not be empty" if kind == "too_short" and n == 1 else f"expected {n} entries"
        if kind == "too_long" and n != ctx.get("min_length"):
            text = f"at most {n} entries"
    elif kind == "dict_type":
        text = f"expected a table [{section}.{key}]"
    elif text is None:
        text = str(err["msg"])
    return f"{where(label, name, value)}: {text}"


def _entry_model(model: type[Section], key: str) -> type[Section] | None:
    """The model of the tables ``[[section.key]]`` holds (``list[DriftEntry]``), if any."""
    field = model.model_fields.get(key)
    stack = [field.annotation] if field is not None else []
    while stack:
        t = stack.pop()
        if isinstance(t, type) and issubclass(t, Section):
            return t
        stack.extend(typing.get_args(t))
    return None


_TEXTS = {
    "float_type": "expected a number",
    "finite_number": "must be finite",
    "int_type": "expected an integer",
    "string_type": "expected a str",
    "bool_type": "expected a bool",
    "list_type": "expected a list",
    "missing": "required",
    "string_too_short": "must not be empty",
    "string_too_long": "at most 60 characters",
    "model_type": "expected a table",
}
_BOUNDS = ("greater_than", "greater_than_equal", "less_than", "less_than_equal")


def _bounds(model: type[Section], loc: tuple[int | str, ...], ctx: Mapping[str, Any]) -> str:
    field = model.model_fields.get(str(loc[0])) if len(loc) == 1 else None
    if field is None:
        return _bound_text((), ctx)
    return _bound_text([*field.metadata, *_metadata(field.annotation)], ctx)


def _metadata(annotation: Any) -> list[Any]:
    """The constraints inside ``annotation`` (``Annotated[float, ...] | None``, say)."""
    if typing.get_origin(annotation) is Annotated:
        return [*annotation.__metadata__, *_metadata(typing.get_args(annotation)[0])]
    return [m for a in typing.get_args(annotation) for m in _metadata(a)]


def _bound_text(metadata: Sequence[Any], ctx: Mapping[str, Any]) -> str:
    """ "must lie in (0, 500]" from a field's two bounds; "must be > 0" from the failed one."""
    lo = hi = None
    flat: list[Any] = []
    for m in metadata:  # Field(gt=..., le=...) arrives as its annotated_types constraints
        flat.extend(getattr(m, "metadata", None) or [m])
    for m in flat:
        if isinstance(m, annotated_types.Gt):
            lo = f"({m.gt:g}"
        elif isinstance(m, annotated_types.Ge):
            lo = f"[{m.ge:g}"
        elif isinstance(m, annotated_types.Lt):
            hi = f"{m.lt:g})"
        elif isinstance(m, annotated_types.Le):
            hi = f"{m.le:g}]"
    if lo is not None and hi is not None:
        return f"must lie in {lo}, {hi}"
    sign = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}
    for k, s in sign.items():
        if k in ctx:
            return f"must be {s} {ctx[k]:g}"
    return "out of range"


# ------------------------------------------------------------------- the keys, described
def describe(model: type[BaseModel], skip: Sequence[str] = ()) -> dict[str, Key | Table]:
    """The keys of ``model`` (a section) as :class:`~prolong.app.schema.Key` (a scalar:
    its type, default and meaning) or :class:`~prolong.app.schema.Table` (a sub-table of
    the plant's states), for the generated reference and the bad-input corpus; the fields
    in ``skip`` left out."""
    out: dict[str, Key | Table] = {}
    for name, f in model.model_fields.items():
        if name in skip:
            continue
        doc = " ".join((f.description or "").split())
        kind = toml_kind(f.annotation)
        if kind is dict and any(m is t for m in f.metadata for t in _TABLES):
            out[name] = Table("states", doc=doc)
            continue
        default = None if f.is_required() else f.default
        out[name] = Key(kind, default, None, doc)
    return out


def toml_kind(annotation: Any) -> type:
    """The TOML type of a field: float, int, str, bool, list or dict."""
    origin = typing.get_origin(annotation)
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if origin is Literal:
        return str
    if origin is Annotated or (origin is not None and origin not in (dict, list) and args):
        return toml_kind(args[0])  # Annotated[X, ...] or X | None
    if origin in (dict, list):
        return dict if origin is dict else list
    return annotation if annotation in (float, int, str, bool) else object


def read_value(section: str, key: str, kind: Any, value: Any) -> Any:
    """One value of the annotated type ``kind`` (``Positive``, ``Number``, ...), checked as
    a section's field would be; a one-line ConfigError naming ``[section] key`` else."""
    adapter = _adapter(kind)
    try:
        return adapter.validate_python(value)
    except ValidationError as exc:
        err = exc.errors()[0]
        text = _TEXTS.get(err["type"], str(err["msg"]))
        if err["type"] in _BOUNDS:
            text = _bound_text(typing.get_args(kind)[1:], err.get("ctx") or {})
        elif err["type"] == "float_type" and isinstance(value, int) and not isinstance(value, bool):
            text = "must be finite"
        raise ConfigError(f"{where(section, key, value)}: {text}") from None


@functools.cache
def _adapter(kind: Any) -> TypeAdapter[Any]:
    return TypeAdapter(kind, config=ConfigDict(strict=True, allow_inf_nan=False))


def read_load(
    data: Mapping[str, Any],
    disturbances: Sequence[str],
    defaults: Mapping[str, float],
    known: Sequence[str] = (),
) -> dict[str, float]:
    """``[load]``: a number per disturbance of the plant (``defaults``, else 0, for the
    others); ``known``: further keys it accepts (a plant's aliases), for the message."""
    out: dict[str, float] = {}
    for key, value in data.items():
        if key not in disturbances:
            raise unknown_key("load", key, value, [*disturbances, *known])
        out[key] = read_value("load", key, Number, value)
    return {n: out.get(n, float(defaults.get(n, 0.0))) for n in disturbances}


def scenario_json_schema() -> dict[str, Any]:
    """The JSON Schema of a scenario file (Draft 2020-12), generated from the models.

    Sub-tables keyed by the plant's signals accept any name here; the reader checks the
    names against the plant, and a phase's ``[reference]`` keys against ``[reference]``.
    """
    schema = ScenarioConfig.model_json_schema(mode="validation")
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "prolong scenario"
    schema["required"] = []  # every section has defaults
    props = schema["properties"]
    for name in props:
        props[name].pop("title", None)
    fault = TypeAdapter(Fault).json_schema(ref_template="#/$defs/{model}")
    schema["$defs"].update(fault.pop("$defs", {}))
    props["fault"] = {
        "description": "[fault] (one mode) or [[fault]] (several modes)",
        "anyOf": [fault, {"type": "array", "items": fault, "minItems": 1}],
    }
    channel = TypeAdapter(ChannelTable).json_schema(ref_template="#/$defs/{model}")
    channel.pop("title", None)
    schema["$defs"]["ChannelTable"] = channel
    props["channels"] = {
        "description": "[[channels]]: the redundant actuators of the tiers",
        "type": "array",
        "items": {"$ref": "#/$defs/ChannelTable"},
        "minItems": 1,
    }
    return schema
