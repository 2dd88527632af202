import pytest

from tinyset import tiny


@pytest.fixture(scope="session")
def tiny_dir(tmp_path_factory):
    path = tmp_path_factory.mktemp("tiny_models")
    tiny(path)
    return str(path)
