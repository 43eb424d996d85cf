"""``intercalate info``: versions, energy kernel, render back end, cores."""

from __future__ import annotations

import argparse
import os

import numpy as np

from .. import __version__

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``info`` subcommand to an ``argparse`` subparsers object."""
    p = sub.add_parser("info", help="versions, energy kernel, render back end, cores")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print versions, the energy kernel, the render back end and the cores."""
    import platform

    import scipy

    print(f"intercalate {__version__}")
    print(f"python {platform.python_version()} on {platform.platform()}")
    print(f"numpy {np.__version__}, scipy {scipy.__version__}")
    for mod in (
        "numba",
        "pyvista",
        "vtk",
        "meshio",
        "matplotlib",
        "dask",
        "distributed",
        "imageio",
        "pyarrow",
    ):
        try:
            m = __import__(mod)
            print(f"{mod} {getattr(m, '__version__', '?')}")
        except ImportError:
            print(f"{mod}: not installed")
    from ..minimize import select_kernel

    print(f"energy kernel: {select_kernel('auto')[0]}")
    print(f"cores: {os.cpu_count()}")
    try:
        from ..render.backend import ensure_offscreen

        info = ensure_offscreen()
        print(f"render back end: {info.name} ({info.window_class})")
    except Exception as exc:  # noqa: BLE001 - info must never crash
        print(f"render back end: unavailable ({exc})")
    return 0
