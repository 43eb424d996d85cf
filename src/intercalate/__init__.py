"""intercalate: mechanics of confluent tissues.

Periodic Voronoi tissues, the vertex-model energy, minimisation with exact edge
constraints, T1 energy barriers, and the trap / SGR models of cell migration
(Bi, Lopez, Schwarz & Manning, Soft Matter 2014).
"""

from __future__ import annotations

__version__ = "0.1.0"


def __getattr__(name):
    # ``intercalate.read`` and friends, imported lazily so that the physics layers never
    # pull in meshio.
    if name in ("read", "write", "write_path", "read_path"):
        from . import io

        return getattr(io, name)
    raise AttributeError(f"module 'intercalate' has no attribute {name!r}")
