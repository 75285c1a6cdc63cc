"""The built firmware for the gpsim tests, or a skip when gputils/gpsim are missing."""
from __future__ import annotations

import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / 'firmware'))
import gpsim_harness as gh  # noqa: E402


@pytest.fixture(scope='module')
def cod():
    why = gh.tools_missing()
    if why:
        pytest.skip(why)
    return gh.build()
