"""Optional packages: which extra of the ``pipesim`` distribution installs each.

The core (models, controllers, both plants, runs, scenarios, figures, reproduce) needs only the
packages in ``dependencies`` of ``pyproject.toml``. Two features need more:

=================  =====================  ======================================================
extra              packages               needed for
=================  =====================  ======================================================
``derivation``     sympy                  :mod:`pipesim.dynamics.derivation` (Kane's method)
``video``          trimesh, imageio-ffmpeg  ``pipesim video`` / ``reproduce --videos``: the pipe
                                          shell in the picture and the MP4 encoder
``cluster``        dask[distributed]      ``pipesim sweep --scheduler local|ADDRESS`` (Dask)
=================  =====================  ======================================================

The ``test`` extra installs all of them, so the test suite runs every test.
"""

from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType

from pipesim.errors import MissingDependency

__all__ = ["EXTRAS", "require", "installed"]

#: import name -> (distribution name, extra that installs it)
EXTRAS = {
    "sympy": ("sympy", "derivation"),
    "trimesh": ("trimesh", "video"),
    "imageio_ffmpeg": ("imageio-ffmpeg", "video"),
    "distributed": ("dask[distributed]", "cluster"),
}


def installed(module: str) -> bool:
    """True if the optional ``module`` can be imported (without importing it)."""
    try:
        return importlib.util.find_spec(module) is not None
    except ValueError:        # a module blocked by ``sys.modules[module] = None``
        return False


def require(module: str, needed_for: str) -> ModuleType:
    """Import the optional ``module``, or raise :class:`MissingDependency` naming the extra."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name != module:
            raise                 # the package is there but one of its own imports is broken
        dist, extra = EXTRAS[module]
        raise MissingDependency(f"{needed_for} needs the optional package {dist}: "
                                f"pip install 'pipesim[{extra}]'") from None
