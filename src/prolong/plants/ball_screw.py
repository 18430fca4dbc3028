"""A ball-screw feed axis in a position loop, wearing under its axial force (SI units).

Two masses coupled by the axial stiffness of screw, nut and support bearings: the table
``m_l`` and the motor side (rotor, screw and coupling reflected through the lead,
``M_m = J (2π/p)²``). The production loop is a servo drive's cascade on the motor encoder
(semi-closed): P position, PI velocity, an ideal current loop (motor force = controller
output) and a two-stage command filter:

.. math::

    m_l \\dot v_l &= F + c_s (v_m - v_l) - c_l v_l - F_{ext}, \\qquad
    \\dot F = k_s (v_m - v_l) \\\\
    M_m \\dot v_m &= F_m - F - c_s (v_m - v_l) - c_m v_m, \\qquad
    F_m = K_{vp} e_v + K_{vi} z, \\quad \\dot z = e_v \\\\
    e_v &= K_{pos} (r_{f2} - x_l - F / k_s) - v_m, \\qquad
    T_f \\dot r_{f1} = r - r_{f1}, \\quad T_f \\dot r_{f2} = r_{f1} - r_{f2}

States ``x = [x_l, v_l, F, v_m, z, r_f1, r_f2]`` (table position [m], table speed [m/s],
axial force in the screw [N], motor-side speed [m/s], velocity-error integral [m], filter
states [m]); the position set-point ``x_ref`` [m] and the process force ``F_ext`` [N].

The set-point reaches the force through the table's acceleration, ``F ≈ m_l a + F_ext``:
the MPC can trade tracking for load. Rolling-contact fatigue follows ISO 3408-5 / ISO 281,
``L10 = (C_a / F)³ 10⁶`` revolutions; :func:`ball_screw_fault` makes it time-based,
``dL/dt = k |F|³`` with ``k = n_w / (C_a³ 10⁶)``, ``n_w`` the ``|F|³``-weighted mean speed
of the duty (15.83 rev/s for the duty of ``examples/ball_screw``), so that the model's life
equals the ISO rating life there. ``C_a`` = 8 kN is a modest single-nut rating: put the
catalogue value of your screw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from prolong._validation import check_positive
from prolong.prognostics.faults import PowerLawWear
from prolong.systems.linear import LinearPlant
from prolong.systems.roles import PlantRoles, System

__all__ = ["BallScrewParameters", "ball_screw_fault", "ball_screw_plant", "ball_screw_system"]

BALL_SCREW_STATES = ("x_l", "v_l", "F", "v_m", "z", "r_f1", "r_f2")


@dataclass(frozen=True, kw_only=True)
class BallScrewParameters:
    """A horizontal feed axis with a 20 mm, 10 mm-lead screw and its servo loop."""

    m_l: float = 250.0  # table and workpiece [kg]
    lead: float = 0.010  # screw lead [m/rev]
    J: float = 3.0e-4 + 1.233e-4 + 0.2e-4  # rotor + screw (d 20 mm x 1 m) + coupling [kg*m^2]
    k_s: float = 1.5e8  # axial stiffness of screw, nut and bearings [N/m]
    zeta_s: float = 0.05  # structural damping ratio of the axial mode [-]
    c_l: float = 200.0  # guideway viscous friction [N*s/m]
    c_m: float = 50.0  # motor-side viscous friction [N*s/m]
    K_pos: float = 50.0  # position gain [1/s]
    K_vp: float = 1.0e5  # velocity gain [N*s/m]
    K_vi: float = 5.0e6  # velocity integral gain [N/m]
    T_f: float = 0.010  # command filter time constant, each of two stages [s]
    C_a: float = 8000.0  # basic dynamic axial load rating [N]
    wear_speed_rev_s: float = 15.833751418487  # |F|³-weighted mean screw speed [rev/s]

    def __post_init__(self) -> None:
        for f in fields(self):
            check_positive(f"BallScrewParameters.{f.name}", getattr(self, f.name))

    @property
    def M_m(self) -> float:
        """Motor-side mass reflected through the lead [kg]."""
        return self.J * (2.0 * math.pi / self.lead) ** 2

    @property
    def c_s(self) -> float:
        """Damping of the axial mode [N*s/m]: ``2 ζ ω_s μ`` with the two-mass ``μ``."""
        mu = 1.0 / (1.0 / self.M_m + 1.0 / self.m_l)
        return 2.0 * self.zeta_s * math.sqrt(self.k_s / mu) * mu


def ball_screw_plant(p: BallScrewParameters | None = None) -> LinearPlant:
    """The closed position loop as a :class:`LinearPlant` (every state measured)."""
    p = p or BallScrewParameters()
    n = 7
    A = np.zeros((n, n))
    B_r, B_v = np.zeros((n, 1)), np.zeros((n, 1))
    M, c_s = p.M_m, p.c_s
    A[0, 1] = 1.0
    A[1, 1], A[1, 2], A[1, 3] = -(c_s + p.c_l) / p.m_l, 1.0 / p.m_l, c_s / p.m_l
    B_v[1, 0] = -1.0 / p.m_l
    A[2, 1], A[2, 3] = -p.k_s, p.k_s
    e_v = np.zeros(n)  # velocity error as a row of x
    e_v[0], e_v[2], e_v[3], e_v[6] = -p.K_pos, -p.K_pos / p.k_s, -1.0, p.K_pos
    F_m = p.K_vp * e_v
    F_m[4] += p.K_vi
    A[3, :] = F_m / M
    A[3, 1] += c_s / M
    A[3, 2] += -1.0 / M
    A[3, 3] += -(c_s + p.c_m) / M
    A[4, :] = e_v
    A[5, 5], B_r[5, 0] = -1.0 / p.T_f, 1.0 / p.T_f
    A[6, 5], A[6, 6] = 1.0 / p.T_f, -1.0 / p.T_f
    return LinearPlant(
        A=A,
        B_r=B_r,
        B_v=B_v,
        C=np.eye(n),
        D_v=np.zeros((n, 1)),
        state_names=BALL_SCREW_STATES,
        reference_names=("x_ref",),
        disturbance_names=("F_ext",),
        output_names=BALL_SCREW_STATES,
    )


def ball_screw_system(p: BallScrewParameters | None = None) -> System:
    """The feed axis with its roles: ``x_l`` follows the set-point, SI units."""
    units = dict.fromkeys(BALL_SCREW_STATES, "m")
    units.update(v_l="m/s", v_m="m/s", F="N", x_ref="m", F_ext="N")
    return System(
        name="ball_screw",
        plant=ball_screw_plant(p),
        roles=PlantRoles(
            tracked="x_l",
            units=units,
            long_names={
                "x_l": "table position",
                "v_l": "table speed",
                "F": "axial screw force",
                "v_m": "motor-side speed",
                "z": "velocity-error integral",
                "x_ref": "position set-point",
                "F_ext": "process force",
            },
            plausible_range={"F": (-50_000.0, 50_000.0), "x_l": (-1.0, 1.0)},
        ),
        description="ball-screw feed axis (two-mass, servo cascade), ISO 3408-5 fatigue",
    )


def ball_screw_fault(p: BallScrewParameters | None = None) -> PowerLawWear:
    """Rolling-contact fatigue ``dL/dt = k |F|³``, ``k = n_w / (C_a³ 10⁶)`` (ISO 3408-5)."""
    p = p or BallScrewParameters()
    k = p.wear_speed_rev_s / (p.C_a**3 * 1.0e6)
    return PowerLawWear(driver="F", k_per_s=k, exponent=3.0, name="rolling_contact_fatigue")


#: defaults of generic scenario keys for this axis, in its units (read by prolong.app)
SCENARIO_DEFAULTS: dict[tuple[str, str], object] = {
    ("load", "F_ext"): 500.0,
    ("reference", "amplitude"): 0.03,
    ("reference", "phase_deg"): -90.0,
    ("reference", "offset"): 0.15,
    ("reference", "frequency_hz"): 2.0,
    ("reference", "slope"): 0.05,
    ("constraints", "setpoint_max"): 0.3,
    ("constraints", "du_max"): 0.0024,
    ("constraints", "rate_max"): 0.0004,
    ("constraints", "state_max"): {"F": 2000.0},
    ("mpc", "weights"): {"F": 1.0},
    ("mpc", "Ts"): 0.01,
    ("mpc", "horizon"): 25,
    ("mission", "t_mission_h"): 8300.0,
}
