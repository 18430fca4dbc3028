"""The X-38 rudder electro-mechanical actuator (EMA), Appendix D.

Units follow the dissertation and are used nowhere else in prolong: lengths in
inches, torques in in*lbf, inertias in in*lbf*s^2, angles in radians, currents in
amperes, voltages in volts. The plant is the motor with its production
controller (current, speed and position loops with gains k1..k5) already closed;
its input is the position set-point ``theta_ref`` [rad] and its disturbance the
load torque ``T_load`` [in*lbf].

State vector (Appendix D.1): ``x = [i_m, theta_m, omega_m, theta_l, omega_l]``
(motor current [A], motor position [rad], motor speed [rad/s], load position [rad],
load speed [rad/s]).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, Literal

import numpy as np

from prolong._validation import FloatArray, check_positive
from prolong.errors import ConfigError
from prolong.prognostics.faults import ArrheniusThermal
from prolong.prognostics.hazard import HazardZone
from prolong.prognostics.phm import DISSERTATION_CURRENT_SIGMA, FaultPHM
from prolong.prognostics.winding import WindingInsulationModel
from prolong.systems.linear import LinearPlant, PlantStack
from prolong.systems.roles import DisplayUnit, PlantRoles, System

__all__ = [
    "COPPER_PER_K",
    "EMA_PLAUSIBLE_RANGE",
    "EMA_STATE_NAMES",
    "KT_LOSS",
    "EMAParameterBatch",
    "EMAParameters",
    "ema_drift",
    "ema_from_parameters",
    "ema_matrices",
    "ema_phm",
    "ema_plant",
    "ema_system",
    "sample_parameters",
]

EMA_STATE_NAMES = ("i_m", "theta_m", "omega_m", "theta_l", "omega_l")
EMA_STATE_UNITS = ("A", "rad", "rad/s", "rad", "rad/s")
# Measurements outside these ranges are sensor faults, not states of the EMA (ten times the
# current limit of Table 7.1, several turns of the motor, ...), in the units above.
EMA_PLAUSIBLE_RANGE = (
    np.array([-200.0, -50.0, -1.0e4, -5.0, -1.0e3]),
    np.array([200.0, 50.0, 1.0e4, 5.0, 1.0e3]),
)


def _p(value: float, unit: str, description: str, uncertainty: float = 0.0) -> float:
    return field(
        default=value,
        metadata={"unit": unit, "description": description, "uncertainty": uncertainty},
    )


@dataclass(frozen=True, kw_only=True)
class EMAParameters:
    """Table D.1: modeling parameters of the X-38 rudder EMA.

    Every field carries, in its metadata, its ``unit``, a ``description`` and its
    relative 95% ``uncertainty`` (0.10 for +-10%; 0 where Table D.1 gives none).

    Attributes
    ----------
    b_l : float
        Load damping [in*lbf/(rad/s)] (+-10 %).
    b_m : float
        Motor damping [in*lbf/(rad/s)] (+-10 %).
    k_cs : float
        Coupling stiffness [in*lbf/rad].
    k_e : float
        Back-emf coefficient [V/(rad/s)] (+-5 %).
    k_l : float
        Load stiffness [in*lbf/rad] (may be 0).
    k1 : float
        Controller gain 1 [V/V].
    k2 : float
        Controller gain 2, current feedback [V/A].
    k3 : float
        Controller gain 3, speed feedback [V/(rad/s)].
    k4 : float
        Controller gain 4, position loop [1/s].
    k5 : float
        Controller gain 5, gear-ratio feed-forward [rad/rad].
    k_t : float
        Motor torque coefficient [in*lbf/A] (+-5 %).
    J_l : float
        Load inertia [in*lbf*s^2] (+-20 %).
    J_m : float
        Motor inertia [in*lbf*s^2] (+-20 %).
    L_tt : float
        Turn-to-turn inductance [H] (+-5 %).
    N_cl : float
        Load coupling [-].
    N_cm : float
        Motor coupling, the gear ratio [-].
    R_tt : float
        Turn-to-turn resistance [ohm] (+-5 %).

    Raises
    ------
    ConfigError
        If a parameter is not finite and positive (``k_l`` may be 0).

    Examples
    --------
    >>> p = EMAParameters()
    >>> p.N_cm, EMAParameters.unit("J_l"), EMAParameters.uncertainty("J_l")
    (8.0, 'in*lbf*s^2', 0.2)
    """

    b_l: float = _p(1.00, "in*lbf/(rad/s)", "load damping", 0.10)
    b_m: float = _p(4.60e-2, "in*lbf/(rad/s)", "motor damping", 0.10)
    k_cs: float = _p(4.00e5, "in*lbf/rad", "coupling stiffness")
    k_e: float = _p(1.25e-1, "V/(rad/s)", "back-emf coefficient", 0.05)
    k_l: float = _p(0.00, "in*lbf/rad", "load stiffness")
    k1: float = _p(1.23e3, "V/V", "controller gain 1")
    k2: float = _p(7.54e-2, "V/A", "controller gain 2 (current feedback)")
    k3: float = _p(1.53e-1, "V/(rad/s)", "controller gain 3 (speed feedback)")
    k4: float = _p(6.87e1, "1/s", "controller gain 4 (position loop)")
    k5: float = _p(8.00, "rad/rad", "controller gain 5 (gear-ratio feed-forward)")
    k_t: float = _p(8.27e-1, "in*lbf/A", "motor torque coefficient", 0.05)
    J_l: float = _p(2.00e-2, "in*lbf*s^2", "load inertia", 0.20)
    J_m: float = _p(1.60e-3, "in*lbf*s^2", "motor inertia", 0.20)
    L_tt: float = _p(3.97e-4, "H", "turn-to-turn inductance", 0.05)
    N_cl: float = _p(1.00, "-", "load coupling")
    N_cm: float = _p(8.00, "-", "motor coupling (gear ratio)")
    R_tt: float = _p(3.78e-1, "ohm", "turn-to-turn resistance", 0.05)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            check_positive(f"EMAParameters.{f.name}", value, allow_zero=(f.name == "k_l"))

    @staticmethod
    def uncertain_fields() -> tuple[str, ...]:
        """Names of the parameters with a 95% uncertainty in Table D.1."""
        return tuple(f.name for f in fields(EMAParameters) if f.metadata["uncertainty"] > 0)

    @staticmethod
    def unit(name: str) -> str:
        """Unit of parameter ``name``."""
        return str(_field(name).metadata["unit"])

    @staticmethod
    def uncertainty(name: str) -> float:
        """Relative 95% uncertainty of parameter ``name`` (0 when none is given)."""
        return float(_field(name).metadata["uncertainty"])


def _field(name: str):  # type: ignore[no-untyped-def]
    for f in fields(EMAParameters):
        if f.name == name:
            return f
    raise ConfigError(f"EMAParameters has no parameter {name!r}")


@dataclass(frozen=True, eq=False)
class EMAParameterBatch:
    """S parameter sets of the EMA, one row each (drawn by :func:`sample_parameters`).

    ``values[s, j]`` is parameter ``names[j]`` of set ``s``.

    Attributes
    ----------
    names : tuple of str
        The parameters' names, the fields of :class:`EMAParameters` (units there).
    values : ndarray, shape (S, n_params)
        One parameter set per row, in the units of :class:`EMAParameters`.

    Examples
    --------
    >>> batch = sample_parameters(np.random.default_rng(0), 3)
    >>> batch.size, batch.values.shape, batch.at(0).k_cs
    (3, (3, 17), 400000.0)
    """

    names: tuple[str, ...]
    values: FloatArray  # shape (S, n_params)

    @property
    def size(self) -> int:
        """Number of parameter sets S."""
        return int(self.values.shape[0])

    def column(self, name: str) -> FloatArray:
        """Values of parameter ``name`` over the batch, shape (S,)."""
        try:
            return np.asarray(self.values[:, self.names.index(name)])
        except ValueError:
            raise ConfigError(f"EMAParameters has no parameter {name!r}") from None

    def at(self, index: int) -> EMAParameters:
        """Parameter set ``index`` as an :class:`EMAParameters`."""
        row = self.values[index]
        return EMAParameters(**{n: float(v) for n, v in zip(self.names, row, strict=True)})

    def stack(self) -> PlantStack:
        """The batch's matrices (D.1) stacked for the batched closed loop.

        Raises
        ------
        ConfigError
            A parameter that is not finite, or not positive (``k_l`` may be 0).
        """
        vals = np.asarray(self.values, dtype=float)
        k_l = [i for i, n in enumerate(self.names) if n == "k_l"]
        others = np.delete(vals, k_l, axis=1)
        if not (np.all(np.isfinite(vals)) and np.all(others > 0) and np.all(vals[:, k_l] >= 0)):
            raise ConfigError(
                "every EMA parameter of the batch must be finite and positive (k_l >= 0)"
            )
        A, B_r, B_v = ema_matrices(self)
        return PlantStack(A, B_r, B_v, EMA_STATE_NAMES)


def ema_matrices(
    p: EMAParameters | EMAParameterBatch,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Matrices ``(A_m, B_m,r, B_m,v)`` of Eq. (D.1) with coefficients (D.2).

    Parameters
    ----------
    p : EMAParameters or EMAParameterBatch
        One parameter set, or S sets drawn by :func:`sample_parameters` (then the
        result has a leading axis S: ``(S, 5, 5)``, ``(S, 5, 1)``, ``(S, 5, 1)``).

    Returns
    -------
    A_m : ndarray, shape (5, 5) or (S, 5, 5)
        State matrix for ``x = [i_m, theta_m, omega_m, theta_l, omega_l]`` (units [A],
        [rad], [rad/s], [rad], [rad/s]).
    B_mr : ndarray, shape (5, 1) or (S, 5, 1)
        Input matrix of the position set-point ``theta_ref`` [rad].
    B_mv : ndarray, shape (5, 1) or (S, 5, 1)
        Input matrix of the load torque ``T_load`` [in*lbf].

    Examples
    --------
    >>> A, B_r, B_v = ema_matrices(EMAParameters())
    >>> A.shape, f"{A[0, 0]:.4g}", f"{B_r[0, 0]:.4g}", float(B_v[4, 0])
    ((5, 5), '-2.346e+05', '2.605e+08', -50.0)
    """
    g = (lambda n: getattr(p, n)) if isinstance(p, EMAParameters) else p.column
    L, k1, k3, k4 = g("L_tt"), g("k1"), g("k3"), g("k4")
    J_m, J_l, k_cs, N_cl, N_cm = g("J_m"), g("J_l"), g("k_cs"), g("N_cl"), g("N_cm")
    a11 = -(g("R_tt") + k1 * g("k2")) / L
    a12 = -k1 * k3 * k4 / L
    a13 = -(g("k_e") + k1 * k3) / L
    a31 = g("k_t") / J_m
    a32 = -k_cs / N_cm**2 / J_m
    a33 = -g("b_m") / J_m
    a34 = k_cs * N_cl / N_cm / J_m
    a52 = k_cs * N_cl / N_cm / J_l
    a54 = -(g("k_l") + k_cs * N_cl**2) / J_l
    a55 = -g("b_l") / J_l
    b_r1 = k1 * k3 * k4 * g("k5") / L
    b_v5 = -1.0 / J_l
    shape = np.shape(a11)
    A = np.zeros((*shape, 5, 5))
    A[..., 0, 0], A[..., 0, 1], A[..., 0, 2] = a11, a12, a13
    A[..., 1, 2] = 1.0
    A[..., 2, 0], A[..., 2, 1], A[..., 2, 2], A[..., 2, 3] = a31, a32, a33, a34
    A[..., 3, 4] = 1.0
    A[..., 4, 1], A[..., 4, 3], A[..., 4, 4] = a52, a54, a55
    B_r = np.zeros((*shape, 5, 1))
    B_r[..., 0, 0] = b_r1
    B_v = np.zeros((*shape, 5, 1))
    B_v[..., 4, 0] = b_v5
    return A, B_r, B_v


