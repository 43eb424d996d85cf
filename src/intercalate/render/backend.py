"""Off-screen rendering set-up: pick VTK's window class, probe it safely, explain failures.

VTK (9.4 and later wheels) chooses its OpenGL window when the first window is created, from
``VTK_DEFAULT_OPENGL_WINDOW``. On a machine with no display the choices are

* ``vtkEGLRenderWindow`` (``egl``, the default here) on Mesa: Debian packages
  ``libegl1 libegl-mesa0 libgl1-mesa-dri``;
* ``vtkOSOpenGLRenderWindow`` (``osmesa``, the fallback): ``libosmesa6``.

A window class whose libraries are missing can crash the process (VTK dereferences a null
function pointer: a segfault, not an exception). So before the first window is created in
this process, :func:`ensure_offscreen` opens a tiny window in a *child* process; only when
that worked is the same class used here. When nothing works, :class:`RenderBackendError`
says which libraries are missing and how to install them.

Environment
-----------
``INTERCALATE_RENDER_BACKEND``
    ``auto`` (default: EGL, then OSMesa), ``egl``, ``osmesa`` or ``x`` (an X display).
    A forced backend is not replaced by another.
``INTERCALATE_RENDER_PROBE=0``
    Skip the child-process probe (trust the set-up; saves about a second per process).

Command line: ``intercalate render --check`` prints what is there and what is
missing (``--install`` runs ``apt-get install`` for the missing packages when root).
"""

from __future__ import annotations

import glob
import os
import re
import shutil
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field

__all__ = [
    "BACKENDS",
    "PACKAGES",
    "RenderBackendError",
    "BackendInfo",
    "ensure_offscreen",
    "probe",
    "system_libraries",
    "missing_packages",
    "report",
]

#: Short names of VTK's OpenGL window classes.
BACKENDS = {
    "egl": "vtkEGLRenderWindow",
    "osmesa": "vtkOSOpenGLRenderWindow",
    "x": "vtkXOpenGLRenderWindow",
}
#: Debian packages each backend needs.
PACKAGES = {
    "egl": ("libegl1", "libegl-mesa0", "libgl1-mesa-dri"),
    "osmesa": ("libosmesa6",),
    "x": ("libgl1", "libglx-mesa0", "libgl1-mesa-dri"),
}
#: The shared library (or driver file) each package provides, as looked for here.
LIBRARIES = {
    "libegl1": "libEGL.so.1",
    "libegl-mesa0": "libEGL_mesa.so.0",
    "libgl1-mesa-dri": "swrast_dri.so",
    "libosmesa6": "libOSMesa.so.8",
    "libgl1": "libGL.so.1",
    "libglx-mesa0": "libGLX_mesa.so.0",
}
AUTO_ORDER = ("egl", "osmesa")
ENV_BACKEND = "INTERCALATE_RENDER_BACKEND"
ENV_PROBE = "INTERCALATE_RENDER_PROBE"
PROBE_TIMEOUT = 120.0

_PROBE_CODE = r"""
import sys
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (registers the OpenGL window factory)
from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow, vtkWindowToImageFilter
w = vtkRenderWindow()
w.SetOffScreenRendering(1)
w.SetSize(8, 8)
r = vtkRenderer()
r.SetBackground(1.0, 0.0, 0.0)
w.AddRenderer(r)
w.Render()
grab = vtkWindowToImageFilter()
grab.SetInput(w)
grab.ReadFrontBufferOff()
grab.Update()
px = grab.GetOutput().GetPointData().GetScalars()
rgb = px.GetTuple(0) if px is not None and px.GetNumberOfTuples() == 64 else (0, 0, 0)
ok = rgb[0] > 200 and rgb[1] < 50
print("INTERCALATE_PROBE", w.GetClassName(), int(ok), flush=True)
w.Finalize()
"""


class RenderBackendError(RuntimeError):
    """Off-screen rendering is not available; the message says why and what to install."""


@dataclass
class BackendInfo:
    """The window class in use, and how it was chosen."""

    name: str
    window_class: str
    probed: bool
    notes: list = field(default_factory=list)


_chosen: BackendInfo | None = None


# ----------------------------------------------------------------------------- libraries
def _ldconfig_names() -> set | None:
    exe = shutil.which("ldconfig") or (
        "/sbin/ldconfig" if os.path.exists("/sbin/ldconfig") else None
    )
    if exe is None:
        return None
    try:
        out = subprocess.run([exe, "-p"], capture_output=True, text=True, timeout=20).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return {line.split()[0] for line in out.splitlines()[1:] if line.strip()}


def _dri_dirs() -> list:
    dirs = [d for d in os.environ.get("LIBGL_DRIVERS_PATH", "").split(":") if d]
    dirs += glob.glob("/usr/lib/*/dri") + ["/usr/lib/dri", "/usr/lib64/dri"]
    return dirs


