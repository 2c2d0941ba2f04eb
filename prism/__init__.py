"""PRISM: personalized refinement of imitation skills for manipulation via human instructions."""
import os

# Headless offscreen rendering through EGL (Mesa) unless the user chose another GL backend.
# It must be set before mujoco is first imported anywhere.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
