import pytest

from wheeliekit.models import compose
from wheeliekit.ocp import solve_liftoff
from wheeliekit.params import preset


@pytest.fixture(scope="session")
def nominal():
    return preset("agile2009-nominal")


@pytest.fixture(scope="session")
def nominal_body(nominal):
    return compose(nominal)


@pytest.fixture(scope="session")
def nominal_liftoff(nominal):
    return solve_liftoff(nominal)


def report(name, published, ours, tol):
    """The reproduction line every published-number test prints: published, ours, tolerance."""
    print(f"{name}: published {published}, ours {ours:.6g}, tolerance {tol}")