def _find_library(name: str, cache) -> str | None:
    if name.endswith("_dri.so"):
        for d in _dri_dirs():
            for cand in (name, "kms_swrast_dri.so", "libgallium_dri.so"):
                p = os.path.join(d, cand)
                if os.path.exists(p):
                    return p
        return None
    if cache is not None and name in cache:
        return name
    for d in (
        "/lib/x86_64-linux-gnu",
        "/usr/lib/x86_64-linux-gnu",
        "/lib/aarch64-linux-gnu",
        "/usr/lib/aarch64-linux-gnu",
        "/usr/lib64",
        "/usr/lib",
        "/lib64",
        "/lib",
    ):
        p = os.path.join(d, name)
        if os.path.exists(p):
            return p
    for d in os.environ.get("LD_LIBRARY_PATH", "").split(":"):
        if d and os.path.exists(os.path.join(d, name)):
            return os.path.join(d, name)
    return None


def system_libraries() -> dict:
    """For each package of :data:`LIBRARIES`: where its library was found (None: missing)."""
    cache = _ldconfig_names()
    return {pkg: _find_library(lib, cache) for pkg, lib in LIBRARIES.items()}


def missing_packages(backend: str = "egl", libs: dict | None = None) -> list:
    """Debian packages a backend needs whose libraries are not found."""
    libs = system_libraries() if libs is None else libs
    return [p for p in PACKAGES[backend] if not libs.get(p)]


def _install_hint(pkgs) -> str:
    return f"sudo apt-get install -y {' '.join(pkgs)}" if pkgs else ""


# ----------------------------------------------------------------------------- probing
_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def _vtk_messages(stderr: str, limit: int = 6) -> list:
    seen, out = set(), []
    for line in _ANSI.sub("", stderr).splitlines():
        m = re.search(r"(WARN|ERR)\|\s*(.*)", line)
        msg = (m.group(2) if m else line).strip()
        msg = re.sub(r"\(0x[0-9a-f]+\)", "", msg)
        if msg and msg not in seen and not msg.startswith("Traceback"):
            seen.add(msg)
            out.append(msg)
    return out[-limit:]


@dataclass
class ProbeResult:
    backend: str
    requested_class: str
    window_class: str | None
    ok: bool
    returncode: int | None
    messages: list

    def describe(self) -> str:
        """The probe's outcome for a report: the backend and OK, or what went wrong (with
        VTK's messages on further lines)."""
        if self.ok:
            return f"{self.backend}: OK ({self.window_class})"
        if self.returncode is None:
            what = f"timed out after {PROBE_TIMEOUT:.0f} s"
        elif self.returncode < 0:
            what = f"crashed (signal {-self.returncode}) while opening an off-screen window"
        elif self.window_class and self.window_class != self.requested_class:
            what = (
                f"VTK could not create {self.requested_class} and fell back to {self.window_class}"
            )
        elif self.window_class:
            what = "opened a window but rendered nothing (blank pixels)"
        else:
            what = f"failed (exit code {self.returncode})"
        msg = f"{self.backend} ({self.requested_class}): {what}"
        if self.messages:
            msg += "\n      VTK said: " + "\n                ".join(self.messages)
        return msg


