#!/usr/bin/env bash
# Creates (or refreshes) the project's virtual environment in $VENV (default .venv) with every
# runtime and test dependency: torch 2.13.0 CPU first (so pip never pulls a CUDA build), then
# requirements*.txt (requirements-ros.txt only without an rclpy of the system's, see below),
# then Debian's ament_copyright linked in (it is not on PyPI).
# Usage: scripts/setup_env.sh   (idempotent; skips pip when the requirement files are unchanged)
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VENV:-.venv}
PYTHON=${PYTHON:-python3}

if [ ! -x "$VENV/bin/python" ]; then
  "$PYTHON" -m venv "$VENV"
fi

# rclpy and the message packages come from PyPI (requirements-ros.txt) unless the venv already
# sees an rclpy outside itself: a sourced apt Jazzy (PYTHONPATH under /opt/ros) or a venv made
# with --system-site-packages. That rclpy matches the installed ROS; a PyPI one would shadow it.
system_rclpy=$("$VENV/bin/python" -c 'import importlib.util as u, os, sys
spec = u.find_spec("rclpy")
path = os.path.realpath(spec.origin) if spec is not None and spec.origin else ""
print("" if path.startswith(os.path.realpath(sys.prefix) + os.sep) else path)')
requirements=(requirements.txt requirements-test.txt)
if [ -n "$system_rclpy" ]; then
  echo "setup_env: using the rclpy at $system_rclpy, not requirements-ros.txt" >&2
else
  requirements+=(requirements-ros.txt)
fi

stamp="$VENV/.requirements.sha256"
want=$(cat "${requirements[@]}" | sha256sum | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  "$VENV/bin/pip" install -q --disable-pip-version-check 'torch==2.13.0'
  "$VENV/bin/pip" install -q --disable-pip-version-check "${requirements[@]/#/--requirement=}"
  echo "$want" > "$stamp"
fi

# ament_copyright (and its ament_lint base) ship only as Debian/ROS packages.
if ! "$VENV/bin/python" -c 'import ament_copyright.main' 2>/dev/null; then
  dist=/usr/lib/python3/dist-packages
  if [ ! -d "$dist/ament_copyright" ]; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
      apt-get update -qq && apt-get install -y -qq python3-ament-copyright >/dev/null
    else
      echo "setup_env: install Debian's python3-ament-copyright (needs root)" >&2
      exit 2
    fi
  fi
  site=$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
  for entry in "$dist"/ament_copyright "$dist"/ament_copyright-*info "$dist"/ament_lint "$dist"/ament_lint-*info; do
    [ -e "$entry" ] && ln -sfn "$entry" "$site/$(basename "$entry")"
  done
  "$VENV/bin/python" -c 'import ament_copyright.main'
fi