def ema_plant(p: EMAParameters | None = None) -> LinearPlant:
    """The EMA as a :class:`LinearPlant` (Eq. D.1): C_m = I_5, D_m,v = 0.

    Inputs: ``theta_ref`` [rad] (reference) and ``T_load`` [in*lbf] (disturbance);
    outputs: the five states (every state is measured, as §7.5 assumes).

    Parameters
    ----------
    p : EMAParameters, optional
        Table D.1's parameters (the nominal ones when omitted).

    Returns
    -------
    LinearPlant
        The closed production loop of the EMA, states :data:`EMA_STATE_NAMES`.

    Examples
    --------
    >>> plant = ema_plant()
    >>> plant.state_names, plant.is_stable()
    (('i_m', 'theta_m', 'omega_m', 'theta_l', 'omega_l'), True)
    >>> np.round(plant.steady_state([0.1], [0.0]), 6) + 0.0
    array([0. , 0.8, 0. , 0.1, 0. ])
    """
    A, B_r, B_v = ema_matrices(p or EMAParameters())
    return LinearPlant(
        A=A,
        B_r=B_r,
        B_v=B_v,
        C=np.eye(5),
        D_v=np.zeros((5, 1)),
        state_names=EMA_STATE_NAMES,
        reference_names=("theta_ref",),
        disturbance_names=("T_load",),
        output_names=EMA_STATE_NAMES,
    )


