"""Feedback channels: how a person (or a stand-in) answers at a human-feedback checkpoint.

Every channel implements :class:`~prism.personalize.types.FeedbackChannel`:
``request(checkpoint) -> Feedback``, ``progress(info)`` and ``close()``.

* :class:`CLIFeedback` -- prints a checkpoint summary to a terminal and reads one line: an empty
  line means *no feedback* (keep going), ``accept`` accepts the current best policy and stops the
  loop, anything else is feedback text.  End of input counts as no feedback with
  ``source="timeout"`` (nobody answered).
* :class:`FileFeedback` -- scripted answers from a YAML file, for unattended runs::

      # feedback.yaml: checkpoint (cycle number, 1-based) -> text, or "accept"
      1: "It still tosses the cube; put it down gently on the mark."
      cycle-2: "Place it more precisely."     # "cycle-N", "cycle_N", "cycle N" and "N" also work
      3: accept
      4: {text: "Looks fine.", accept: true}  # the long form

  A checkpoint without an entry gets empty feedback.  A missing file, bad YAML or a wrong schema
  raises :class:`FeedbackFileError` naming the file (when the channel is created, not mid-run).
* :class:`SimulatedFeedback` -- a :class:`~prism.personalize.simulated_user.SimulatedUser`
  (benchmarks, the offline default).
* ``"web"`` -- :class:`prism.web.server.WebFeedback` (imported lazily by
  :func:`make_feedback_channel`).
"""
from __future__ import annotations

import os
import re
import sys
from typing import IO, Any

from prism.errors import FeedbackError
from prism.personalize.simulated_user import SimulatedUser
from prism.personalize.types import Checkpoint, Feedback

__all__ = ["CLIFeedback", "FileFeedback", "SimulatedFeedback", "FeedbackFileError", "FeedbackChannelError",
           "make_feedback_channel", "format_checkpoint", "format_progress", "sparkline",
           "CHANNELS", "ACCEPT_WORDS"]

CHANNELS = ("cli", "file", "simulated", "web")
ACCEPT_WORDS = frozenset({"accept", "accepted", "/accept", ":accept"})
_SPARK = "▁▂▃▄▅▆▇█"


class FeedbackChannelError(FeedbackError, RuntimeError):
    """A feedback channel cannot be created (unknown name, missing dependency, bad arguments)."""


class FeedbackFileError(FeedbackError, ValueError):
    """A feedback file is missing, not valid YAML, or does not follow the schema."""


def _is_accept(text: str) -> bool:
    return text.strip().lower().rstrip(".!") in ACCEPT_WORDS


# ----------------------------------------------------------------------------------------------
# text rendering
# ----------------------------------------------------------------------------------------------

def sparkline(values: list[float], width: int = 24) -> str:
    """Values as a compact block-character sparkline (resampled to at most ``width`` characters)."""
    vals = [float(v) for v in values if v is not None and float(v) == float(v)]
    if not vals:
        return ""
    if len(vals) > width:
        step = len(vals) / width
        vals = [vals[int(i * step)] for i in range(width)]
    lo, hi = min(vals), max(vals)
    if hi - lo < 1e-12:
        return _SPARK[3] * len(vals)
    return "".join(_SPARK[min(len(_SPARK) - 1, int((v - lo) / (hi - lo) * (len(_SPARK) - 1) + 0.5))]
                   for v in vals)


def _pct(v: Any) -> str:
    try:
        return f"{100.0 * float(v):5.1f}%"
    except (TypeError, ValueError):
        return "    - "


def _steps(v: Any) -> str:
    try:
        n = float(v)
    except (TypeError, ValueError):
        return "-"
    for unit, div in (("G", 1e9), ("M", 1e6), ("k", 1e3)):
        if abs(n) >= div:
            return f"{n / div:.1f}{unit}"
    return f"{n:.0f}"


def _path(run_dir: str, p: str) -> str:
    if not p:
        return p
    return p if os.path.isabs(p) or not run_dir else os.path.join(run_dir, p)


