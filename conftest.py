"""Fixtures for the whole test run: the tests in tests/ and the doctests in flexnet/."""

from __future__ import annotations

import pytest

try:
    from hypothesis import settings
except ImportError:  # the test extra installs it; without it the property tests do not run
    pass
else:
    # Property tests must not depend on wall-clock time: a busy machine is slow,
    # not wrong.  Every hypothesis test, and every settings() a test makes,
    # starts from this profile.
    settings.register_profile("flexnet", deadline=None)
    settings.load_profile("flexnet")


@pytest.fixture(scope="session", autouse=True)
def unit_cache(tmp_path_factory):
    """The unit-conversion cache of the session (:mod:`flexnet.format.units`) in a
    temporary folder: tests neither read nor write the user's
    ``~/.cache/flexnet``.  Processes the tests start inherit it."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg-cache")))
        yield
