import pytest

from swgcad.params import preset


@pytest.fixture(scope="session", params=["paper-initial", "paper-optimized"])
def paper(request):
    return preset(request.param)
