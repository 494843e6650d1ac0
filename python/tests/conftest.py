import os
import pathlib

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get(
    "GAMATR_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BIN_DIR = pathlib.Path(os.environ.get("GAMATR_BIN", SOURCE_DIR / "build" / "bin"))


@pytest.fixture
def gamatr_env_bin():
    b = BIN_DIR / "gamatr-env"
    assert b.is_file(), "gamatr-env not built at %s (set GAMATR_BIN)" % b
    return str(b)
