"""Every figure of the package, used by the scene stages and the gallery alike.

Figures are :class:`matplotlib.figure.Figure` objects made without ``pyplot`` (no window, no
global state). The physics and analysis modules do not plot: the ``plot(ax=None)`` methods
of :class:`~intercalate.analysis.kmc.RegionsKMC` and
:class:`~intercalate.analysis.walks.DisplacementMoments` import their figure code from here
on first use.

* :mod:`.barriers` -- Fig. 2(b), Fig. 2(c), Fig. S1, edge lengths, the threshold scan;
* :mod:`.meanfield` -- the four-cell cluster and profiles, Fig. 2(a), the mean-field line;
* :mod:`.migration` -- Fig. 4(a)-(d), Fig. S3;
* :mod:`.sweep` -- a scene sweep's ``<du>`` and ``c``;
* :mod:`.common` -- :func:`new_figure`, :func:`save_figure`, :func:`png_bytes`.

The off-screen renderings of tissues and paths are :mod:`intercalate.render` itself.
"""

from __future__ import annotations

from .common import new_figure, png_bytes, save_figure

__all__ = ["new_figure", "png_bytes", "save_figure"]
