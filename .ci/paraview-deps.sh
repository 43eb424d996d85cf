#!/usr/bin/env bash
# ParaView's own Python (pvpython) and a virtual X server, to read exports as a ParaView user
# does (`make check-paraview`). Debian/Ubuntu packages: paraview, xvfb. Installs them when we
# are root and they are missing; otherwise says how, and exits 1.
set -u
missing=""
command -v pvpython >/dev/null 2>&1 || missing="$missing paraview"
command -v xvfb-run >/dev/null 2>&1 || missing="$missing xvfb"
if [ -z "$missing" ]; then exit 0; fi
if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
  echo "installing$missing (ParaView check)"
  if (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing) >/dev/null 2>&1; then
    exit 0
  fi
  echo "error: could not install$missing with apt-get" >&2
  exit 1
fi
echo "error: missing$missing; install with: sudo apt-get install$missing" >&2
exit 1