EMA_LONG_NAMES = {
    "i_m": "motor current",
    "theta_m": "motor position",
    "omega_m": "motor speed",
    "theta_l": "load (rudder) position",
    "omega_l": "load speed",
    "theta_ref": "position set-point",
    "T_load": "load torque",
}


def ema_system(p: EMAParameters | None = None) -> System:
    """The EMA with its roles: ``theta_l`` follows the set-point, units as above, the
    plausible measurement range :data:`EMA_PLAUSIBLE_RANGE`, radians shown in degrees."""
    lo, hi = EMA_PLAUSIBLE_RANGE
    units = dict(zip(EMA_STATE_NAMES, EMA_STATE_UNITS, strict=True))
    units.update(theta_ref="rad", T_load="in*lbf")
    return System(
        name="x38_ema",
        plant=ema_plant(p),
        roles=PlantRoles(
            tracked="theta_l",
            units=units,
            long_names=EMA_LONG_NAMES,
            plausible_range={
                n: (float(a), float(b)) for n, a, b in zip(EMA_STATE_NAMES, lo, hi, strict=True)
            },
            display={
                "rad": DisplayUnit("deg", 180.0 / math.pi),
                "rad/s": DisplayUnit("deg/s", 180.0 / math.pi),
            },
        ),
        description="X-38 rudder electro-mechanical actuator (Appendix D, Table D.1)",
    )


