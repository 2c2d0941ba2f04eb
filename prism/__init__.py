"""PRISM: personalized refinement of imitation skills for manipulation via human instructions."""
import os
import sys
import time

# When this process began importing PRISM (a perf_counter reading): `prism run` counts its start-up
# (the command line's imports, the config, the run directory) in the wall time it reports.
IMPORT_STARTED = time.perf_counter()

# Headless offscreen rendering through EGL (Mesa) unless the user chose another GL backend.
# It must be set before mujoco is first imported anywhere; a script that imported mujoco first has
# its backend chosen without it (prism.sim.render says so if rendering then fails).
MUJOCO_IMPORTED_FIRST = "mujoco" in sys.modules and "MUJOCO_GL" not in os.environ
os.environ.setdefault("MUJOCO_GL", "egl")
# PyTorch's OpenMP threads (libgomp) spin about 300,000 rounds waiting for work before they sleep.
# Alone, that keeps the small ops of these networks fast; beside another job it burns the cores the
# other needs and both collapse; sleeping at once (OMP_WAIT_POLICY=PASSIVE) costs a job alone a
# quarter of its speed. A short spin holds both (docs/results.md, "Two jobs at once"). libgomp reads
# it when torch is first imported, so a script that imported torch before prism keeps the default
# (the training stages warn: warn_if_threads_spin).
TORCH_IMPORTED_FIRST = ("torch" in sys.modules and "OMP_WAIT_POLICY" not in os.environ
                        and "GOMP_SPINCOUNT" not in os.environ)
if "OMP_WAIT_POLICY" not in os.environ:
    os.environ.setdefault("GOMP_SPINCOUNT", "1000")


def warn_if_threads_spin() -> None:
    """Warn when this process's OpenMP threads kept libgomp's long spin (torch imported before
    prism, no wait policy set): two such jobs on one machine each ran at 0.17 of their speed alone
    (docs/results.md, "Two jobs at once")."""
    if TORCH_IMPORTED_FIRST:
        import warnings
        warnings.warn("torch was imported before prism, so PyTorch's OpenMP threads spin long between ops: "
                      "beside another job both slow down several-fold. Import prism before torch, or set "
                      "GOMP_SPINCOUNT=1000 in the environment before starting Python.", RuntimeWarning, stacklevel=3)

__version__ = "0.1.0"

# Gymnasium ids prism/PickToss-v0 and prism/PickPlaceUpright-v0 (entry-point strings only: mujoco
# and torch are imported when an env is made).
import prism.sim  # noqa: E402,F401
