#!/usr/bin/env bash
# Off-screen rendering needs Mesa's EGL (or OSMesa) on a machine with no display.
# Installs them when we are root and they are missing; otherwise only reports.
# EGL (VTK's default off-screen window) and OSMesa (the fallback)
pkgs="libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6"
missing=""
for p in $pkgs; do
  dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"
done
if [ -z "$missing" ]; then exit 0; fi
if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
  echo "installing system libraries for off-screen rendering:$missing"
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing) >/dev/null 2>&1 \
    || echo "warning: could not install$missing; rendering may be unavailable"
else
  echo "warning: missing system libraries for off-screen rendering:$missing (install with apt-get)"
fi
