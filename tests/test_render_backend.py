"""intercalate.render.backend: the off-screen set-up (EGL, else OSMesa), and clear errors naming
the packages when neither works -- never a segfault or a silent fallback."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from intercalate.render import backend


def _env(**changes):
    env = dict(os.environ)
    for k, v in changes.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    return env


def test_backend_is_usable_here():
    info = backend.ensure_offscreen()
    assert info.window_class in ("vtkEGLRenderWindow", "vtkOSOpenGLRenderWindow")
    assert os.environ["VTK_DEFAULT_OPENGL_WINDOW"] == info.window_class
    text, works = backend.report(run_probe=False)
    assert "libegl1" in text and "libosmesa6" in text


def test_forced_bad_backend_is_a_clear_error_not_a_segfault(exported, tmp_path):
    _, files = exported
    # the X window with no display: VTK alone would fall back or crash
    cp = subprocess.run(
        [
            sys.executable,
            "-m",
            "intercalate.render",
            files.snapshots[0],
            "-o",
            str(tmp_path / "x.png"),
            "--backend",
            "x",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(DISPLAY=None),
    )
    assert cp.returncode == 1, (cp.returncode, cp.stderr)
    assert "off-screen rendering is not available" in cp.stderr
    assert "x (vtkXOpenGLRenderWindow)" in cp.stderr
    assert not (tmp_path / "x.png").exists()


def test_broken_egl_names_the_packages(tmp_path):
    # glvnd finds no EGL vendor library: what a machine without libegl-mesa0 looks like
    code = (
        "from intercalate.render import backend\n"
        "try:\n"
        "    backend.ensure_offscreen()\n"
        "except backend.RenderBackendError as e:\n"
        "    print(e)\n"
        "    raise SystemExit(3)\n"
    )
    cp = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(__EGL_VENDOR_LIBRARY_DIRS="/nonexistent", INTERCALATE_RENDER_BACKEND="egl"),
    )
    assert cp.returncode == 3, (cp.returncode, cp.stdout, cp.stderr)
    assert "egl (vtkEGLRenderWindow)" in cp.stdout
    assert "libegl1" in cp.stdout and "libegl-mesa0" in cp.stdout


def test_unknown_backend_name():
    with pytest.raises(backend.RenderBackendError, match="unknown render backend"):
        backend.ensure_offscreen("vulkan")


def test_missing_packages_are_those_whose_libraries_are_not_found():
    found = {p: f"/usr/lib/{lib}" for p, lib in backend.LIBRARIES.items()}
    assert all(backend.missing_packages(b, found) == [] for b in backend.PACKAGES)
    no_mesa = {**found, "libegl-mesa0": None, "libosmesa6": None}
    assert backend.missing_packages("egl", no_mesa) == ["libegl-mesa0"]
    assert backend.missing_packages("osmesa", no_mesa) == ["libosmesa6"]
    assert backend.missing_packages("x", {}) == list(backend.PACKAGES["x"])
    assert set(backend.LIBRARIES) == {p for ps in backend.PACKAGES.values() for p in ps}
    assert set(backend.AUTO_ORDER) <= set(backend.PACKAGES)
