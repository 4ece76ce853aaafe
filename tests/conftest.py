import warnings

import pytest

from sim_core.mesh.params import PlanetarySet, WearParams


@pytest.fixture(scope="session")
def pset():
    """The paper's gear set (Table 2) with the documented default bores."""
    return PlanetarySet()


@pytest.fixture(scope="session")
def wear_params():
    return WearParams()


@pytest.fixture(autouse=True)
def _no_fit_warnings():
    # The ring uses Sainsot's fit outside its nominal range by design (documented).
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Sainsot fillet fit")
        yield
