"""Counters of the second-order work of the engine, shared by the benchmarks.

:class:`SecondOrderCounter` wraps, while installed, the package's entry points of
second-order work and counts their calls and CPU time (``time.process_time``):

``factorisations``
    :func:`intercalate.newton.factor_with_inertia` (SuperLU with inertia), from every caller:
    the certificates (:mod:`intercalate.stability`), Newton's steps (:mod:`intercalate.newton`),
    the preconditioner's factors (:mod:`intercalate.preconditioner`), the moduli
    (:mod:`intercalate.elasticity`, which imports it from :mod:`intercalate.newton` when called);
``assemblies``
    :meth:`intercalate.hessian.HessianAssembler.matrix`, the exact sparse Hessian in vertex
    positions (every caller: certificates, Newton, preconditioner);
``eigen``
    lowest-eigenpair computations: :func:`intercalate.hessian.lowest_eigenvalues` as
    :mod:`intercalate.stability` calls it (certificates that need an eigenvalue, saddle
    escapes) and the ``eigsh`` of Newton's negative-curvature direction (shift-invert with
    Newton's own factor). The SuperLU factor inside ``lowest_eigenvalues`` is not in
    ``factorisations``;
``certificates``
    :func:`intercalate.stability.certify` as a whole (cached certificates included): the
    reduced Hessian, the factorisations and any eigenvalue of each certificate.

Every count is an attribute (``n_<name>`` and ``cpu_<name>``, seconds); :meth:`snapshot`
returns them all. The calls nest (a certificate assembles and factorises), so the CPU times
overlap; ``cpu_outer`` is the CPU time of the outermost calls only, all the second-order work
without double counting. The wrappers change no result: they call the original and return it.

Examples
--------
>>> with SecondOrderCounter() as counter:
...     pass
>>> counter.snapshot()["factorisations"]
(0, 0.0)
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

NAMES = ("factorisations", "assemblies", "eigen", "certificates")


class SecondOrderCounter:
    """Counts the engine's sparse factorisations, Hessian assemblies, eigenpairs, certificates.

    Install with :meth:`install` (or ``with``) and remove with :meth:`uninstall`; counts
    accumulate over installs.
    """

    def __init__(self) -> None:
        for name in NAMES:
            setattr(self, f"n_{name}", 0)
            setattr(self, f"cpu_{name}", 0.0)
        self.cpu_outer = 0.0
        self._depth = 0
        self._saved: list[tuple[Any, str, Any]] = []

    def _wrap(self, name: str, fn: Callable) -> Callable:
        def counted(*args, **kwargs):
            c0 = time.process_time()
            self._depth += 1
            try:
                return fn(*args, **kwargs)
            finally:
                self._depth -= 1
                dt = time.process_time() - c0
                setattr(self, f"cpu_{name}", getattr(self, f"cpu_{name}") + dt)
                setattr(self, f"n_{name}", getattr(self, f"n_{name}") + 1)
                if self._depth == 0:
                    self.cpu_outer += dt

        counted.__wrapped__ = fn
        return counted

    def _patch(self, owner: Any, attr: str, name: str, original: Callable | None = None) -> None:
        fn = getattr(owner, attr) if original is None else original
        self._saved.append((owner, attr, getattr(owner, attr)))
        setattr(owner, attr, self._wrap(name, fn))

    def install(self) -> SecondOrderCounter:
        """Wrap the entry points (a second install before :meth:`uninstall` raises)."""
        if self._saved:
            raise RuntimeError("SecondOrderCounter is already installed")
        import intercalate.hessian as hessian
        import intercalate.newton as newton
        import intercalate.preconditioner as pre
        import intercalate.stability as stab

        factor = newton.factor_with_inertia
        counted_factor = self._wrap("factorisations", factor)
        for mod in (newton, pre, stab):
            self._saved.append((mod, "factor_with_inertia", mod.factor_with_inertia))
            mod.factor_with_inertia = counted_factor
        self._patch(hessian.HessianAssembler, "matrix", "assemblies")
        self._patch(stab, "lowest_eigenvalues", "eigen")
        self._patch(newton, "eigsh", "eigen")
        self._patch(stab, "certify", "certificates")
        return self

    def uninstall(self) -> None:
        """Put the original entry points back."""
        for owner, attr, fn in reversed(self._saved):
            setattr(owner, attr, fn)
        self._saved.clear()

    def __enter__(self) -> SecondOrderCounter:
        return self.install()

    def __exit__(self, *exc: object) -> None:
        self.uninstall()

    def snapshot(self) -> dict[str, tuple[int, float]]:
        """``{name: (calls, CPU seconds)}`` for every counter of :data:`NAMES`, and
        ``"outer"``: ``(0, cpu_outer)``."""
        out = {n: (getattr(self, f"n_{n}"), getattr(self, f"cpu_{n}")) for n in NAMES}
        out["outer"] = (0, self.cpu_outer)
        return out
