"""Optional parts of pmcdt and the extra that installs each (``pip install 'pmcdt[server]'``).

The core (read, encode, decode, the geometry API) needs only the hard dependencies; the map
server, rendering, GeoDataFrames, the HTTP client and Dask tiles import their libraries
through `need`, which names the extra when one is missing.
"""

from __future__ import annotations

import importlib
from types import ModuleType


class MissingExtra(ImportError):
    """An optional part was used without its extra installed; ``extra`` names it."""

    def __init__(self, feature: str, extra: str, module: str) -> None:
        super().__init__(f"{feature} needs the {extra} extra ({module} is not installed): "
                         f"pip install 'pmcdt[{extra}]'")
        self.extra = extra


def need(module: str, extra: str, feature: str) -> ModuleType:
    """Import `module`, or raise `MissingExtra` naming `feature` and `extra`.

    Examples
    --------
    >>> need("numpy", "core", "numpy arrays").__name__
    'numpy'
    >>> try:
    ...     need("nomod", "server", "pmcdt.server")
    ... except MissingExtra as e:
    ...     print(e)
    pmcdt.server needs the server extra (nomod is not installed): pip install 'pmcdt[server]'
    """
    try:
        return importlib.import_module(module)
    except ImportError as e:
        if e.name is not None and module != e.name and not module.startswith(e.name + "."):
            raise  # the module is there but something it imports is broken: say so as it is
        raise MissingExtra(feature, extra, module) from e
