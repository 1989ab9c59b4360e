import pytest

from tests.geometry.scenes import shape_views


@pytest.fixture(scope="session")
def views():
    """name -> (xyz, pixel, plane, None) of each known shape, rendered once."""
    return shape_views()
