import numpy as np
import pytest

import driveby as db

# The paper's bridge and Case 1 vehicle (Section 4).
PAPER_BRIDGE = dict(length=30.0, E=27.5e9, I=0.175, mass_per_length=1000.0, area=2.0)
#: f_b,n = (n pi / L)^2 sqrt(EI / mbar) / (2 pi), benchmarks.md section 1.
PAPER_ANALYTIC_FREQUENCIES = np.array(
    [(n * np.pi / 30.0) ** 2 * np.sqrt(27.5e9 * 0.175 / 1000.0) / (2 * np.pi) for n in (1, 2, 3)]
)


@pytest.fixture(scope="session")
def paper_bridge():
    return db.Bridge.simply_supported(n_elements=20, **PAPER_BRIDGE)


@pytest.fixture(scope="session")
def case1_vehicle():
    return db.SprungMass(mass=1000.0, stiffness=170e3)


@pytest.fixture(scope="session")
def reproduce_out(tmp_path_factory):
    """``driveby reproduce`` run once for the session."""
    from driveby import cli

    d = tmp_path_factory.mktemp("rep") / "out"
    assert cli.main(["reproduce", "--out", str(d), "--quiet"]) == 0
    return d