def format_checkpoint(cp: Checkpoint, code_lines: int = 12) -> str:
    """The text a CLI user sees at a checkpoint."""
    out = [f"=== checkpoint {cp.cycle} (after iteration {cp.iteration}) ===",
           f"instruction: {cp.instruction}"]
    if cp.feedback_history:
        out.append("your feedback so far:")
        out.extend(f"  {i + 1}. {t if t else '(none)'}" for i, t in enumerate(cp.feedback_history))
    out.append("")
    if cp.metrics:
        out.append(f"{'iter':>4}  {'success':>7}  {'place':>7}  {'upright':>7}  {'steps':>7}  failure modes")
        for m in cp.metrics:
            fm = m.get("failure_modes") or {}
            top = sorted(((k, v) for k, v in fm.items() if isinstance(v, (int, float)) and v > 0),
                         key=lambda kv: -kv[1])[:3]
            fms = ", ".join(f"{k} {100 * v:.0f}%" for k, v in top) or "-"
            out.append(f"{m.get('iteration', '?')!s:>4}  {_pct(m.get('success'))}  {_pct(m.get('place_success'))}  "
                       f"{_pct(m.get('upright_success'))}  {_steps(m.get('env_steps')):>7}  {fms}")
    else:
        out.append("(no finished iterations yet)")
    if cp.reward_curves:
        out.append("")
        out.append("reward components of the current best (over training):")
        width = max(len(k) for k in cp.reward_curves)
        for name, vals in cp.reward_curves.items():
            nums = [float(v) for v in vals if v is not None]
            if nums:
                out.append(f"  {name:<{width}}  {sparkline(nums)}  min {min(nums):.3g}  "
                           f"mean {sum(nums) / len(nums):.3g}  max {max(nums):.3g}  last {nums[-1]:.3g}")
            else:
                out.append(f"  {name:<{width}}  (no values)")
    if cp.videos:
        out.append("")
        for key in ("success", "failure"):
            if cp.videos.get(key):
                label = "current best" if key == "success" else "a failure"
                out.append(f"video of {label}: {_path(cp.run_dir, cp.videos[key])}")
        for key, p in cp.videos.items():
            if key not in ("success", "failure") and p:
                out.append(f"video ({key}): {_path(cp.run_dir, p)}")
    code_path = getattr(cp, "best_code_path", "") or ""
    if code_path:
        out.append(f"best reward code: {_path(cp.run_dir, code_path)}")
    elif cp.best_code:
        lines = cp.best_code.rstrip("\n").splitlines()
        body = [ln for ln in lines if not ln.startswith("# prism-offline-spec:")]
        out.append("best reward code" + (f" (run dir {cp.run_dir})" if cp.run_dir else "") + ":")
        out.extend("  | " + ln for ln in body[:code_lines])
        if len(body) > code_lines:
            out.append(f"  | ... ({len(body) - code_lines} more lines)")
    elif cp.run_dir:
        out.append(f"run directory: {cp.run_dir}")
    return "\n".join(out)


def format_progress(info: dict) -> str:
    """One compact status line from a progress dict."""
    parts = [f"[{info.get('stage', '?')}]"]
    if info.get("iteration") is not None:
        parts.append(f"iter {info['iteration']}")
    if info.get("candidate") is not None:
        c = info["candidate"]
        n = info.get("num_candidates")
        parts.append(f"cand {c}/{n}" if n is not None else f"cand {c}")
    if info.get("env_steps") is not None:
        parts.append(f"steps {_steps(info['env_steps'])}")
    if info.get("success") is not None:
        parts.append(f"success {_pct(info['success']).strip()}")
    eta = info.get("eta_s")
    if isinstance(eta, (int, float)) and eta == eta:
        m, s = divmod(int(max(eta, 0)), 60)
        parts.append(f"eta {m}m{s:02d}s" if m else f"eta {s}s")
    if info.get("message"):
        parts.append(str(info["message"]))
    return " ".join(parts)