def sample_parameters(
    rng: np.random.Generator,
    size: int,
    *,
    distribution: Literal["gaussian", "uniform"] = "gaussian",
    truncate: bool = True,
    nominal: EMAParameters | None = None,
) -> EMAParameterBatch:
    """Draw ``size`` perturbed parameter sets within Table D.1's 95% uncertainty.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of randomness (no global state is used).
    size : int
        Number of parameter sets S.
    distribution : {"gaussian", "uniform"}
        ``gaussian``: each uncertain parameter is normal around its nominal value
        with the 95% band as 1.96 standard deviations. ``uniform``: uniform over the band.
    truncate : bool
        For ``gaussian``, redraw the ~5% of values that fall outside the band, so every
        set lies inside it (default). ``False`` keeps the untruncated normal.
    nominal : EMAParameters, optional
        Centre of the draws (Table D.1 by default).

    Returns
    -------
    EMAParameterBatch
        S parameter sets (certain parameters repeat their nominal value); pass it to
        :func:`ema_matrices` for a batch of matrices.

    Raises
    ------
    ConfigError
        If ``size`` is not a positive integer or ``distribution`` is not one of the two.

    Examples
    --------
    >>> batch = sample_parameters(np.random.default_rng(0), 3)
    >>> J_l = batch.column("J_l")
    >>> J_l.shape, bool(np.all(np.abs(J_l / 2.0e-2 - 1.0) <= 0.2))
    ((3,), True)
    >>> ema_matrices(batch)[0].shape
    (3, 5, 5)
    """
    if int(size) != size or size < 1:
        raise ConfigError(f"size must be a positive integer; got {size!r}")
    if distribution not in ("gaussian", "uniform"):
        raise ConfigError(f"distribution must be 'gaussian' or 'uniform'; got {distribution!r}")
    base = nominal or EMAParameters()
    names = tuple(f.name for f in fields(base))
    values = np.empty((int(size), len(names)))
    for j, f in enumerate(fields(base)):
        value = float(getattr(base, f.name))
        band = float(f.metadata["uncertainty"])
        if band == 0.0:
            values[:, j] = value
            continue
        if distribution == "uniform":
            z = rng.uniform(-1.0, 1.0, size)
        else:
            z = rng.standard_normal(size) / 1.96
            if truncate:
                bad = np.abs(z) > 1.0
                while np.any(bad):
                    z[bad] = rng.standard_normal(int(bad.sum())) / 1.96
                    bad = np.abs(z) > 1.0
        values[:, j] = value * (1.0 + band * z)
    return EMAParameterBatch(names=names, values=values)


