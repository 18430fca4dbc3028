import numpy as np
import pytest

from prolong.control import SetpointLimits, normalized_weights
from prolong.plants import ema_plant

DEG = np.pi / 180


def pytest_addoption(parser):
    parser.addoption(
        "--full-campaigns",
        action="store_true",
        default=False,
        help="run the long randomized campaigns (the input corpus, the kill trials) in full "
        "(`make test-long`); by default they run in a short form",
    )


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        "campaign: a long randomized campaign, short in `make test`, full with --full-campaigns",
    )


@pytest.fixture(scope="session")
def full_campaigns(request) -> bool:
    """Whether the campaigns run in full (``--full-campaigns``) or in their short form."""
    return bool(request.config.getoption("--full-campaigns"))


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