def probe(backend: str, *, timeout: float = PROBE_TIMEOUT, env: dict | None = None) -> ProbeResult:
    """Open an 8x8 off-screen window with ``backend`` in a child process and render once."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose from {', '.join(BACKENDS)}")
    cls = BACKENDS[backend]
    child_env = dict(os.environ if env is None else env)
    child_env["VTK_DEFAULT_OPENGL_WINDOW"] = cls
    try:
        cp = subprocess.run(
            [sys.executable, "-c", _PROBE_CODE],
            capture_output=True,
            text=True,
            timeout=timeout,
            env=child_env,
            stdin=subprocess.DEVNULL,
        )
    except subprocess.TimeoutExpired as exc:
        err = exc.stderr.decode(errors="replace") if isinstance(exc.stderr, bytes) else ""
        return ProbeResult(backend, cls, None, False, None, _vtk_messages(err or ""))
    got, drew = None, False
    for line in cp.stdout.splitlines():
        if line.startswith("INTERCALATE_PROBE"):
            parts = line.split()
            got, drew = parts[1], parts[2] == "1"
    ok = cp.returncode == 0 and got == cls and drew
    msgs = _vtk_messages(cp.stderr)
    return ProbeResult(backend, cls, got, ok, cp.returncode, msgs)


def _requested() -> str:
    req = os.environ.get(ENV_BACKEND, "").strip().lower()
    if req:
        return req
    cls = os.environ.get("VTK_DEFAULT_OPENGL_WINDOW", "").strip()
    for name, c in BACKENDS.items():
        if c == cls:
            return name
    return "auto"


def ensure_offscreen(backend: str | None = None) -> BackendInfo:
    """Make sure off-screen rendering works in this process; call before any window exists.

    Chooses the window class (``backend``, else ``$INTERCALATE_RENDER_BACKEND``, else
    ``$VTK_DEFAULT_OPENGL_WINDOW``, else EGL then OSMesa), probes it in a child process, and
    sets ``VTK_DEFAULT_OPENGL_WINDOW`` and ``pyvista.OFF_SCREEN``. Done once per process.

    Raises
    ------
    RenderBackendError
        When no backend works, with the missing Debian packages and the command to install
        them.
    """
    global _chosen
    req = (backend or _requested()).lower()
    if _chosen is not None and req in ("auto", _chosen.name):
        return _chosen
    if req != "auto" and req not in BACKENDS:
        raise RenderBackendError(
            f"unknown render backend {req!r} (from {ENV_BACKEND} or the backend argument); "
            f"choose auto, {', '.join(BACKENDS)}"
        )
    candidates = AUTO_ORDER if req == "auto" else (req,)
    skip_probe = os.environ.get(ENV_PROBE, "1").strip() in ("0", "no", "false")
    results = []
    info = None
    if skip_probe:
        info = BackendInfo(
            candidates[0], BACKENDS[candidates[0]], False, [f"{ENV_PROBE}=0: not probed"]
        )
    else:
        for name in candidates:
            r = probe(name)
            results.append(r)
            if r.ok:
                info = BackendInfo(name, r.window_class, True, [x.describe() for x in results])
                break
    if info is None:
        raise RenderBackendError(_failure_message(req, results))
    os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = info.window_class
    import pyvista

    pyvista.OFF_SCREEN = True
    _chosen = info
    return info


def _failure_message(req: str, results) -> str:
    libs = system_libraries()
    lines = ["off-screen rendering is not available on this machine."]
    for r in results:
        lines.append("  - " + r.describe())
    names = [r.backend for r in results]
    missing = []
    for n in names:
        missing += [p for p in missing_packages(n, libs) if p not in missing]
    if missing:
        lines.append(f"Missing system libraries (Debian packages): {' '.join(missing)}.")
        lines.append(f"Install them with:  {_install_hint(missing)}")
        lines.append("(or run `bash .ci/system-deps.sh` as root in the repository)")
    else:
        want = sorted({p for n in names for p in PACKAGES[n]})
        lines.append(
            f"The libraries are present ({' '.join(want)}) but did not work: check the VTK "
            "messages above (a GPU driver in the way? try INTERCALATE_RENDER_BACKEND=osmesa)."
        )
    if "x" in names and not os.environ.get("DISPLAY"):
        lines.append("The x backend needs an X display, and $DISPLAY is not set.")
    if req != "auto":
        lines.append(f"{ENV_BACKEND}={req} forces this backend; unset it to try EGL, then OSMesa.")
    return "\n".join(lines)


# ----------------------------------------------------------------------------- report
def report(backends: Sequence[str] = AUTO_ORDER, *, run_probe: bool = True) -> tuple[str, bool]:
    """A human-readable report of the rendering set-up; ``(text, any backend works)``."""
    libs = system_libraries()
    lines = ["System libraries for off-screen rendering:"]
    for pkg, lib in LIBRARIES.items():
        lines.append(f"  {pkg:16s} {lib:18s} {libs.get(pkg) or 'MISSING'}")
    try:
        import vtkmodules

        lines.append(f"VTK {vtkmodules.__version__}; python {sys.executable}")
    except Exception as exc:  # pragma: no cover - vtk is a dependency
        lines.append(f"VTK cannot be imported: {exc}")
    works = False
    if run_probe:
        lines.append("Probes (child process, 8x8 window):")
        for b in backends:
            r = probe(b)
            works |= r.ok
            lines.append("  " + r.describe())
    missing = []
    for b in backends:
        missing += [p for p in missing_packages(b, libs) if p not in missing]
    if missing:
        lines.append(f"Missing: {' '.join(missing)}  ->  {_install_hint(missing)}")
    else:
        lines.append("All packages present.")
    return "\n".join(lines), works


def apt_install(pkgs: Sequence[str]) -> int:
    """Install Debian packages with ``apt-get`` (``update`` first), when run as root.

    Parameters
    ----------
    pkgs : sequence of str
        Package names (e.g. from :func:`missing_packages`).

    Returns
    -------
    int
        0 if there was nothing to install or it worked; 1 when not root or without
        ``apt-get`` (the command to run is printed to stderr); else ``apt-get``'s exit code.
    """
    if not pkgs:
        return 0
    if os.geteuid() != 0 or shutil.which("apt-get") is None:
        print(f"not root or no apt-get: run  {_install_hint(pkgs)}", file=sys.stderr)
        return 1
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    rc = subprocess.call(["apt-get", "update", "-qq"], env=env)
    if rc == 0:
        rc = subprocess.call(["apt-get", "install", "-y", "-qq", *pkgs], env=env)
    return rc
