#!/usr/bin/env bash
# Installs what the web-console end-to-end test (tests/test_web.py) needs:
#   * Debian's `chromium` package (/usr/bin/chromium) -- Playwright's own browser download
#     cannot work without general internet access, so we drive the distro browser instead;
#   * Playwright for Python into the project venv (.venv), used only as a driver.
# Idempotent: does nothing for parts that are already present. Runs as root (or with sudo).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PY="${PRISM_PYTHON:-$ROOT/.venv/bin/python}"
if [ ! -x "$PY" ]; then PY="$(command -v python3)"; fi

SUDO=""
if [ "$(id -u)" != "0" ]; then
    if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
        echo "setup_browser.sh: need root (or sudo) to apt-get install chromium" >&2; fi
fi

if [ ! -x /usr/bin/chromium ]; then
    echo "setup_browser.sh: installing Debian chromium ..."
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get update -q
    $SUDO apt-get install -y -q --no-install-recommends chromium fonts-dejavu-core
fi

if ! "$PY" -c "import playwright.sync_api" >/dev/null 2>&1; then
    echo "setup_browser.sh: installing playwright (python) into $PY ..."
    "$PY" -m pip install -q playwright
fi

/usr/bin/chromium --version || true
"$PY" -c "import playwright; from importlib.metadata import version; print('playwright', version('playwright'))"