# ----------------------------------------------------------------------------------------------
# channels
# ----------------------------------------------------------------------------------------------

class CLIFeedback:
    """Terminal channel; streams default to ``sys.stdin`` / ``sys.stdout`` at call time."""

    name = "cli"

    def __init__(self, stream_in: IO[str] | None = None, stream_out: IO[str] | None = None,
                 prompt: str = "feedback (empty = continue, 'accept' = stop)> "):
        self._in = stream_in
        self._out = stream_out
        self.prompt = prompt
        self._eof = False

    @property
    def stream_in(self) -> IO[str]:
        return self._in if self._in is not None else sys.stdin

    @property
    def stream_out(self) -> IO[str]:
        return self._out if self._out is not None else sys.stdout

    def _write(self, text: str) -> None:
        out = self.stream_out
        out.write(text)
        try:
            out.flush()
        except (AttributeError, ValueError, OSError):
            pass

    def request(self, checkpoint: Checkpoint) -> Feedback:
        self._write(format_checkpoint(checkpoint) + "\n\n" + self.prompt)
        if self._eof:
            line = ""
        else:
            try:
                line = self.stream_in.readline()
            except (OSError, ValueError):
                line = ""
        if line == "":                           # end of input: nobody is there to answer
            self._eof = True
            self._write("\n(no input: continuing without feedback)\n")
            return Feedback(text="", accept=False, source="timeout")
        text = line.strip()
        if _is_accept(text):
            self._write("accepted: keeping the current best policy\n")
            return Feedback(text="", accept=True, source="human")
        return Feedback(text=text, accept=False, source="human")

    def progress(self, info: dict) -> None:
        self._write(format_progress(info) + "\n")

    def close(self) -> None:
        pass                                      # the streams belong to the caller


_KEY_RE = re.compile(r"^\s*(?:cycle|checkpoint)?[\s_-]*(\d+)\s*$", re.IGNORECASE)


class FileFeedback:
    """Scripted answers from a YAML mapping ``cycle -> text | "accept" | {text, accept}``."""

    name = "file"

    def __init__(self, path: str | os.PathLike):
        self.path = os.fspath(path)
        self.entries = self._load(self.path)

    @staticmethod
    def _load(path: str) -> dict[int, Feedback]:
        import yaml

        try:
            with open(path, encoding="utf-8") as f:
                raw = f.read()
        except FileNotFoundError:
            raise FeedbackFileError(f"feedback file {path}: not found") from None
        except OSError as e:
            raise FeedbackFileError(f"feedback file {path}: cannot be read ({e})") from None
        try:
            data = yaml.safe_load(raw)
        except yaml.YAMLError as e:
            raise FeedbackFileError(f"feedback file {path}: not valid YAML: {e}") from None
        if data is None:
            return {}
        if not isinstance(data, dict):
            raise FeedbackFileError(f"feedback file {path}: expected a mapping of checkpoint number -> "
                                    f"feedback text (e.g. '1: place it more precisely'), got "
                                    f"{type(data).__name__}")
        entries: dict[int, Feedback] = {}
        for key, value in data.items():
            cycle = FileFeedback._cycle(path, key)
            if cycle in entries:
                raise FeedbackFileError(f"feedback file {path}: checkpoint {cycle} is given twice (key {key!r})")
            entries[cycle] = FileFeedback._entry(path, key, value)
        return entries

    @staticmethod
    def _cycle(path: str, key: Any) -> int:
        if isinstance(key, bool):
            raise FeedbackFileError(f"feedback file {path}: key {key!r} is not a checkpoint number")
        if isinstance(key, int):
            n = key
        elif isinstance(key, str) and _KEY_RE.match(key):
            n = int(_KEY_RE.match(key).group(1))
        else:
            raise FeedbackFileError(f"feedback file {path}: key {key!r} is not a checkpoint number "
                                    "(use 1, 2, ... or 'cycle-1', 'cycle-2', ...)")
        if n < 1:
            raise FeedbackFileError(f"feedback file {path}: key {key!r}: checkpoints are numbered from 1")
        return n

    @staticmethod
    def _entry(path: str, key: Any, value: Any) -> Feedback:
        if value is None:
            return Feedback(text="", accept=False, source="file")
        if isinstance(value, str):
            if _is_accept(value):
                return Feedback(text="", accept=True, source="file")
            return Feedback(text=value.strip(), accept=False, source="file")
        if isinstance(value, dict):
            extra = set(value) - {"text", "accept"}
            if extra:
                raise FeedbackFileError(f"feedback file {path}: entry {key!r} has unknown fields "
                                        f"{sorted(map(str, extra))}; allowed: text, accept")
            text = value.get("text", "")
            accept = value.get("accept", False)
            if text is None:
                text = ""
            if not isinstance(text, str):
                raise FeedbackFileError(f"feedback file {path}: entry {key!r}: text must be a string")
            if not isinstance(accept, bool):
                raise FeedbackFileError(f"feedback file {path}: entry {key!r}: accept must be true or false")
            return Feedback(text=text.strip(), accept=accept, source="file")
        raise FeedbackFileError(f"feedback file {path}: entry {key!r} must be a string, 'accept', or "
                                f"{{text: ..., accept: ...}}; got {type(value).__name__}")

    def request(self, checkpoint: Checkpoint) -> Feedback:
        fb = self.entries.get(int(checkpoint.cycle))
        if fb is None:
            return Feedback(text="", accept=False, source="file")
        return Feedback(text=fb.text, accept=fb.accept, source="file")

    def progress(self, info: dict) -> None:
        pass

    def close(self) -> None:
        pass


