"""Ctrl-C is not lost when it lands inside a __del__ (where Python drops exceptions)."""
import subprocess
import sys

SCRIPT = r"""
import os, signal, time
from prism.interrupt import INTERRUPTED, install_interrupt_handler, raise_if_interrupted

# as in a terminal: a job started in the background (nohup, `&`) inherits SIGINT ignored, and the
# handler rightly leaves an ignored SIGINT alone
signal.signal(signal.SIGINT, signal.default_int_handler)
install_interrupt_handler()

class Finalized:
    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.2)          # the handler runs here; its KeyboardInterrupt is dropped

Finalized()                     # collected at once: the interrupt is swallowed ("Exception ignored")
print("still running", INTERRUPTED.is_set(), flush=True)
try:
    raise_if_interrupted()
except KeyboardInterrupt:
    print("interrupted at the safe point", flush=True)
    raise SystemExit(130)
"""


def test_ctrl_c_inside_a_finalizer_is_raised_at_the_next_safe_point():
    r = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=60)
    assert "still running True" in r.stdout, r.stdout + r.stderr
    assert "interrupted at the safe point" in r.stdout
    assert r.returncode == 130
    assert "Exception ignored" in r.stderr      # Python did drop the first KeyboardInterrupt
