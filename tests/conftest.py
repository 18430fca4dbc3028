import numpy as np
import pytest

from prolong.control import SetpointLimits, normalized_weights
from prolong.plants import ema_plant

DEG = np.pi / 180


@pytest.fixture(scope="session")
def plant():
    return ema_plant()


@pytest.fixture(scope="session")
def limits():
    return SetpointLimits.symmetric(60 * DEG, 5 * DEG, 2.5 * DEG)


@pytest.fixture(scope="session")
def weights():
    Q, R = normalized_weights(np.diag([1.0, 0, 0, 0, 0]), [[1.0]], [20, 0, 0, 0, 0], [5 * DEG])
    return Q, float(R[0, 0])
