"""Package namespaces that import a submodule only when one of its names is first used.

A package's ``__init__`` that imports every submodule to re-export their names makes anyone
who needs one of them pay for all: ``bench.scenario.model`` needs three HIL settings types,
and importing them through ``links.mavlink`` loaded the whole MAVLink stack at every start.
With :func:`lazy_exports` (PEP 562's module ``__getattr__``) ``from links.mavlink import
HilConfig`` still works, loading ``links.mavlink.hil`` at that moment.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping


def lazy_exports(
    package: str, exports: Mapping[str, tuple[str, ...]]
) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of ``package`` exporting, for each submodule
    (full name) in ``exports``, the names listed for it."""
    home = {name: module for module, names in exports.items() for name in names}

    def get_attribute(name: str) -> object:
        module = home.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(module), name)

    def names() -> list[str]:
        return sorted(home)

    return get_attribute, names
