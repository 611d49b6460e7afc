#!/usr/bin/env bash
# Set up (once) and run ARC Editor from a fresh clone.
#   bash scripts/dev.sh serve [arc-editor serve options]   # the editor on http://127.0.0.1:8080
#   bash scripts/dev.sh test  [pytest options]             # the whole test suite
# Set-up is idempotent: a virtualenv in .venv, the package (editable) with its test, plots,
# export and cluster extras (the tests draw the benchmark figures, read exported datasets back and
# run a benchmark sweep on a local Ray), and robosuite 1.5.2 with --no-deps (the Sawyer
# URDF and gripper meshes; a normal install would downgrade mink and numpy). `test` also
# installs Debian's chromium for the browser tests.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-python3}"
VENV=".venv"

setup() {
  if [ ! -x "$VENV/bin/python" ]; then
    "$PYTHON" -m venv "$VENV"
  fi
  local stamp="$VENV/.arc-editor-installed"
  if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ setup.py -nt "$stamp" ]; then
    "$VENV/bin/python" -m pip install -q --upgrade pip
    "$VENV/bin/python" -m pip install -q -e ".[test,plots,export,cluster]"
    "$VENV/bin/python" -m pip install -q --no-deps "robosuite==1.5.2"
    touch "$stamp"
  fi
}

ensure_chromium() {
  if [ -x /usr/bin/chromium ]; then return 0; fi
  if [ "$(id -u)" = "0" ]; then
    apt-get update -q >/dev/null && apt-get install -y -q chromium >/dev/null
  elif command -v sudo >/dev/null; then
    sudo apt-get update -q >/dev/null && sudo apt-get install -y -q chromium >/dev/null
  else
    echo "note: /usr/bin/chromium missing and no root: browser tests will be skipped" >&2
  fi
}

command="${1:-serve}"
shift || true
case "$command" in
  serve)
    setup
    exec "$VENV/bin/arc-editor" serve "$@"
    ;;
  test)
    setup
    ensure_chromium
    exec "$VENV/bin/python" -m pytest "$@"
    ;;
  *)
    echo "usage: bash scripts/dev.sh serve|test [options]" >&2
    exit 2
    ;;
esac
