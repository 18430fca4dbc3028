"""Plants the tests share, written once."""

import numpy as np

from prolong.systems import LinearPlant, PlantRoles, System


def pd_motor() -> System:
    """A textbook DC motor position loop (PD on the armature voltage): states theta [rad],
    omega [rad/s], i [A]; the set-point r, the load torque T_load; slow (its poles near
    -1 s^-1), so a run from rest takes some 20 s to reach its orbit."""
    J, b, K, R, L, Kp, Kd = 0.01, 0.1, 0.01, 1.0, 0.5, 5.0, 0.5
    plant = LinearPlant(
        A=[[0, 1, 0], [0, -b / J, K / J], [-Kp / L, -(K + Kd) / L, -R / L]],
        B_r=[[0], [0], [Kp / L]],
        B_v=[[0], [-1 / J], [0]],
        C=np.eye(3),
        D_v=np.zeros((3, 1)),
        state_names=("theta", "omega", "i"),
        reference_names=("r",),
        disturbance_names=("T_load",),
    )
    return System(name="motor", plant=plant, roles=PlantRoles(tracked="theta"))
