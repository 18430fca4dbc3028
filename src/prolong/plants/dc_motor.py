"""A permanent-magnet DC motor speed loop with a PI production controller (SI units).

The production loop (closed, as prolong assumes): the PI speed controller sets the
armature voltage directly (no inner current loop; the drive is assumed not to saturate),

.. math::

    L \\dot i = -R i - k_e \\omega + V, \\quad V = K_p (r - \\omega) + K_i z, \\quad
    J \\dot\\omega = k_t i - b \\omega - T_{load}, \\quad \\dot z = r - \\omega

with states ``x = [i, omega, z]`` (armature current [A], speed [rad/s], integral of the
speed error [rad]), the speed set-point ``omega_ref`` [rad/s] and the load torque
``T_load`` [N*m] (positive opposes rotation). The winding insulation ages with the
armature current: :func:`dc_motor_fault` is an IEC 60085 class F insulation (20,000 h at
155 °C, the life halving every 10 K) heated by ``R R_th i²`` with a 15-minute thermal
time constant.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from prolong._validation import check_positive
from prolong.prognostics.faults import ArrheniusThermal, insulation_class
from prolong.systems.linear import LinearPlant
from prolong.systems.roles import PlantRoles, System

__all__ = ["DCMotorParameters", "dc_motor_fault", "dc_motor_plant", "dc_motor_system"]

DC_MOTOR_STATES = ("i", "omega", "z")


@dataclass(frozen=True, kw_only=True)
class DCMotorParameters:
    """A small 48 V servo motor (about 130 W) and its PI speed loop; thermal constants."""

    R: float = 1.2  # armature resistance (warm) [ohm]
    L: float = 2.5e-3  # armature inductance [H]
    k: float = 0.1  # torque constant = back-emf constant [N*m/A] = [V*s/rad]
    J: float = 5.0e-4  # rotor and coupled load inertia [kg*m^2]
    b: float = 1.0e-4  # viscous friction [N*m*s/rad]
    Kp: float = 0.5  # PI proportional gain [V*s/rad]
    Ki: float = 8.0  # PI integral gain [V/rad]
    R_th: float = 5.5  # winding-to-ambient thermal resistance [K/W]
    tau_th_s: float = 900.0  # thermal time constant of winding and frame [s]
    ambient_K: float = 313.15  # coolant temperature (IEC 60034-1 reference, 40 °C) [K]
    insulation: str = "F"  # IEC 60085 thermal class

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name != "insulation":
                check_positive(f"DCMotorParameters.{f.name}", getattr(self, f.name))
        insulation_class(self.insulation)  # an IEC 60085 class, or a ConfigError naming it


def dc_motor_plant(p: DCMotorParameters | None = None) -> LinearPlant:
    """The closed speed loop as a :class:`LinearPlant` (every state measured)."""
    p = p or DCMotorParameters()
    A = np.array(
        [
            [-p.R / p.L, -(p.k + p.Kp) / p.L, p.Ki / p.L],
            [p.k / p.J, -p.b / p.J, 0.0],
            [0.0, -1.0, 0.0],
        ]
    )
    return LinearPlant(
        A=A,
        B_r=np.array([[p.Kp / p.L], [0.0], [1.0]]),
        B_v=np.array([[0.0], [-1.0 / p.J], [0.0]]),
        C=np.eye(3),
        D_v=np.zeros((3, 1)),
        state_names=DC_MOTOR_STATES,
        reference_names=("omega_ref",),
        disturbance_names=("T_load",),
        output_names=DC_MOTOR_STATES,
    )


def dc_motor_system(p: DCMotorParameters | None = None) -> System:
    """The DC motor with its roles: ``omega`` follows the set-point, SI units."""
    return System(
        name="dc_motor",
        plant=dc_motor_plant(p),
        roles=PlantRoles(
            tracked="omega",
            units={
                "i": "A",
                "omega": "rad/s",
                "z": "rad",
                "omega_ref": "rad/s",
                "T_load": "N*m",
            },
            long_names={
                "i": "armature current",
                "omega": "speed",
                "z": "speed-error integral",
                "omega_ref": "speed set-point",
                "T_load": "load torque",
            },
            plausible_range={"i": (-200.0, 200.0), "omega": (-2000.0, 2000.0)},
        ),
        description="DC motor speed loop with a PI controller, IEC 60085 winding insulation",
    )


def dc_motor_fault(p: DCMotorParameters | None = None) -> ArrheniusThermal:
    """Winding insulation of the insulation class ``p.insulation``, heated by ``R R_th i²``."""
    p = p or DCMotorParameters()
    activation, c0 = insulation_class(p.insulation)
    return ArrheniusThermal(
        driver="i",
        tau_s=p.tau_th_s,
        gain_K_per_unit2=p.R * p.R_th,
        activation_K=activation,
        c0_s=c0,
        ambient_K=p.ambient_K,
        name=f"insulation_class_{p.insulation}",
    )


#: defaults of generic scenario keys for this motor, in its units (read by prolong.app)
SCENARIO_DEFAULTS: dict[tuple[str, str], object] = {
    ("load", "T_load"): 0.35,
    ("reference", "amplitude"): 100.0,
    ("reference", "offset"): 200.0,
    ("reference", "frequency_hz"): 1.0,
    ("reference", "slope"): 50.0,
    ("constraints", "setpoint_max"): 320.0,
    ("constraints", "du_max"): 8.0,
    ("constraints", "rate_max"): 1.0,
    ("constraints", "state_max"): {"i": 8.0},
    ("mpc", "weights"): {"i": 1.0},
    ("mpc", "Ts"): 0.01,
    ("mpc", "horizon"): 20,
    ("mission", "t_mission_h"): 13_000.0,
}
