import pytest

from swgcad.params import preset


@pytest.fixture(scope="session", params=["paper-initial", "paper-optimized"])
def paper(request):
    return preset(request.param)


from hypothesis import settings  # noqa: E402

# reproducible property tests: the same examples on every run and machine
settings.register_profile("swgcad", derandomize=True, database=None)
settings.load_profile("swgcad")
