"""The ``flexnet`` command line: the entry point and one module per command family (presentation only)."""

from flexnet.cli.app import main

__all__ = ["main"]


def __getattr__(name: str):
    # Names that moved out of this package (deprecated paths, flexnet._compat).
    from flexnet import _compat

    return _compat.moved_attribute(__name__, name)