class SimulatedFeedback:
    """A simulated user as a feedback channel: a :class:`SimulatedUser` or a
    :class:`~prism.personalize.simulated_person.SimulatedPerson` (anything with ``feedback(checkpoint)``)."""

    name = "simulated"

    def __init__(self, user: SimulatedUser | None = None):
        self.user = user if user is not None else SimulatedUser()
        self.log: list[tuple[int, Feedback]] = []

    def request(self, checkpoint: Checkpoint) -> Feedback:
        fb = self.user.feedback(checkpoint)
        self.log.append((checkpoint.cycle, fb))
        return fb

    def progress(self, info: dict) -> None:
        pass

    def close(self) -> None:
        pass


def _web_channel(**kwargs):
    try:
        from prism.web.server import WebFeedback  # noqa: PLC0415 - optional, heavy
    except ImportError as first:
        try:
            from prism.web import WebFeedback  # noqa: PLC0415
        except ImportError:
            raise FeedbackChannelError(
                "the 'web' feedback channel needs prism.web.server.WebFeedback, which could not be "
                f"imported ({first}); use 'cli', 'file' or 'simulated' instead") from None
    return WebFeedback(**kwargs)


def make_feedback_channel(name: str, **kwargs):
    """A channel by name: ``cli`` (stream_in, stream_out, prompt), ``file`` (path), ``simulated``
    (user, or SimulatedUser's intent / seed / noise), ``web`` (passed to WebFeedback)."""
    key = (name or "").strip().lower()
    try:
        if key == "cli":
            return CLIFeedback(**kwargs)
        if key == "file":
            if "path" not in kwargs:
                raise FeedbackChannelError("the 'file' feedback channel needs path=<feedback.yaml>")
            return FileFeedback(**kwargs)
        if key == "simulated":
            user = kwargs.pop("user", None)
            if user is None:
                user = SimulatedUser(**kwargs)
            elif kwargs:
                raise FeedbackChannelError(f"pass either user= or SimulatedUser arguments, not both "
                                           f"(got {sorted(kwargs)})")
            return SimulatedFeedback(user)
        if key == "web":
            return _web_channel(**kwargs)
    except TypeError as e:
        raise FeedbackChannelError(f"bad arguments for the '{key}' feedback channel: {e}") from None
    raise FeedbackChannelError(f"unknown feedback channel {name!r}; choose one of {', '.join(CHANNELS)}")
