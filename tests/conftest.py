import numpy as np
import pytest

from driveby import presets
from driveby.model.presets import PAPER_BRIDGE

#: f_b,n = (n pi / L)^2 sqrt(EI / mbar) / (2 pi) (Euler-Bernoulli beam theory).
_L, _EI, _MBAR = PAPER_BRIDGE["length"], PAPER_BRIDGE["E"] * PAPER_BRIDGE["I"], \
    PAPER_BRIDGE["mass_per_length"]
PAPER_ANALYTIC_FREQUENCIES = np.array(
    [(n * np.pi / _L) ** 2 * np.sqrt(_EI / _MBAR) / (2 * np.pi) for n in (1, 2, 3)]
)


@pytest.fixture(scope="session")
def paper_bridge():
    return presets.paper_bridge(n_elements=20)


@pytest.fixture(scope="session")
def case1_vehicle():
    return presets.case1_vehicle()


@pytest.fixture(scope="session")
def reproduce_out(tmp_path_factory):
    """``driveby reproduce`` run once for the session."""
    from driveby.app import cli

    d = tmp_path_factory.mktemp("rep") / "out"
    assert cli.main(["reproduce", "--out", str(d), "--quiet"]) == 0
    return d
