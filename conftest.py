"""Fixtures for the whole test run: the tests in tests/ and the doctests in flexnet/."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session", autouse=True)
def unit_cache(tmp_path_factory):
    """The unit-conversion cache of the session (:mod:`flexnet.format.units`) in a
    temporary folder: tests neither read nor write the user's
    ``~/.cache/flexnet``.  Processes the tests start inherit it."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg-cache")))
        yield