# ------------------------------------------------------------------ the drawn actuator's drift
COPPER_PER_K = 0.00393  # copper's resistance coefficient [1/K] (Table E.1's R_0 at ambient)
KT_LOSS = 0.15  # fraction of k_t and k_e lost at L = 1 (this model's degradation term)


def ema_from_parameters(parameters: Mapping[str, float]) -> System:
    """The X-38 EMA with the named parameters of :class:`EMAParameters` (a mission's drawn
    and drifted actuator).

    Examples
    --------
    >>> ema_from_parameters({"k_t": 0.5}).plant.n_x
    5
    """
    return ema_system(EMAParameters(**parameters))


def ema_drift() -> tuple[Any, ...]:
    """How a mission's true X-38 EMA drifts (as
    :class:`~prolong.simulation.population.ParameterDrift`): the winding resistance follows
    its mean temperature rise (copper, +0.393 %/K), and the insulation's damage costs
    torque constant (``k_t``, ``k_e`` fall by :data:`KT_LOSS` × L, so a worn winding draws
    more current for the same torque and heats faster). Together with the fault's
    self-heating by :data:`COPPER_PER_K` this is the X-38's preset.

    Examples
    --------
    >>> [d.parameter for d in ema_drift()]
    ['R_tt', 'k_t', 'k_e']
    """
    from prolong.simulation.population import ParameterDrift

    return (
        ParameterDrift(parameter="R_tt", per_kelvin=COPPER_PER_K),
        ParameterDrift(parameter="k_t", per_damage=-KT_LOSS),
        ParameterDrift(parameter="k_e", per_damage=-KT_LOSS),
    )


def ema_phm(
    model: WindingInsulationModel,
    zone: HazardZone,
    ambient_K: float = 300.0,
    *,
    error: float = 1.96 * DISSERTATION_CURRENT_SIGMA,
    rule: str = "gain",
) -> FaultPHM:
    """The PHM module of the EMA's winding-insulation fault (Appendix E) on its five states:
    one :class:`~prolong.prognostics.faults.ArrheniusThermal` mode driven by the motor
    current ``i_m``.

    Parameters
    ----------
    model : WindingInsulationModel
        Table E.1's constants.
    zone : HazardZone
        Failure when the consumed life enters ``[H_lb, H_ub]``.
    ambient_K : float
        Ambient temperature ``T_a`` [K].
    error : float
        Relative modeling-error bound of the current, ``e`` of (7.12) (default from §7.5's
        current σ).
    rule : {"gain", "envelope"}
        See :class:`~prolong.prognostics.phm.FaultPHM`.

    Returns
    -------
    FaultPHM
        Its state names are :data:`EMA_STATE_NAMES`.

    Examples
    --------
    >>> from prolong.prognostics import HazardZone, WindingInsulationModel, preset
    >>> model = WindingInsulationModel(preset("dissertation_table_7_3"))
    >>> phm = ema_phm(model, HazardZone(1.0, 1.2))
    >>> phm.modes[0].driver, round(phm.error, 4)
    ('i_m', 0.3947)
    """
    check_positive("ambient_K", ambient_K)
    fault = ArrheniusThermal.from_winding(
        model.params, driver="i_m", ambient_K=ambient_K, zone=zone
    )
    return FaultPHM(modes=(fault,), state_names=EMA_STATE_NAMES, error=error, rule=rule)
