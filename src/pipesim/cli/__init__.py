"""The ``pipesim`` command: :func:`main` (``pipesim run``) and the study commands of
:mod:`pipesim.cli.study`."""

from pipesim.cli.main import build_parser, main

__all__ = ["main", "build_parser"]
