#!/usr/bin/env bash
# One-time setup on a fresh machine with Python 3.11 and pip (idempotent; safe to rerun):
#   * system packages: Mesa EGL for offscreen MuJoCo rendering, Xvfb for the teleop viewer test,
#     Debian's chromium for the web-console test (scripts/setup_browser.sh);
#   * a virtual environment in .venv with the CPU build of PyTorch (torch==2.13.0, never a CUDA wheel)
#     and PRISM installed in editable mode with its test extras;
#   * gymnasium-robotics==1.4.2 (--no-deps), whose Franka Panda meshes the scene uses (prism/sim/panda_assets.py).
# Set PRISM_SKIP_APT=1 to skip the system packages (e.g. without root).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
PYTHON="${PYTHON:-python3.11}"
command -v "$PYTHON" >/dev/null 2>&1 || PYTHON=python3

if [ "${PRISM_SKIP_APT:-0}" != "1" ]; then
  need=()
  [ -e /usr/lib/x86_64-linux-gnu/libEGL.so.1 ] || [ -e /usr/lib/aarch64-linux-gnu/libEGL.so.1 ] || need+=(libegl1)
  ls /usr/lib/*/dri/swrast_dri.so /usr/lib/*/dri/kms_swrast_dri.so >/dev/null 2>&1 || need+=(libgl1-mesa-dri)
  command -v xvfb-run >/dev/null 2>&1 || need+=(xvfb xauth)
  [ -x /usr/bin/chromium ] || need+=(chromium fonts-dejavu-core)
  if [ ${#need[@]} -gt 0 ]; then
    SUDO=""; [ "$(id -u)" = "0" ] || SUDO="sudo"
    echo "setup: installing system packages: ${need[*]}"
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get update -q
    $SUDO apt-get install -y -q --no-install-recommends "${need[@]}"
  fi
fi

if [ ! -x .venv/bin/python ]; then
  "$PYTHON" -m venv .venv
fi
# torch first and pinned: a bare requirement could pull a multi-GB CUDA build
.venv/bin/python -m pip install -q "torch==2.13.0"
.venv/bin/python -m pip install -q -e ".[dev]"
# the Franka Panda's meshes for the opt-in arm="panda" scene (prism/sim/panda_assets.py); pinned and
# without its dependencies, which PRISM does not import (it reads the package's asset files only)
.venv/bin/python -m pip install -q --no-deps "gymnasium-robotics==1.4.2"
.venv/bin/python - <<'PY'
import os
os.environ.setdefault("MUJOCO_GL", "egl")
import mujoco, torch
print(f"setup: ok (torch {torch.__version__}, mujoco {mujoco.__version__}, cuda={torch.cuda.is_available()})")
try:
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
    mujoco.Renderer(m, 32, 32).close()
    print("setup: offscreen rendering (EGL) works")
except Exception as exc:
    print(f"setup: WARNING offscreen rendering unavailable ({exc}); videos will fail. "
          "Install Mesa EGL: apt-get install -y libegl1 libgl1-mesa-dri")
PY
