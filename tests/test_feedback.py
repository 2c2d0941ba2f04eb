"""Feedback channels (CLI, file, simulated, factory) and the simulated user."""
from __future__ import annotations

import io
import sys
import types

import pytest

from prism.personalize.feedback import (CLIFeedback, FeedbackChannelError, FeedbackFileError, FileFeedback,
                                        SimulatedFeedback, format_progress, make_feedback_channel, sparkline)
from prism.personalize.offline_author import DEFAULT_INSTRUCTION, apply_feedback, parse_instruction
from prism.personalize.simulated_user import SimulatedUser, failure_category
from prism.personalize.types import Checkpoint, Feedback

CODE = "def compute_reward(state):\n" + "".join(f"    x{i} = {i}\n" for i in range(20)) + \
       "    return state['step'] * 0.0, {}\n"


def metrics_row(it, success, place, upright, **modes):
    return {"iteration": it, "success": success, "place_success": place, "upright_success": upright,
            "env_steps": 250_000 * (it + 1), "failure_modes": modes}


def checkpoint(metrics, cycle=1, history=(), videos=None, run_dir="runs/demo"):
    return Checkpoint(cycle=cycle, iteration=len(metrics), instruction=DEFAULT_INSTRUCTION, metrics=list(metrics),
                      reward_curves={"upright": [-0.5, -0.4, -0.2, -0.1], "place": [-0.5, -0.45, -0.3, -0.2]},
                      best_code=CODE, videos=dict(videos or {}), feedback_history=list(history), run_dir=run_dir)


TILTING = [metrics_row(0, 0.05, 0.4, 0.1, tilted=0.6, tossed=0.1, off_target=0.2),
           metrics_row(1, 0.20, 0.6, 0.3, tilted=0.5, tossed=0.05, off_target=0.1)]
TOSSING = [metrics_row(0, 0.0, 0.0, 0.9, tossed=0.8, tilted=0.1, never_grasped=0.05)]
MISSING = [metrics_row(0, 0.3, 0.3, 0.95, off_target=0.55, tilted=0.05)]
GOOD = [metrics_row(0, 0.4, 0.5, 0.8, tilted=0.2), metrics_row(1, 0.85, 0.9, 0.92, tilted=0.05)]


# ----------------------------------------------------------------------------------------------
# CLI
# ----------------------------------------------------------------------------------------------

def test_cli_shows_summary_and_reads_feedback():
    out = io.StringIO()
    ch = CLIFeedback(io.StringIO("place it more precisely\n"), out)
    cp = checkpoint(TILTING, videos={"success": "videos/best.mp4", "failure": "videos/fail.mp4"})
    fb = ch.request(cp)
    assert fb == Feedback(text="place it more precisely", accept=False, source="human")
    text = out.getvalue()
    assert "checkpoint 1" in text and DEFAULT_INSTRUCTION in text
    assert " 20.0%" in text and "tilted 50%" in text           # metrics table with failure modes
    assert "500.0k" in text                                     # env steps
    assert "upright" in text and "min -0.5" in text and "max -0.1" in text
    assert any(ch in text for ch in "▁█")                       # sparkline
    assert "runs/demo/videos/best.mp4" in text and "runs/demo/videos/fail.mp4" in text
    assert "def compute_reward(state):" in text and "more lines" in text


@pytest.mark.parametrize("line, expected", [
    ("accept\n", Feedback("", True, "human")),
    ("  Accept.  \n", Feedback("", True, "human")),
    ("\n", Feedback("", False, "human")),
    ("", Feedback("", False, "timeout")),                     # EOF
])
def test_cli_accept_empty_and_eof(line, expected):
    ch = CLIFeedback(io.StringIO(line), io.StringIO())
    assert ch.request(checkpoint(GOOD)) == expected


def test_cli_eof_stays_eof_and_progress_line():
    out = io.StringIO()
    ch = CLIFeedback(io.StringIO(""), out)
    assert ch.request(checkpoint([])).source == "timeout"
    assert ch.request(checkpoint([], cycle=2)).source == "timeout"
    assert "no finished iterations" in out.getvalue()
    ch.progress({"stage": "train", "iteration": 2, "candidate": 1, "num_candidates": 4,
                 "env_steps": 1_200_000, "eta_s": 200})
    last = out.getvalue().strip().splitlines()[-1]
    assert last == "[train] iter 2 cand 1/4 steps 1.2M eta 3m20s"
    ch.close()


def test_cli_defaults_to_sys_streams(monkeypatch):
    monkeypatch.setattr(sys, "stdin", io.StringIO("be gentler\n"))
    out = io.StringIO()
    monkeypatch.setattr(sys, "stdout", out)
    assert CLIFeedback().request(checkpoint(TILTING)).text == "be gentler"
    assert "checkpoint 1" in out.getvalue()


def test_sparkline_and_progress_helpers():
    assert sparkline([0, 1, 2, 3, 4, 5, 6, 7]) == "▁▂▃▄▅▆▇█"
    assert len(sparkline(list(range(100)), width=10)) == 10
    assert sparkline([]) == "" and len(sparkline([2.0, 2.0])) == 2
    assert format_progress({"stage": "author"}) == "[author]"


# ----------------------------------------------------------------------------------------------
# file
# ----------------------------------------------------------------------------------------------

def test_file_feedback_schema(tmp_path):
    p = tmp_path / "fb.yaml"
    p.write_text('1: "It still tosses the cube; put it down gently on the mark."\n'
                 'cycle-2: place it more precisely\n'
                 'cycle_4: accept\n'
                 '5: {text: "fine", accept: true}\n'
                 '6: null\n')
    ch = make_feedback_channel("file", path=p)
    assert isinstance(ch, FileFeedback)
    got = [ch.request(checkpoint([], cycle=c)) for c in range(1, 8)]
    assert got[0] == Feedback("It still tosses the cube; put it down gently on the mark.", False, "file")
    assert got[1] == Feedback("place it more precisely", False, "file")
    assert got[2] == Feedback("", False, "file")               # missing entry
    assert got[3] == Feedback("", True, "file")
    assert got[4] == Feedback("fine", True, "file")
    assert got[5] == Feedback("", False, "file")
    assert got[6] == Feedback("", False, "file")


def test_empty_file_means_no_feedback(tmp_path):
    p = tmp_path / "empty.yaml"
    p.write_text("")
    assert FileFeedback(p).request(checkpoint([])) == Feedback("", False, "file")


@pytest.mark.parametrize("content, fragment", [
    ("1: [unclosed\n", "not valid YAML"),
    ("- a\n- b\n", "expected a mapping"),
    ("one: text\n", "not a checkpoint number"),
    ("0: text\n", "numbered from 1"),
    ("1: a\ncycle-1: b\n", "given twice"),
    ("1: 42\n", "must be a string"),
    ("1: {text: a, mood: happy}\n", "unknown fields"),
    ("1: {text: a, accept: maybe}\n", "accept must be true or false"),
])
def test_file_feedback_errors_name_the_file(tmp_path, content, fragment):
    p = tmp_path / "bad.yaml"
    p.write_text(content)
    with pytest.raises(FeedbackFileError, match=fragment) as e:
        FileFeedback(p)
    assert str(p) in str(e.value)


def test_missing_file(tmp_path):
    with pytest.raises(FeedbackFileError, match="not found") as e:
        FileFeedback(tmp_path / "nope.yaml")
    assert "nope.yaml" in str(e.value)


# ----------------------------------------------------------------------------------------------
# simulated user
# ----------------------------------------------------------------------------------------------

def test_simulated_user_reports_the_dominant_failure():
    user = SimulatedUser(intent={"max_tilt_deg": 10.0, "place_tolerance_m": 0.02}, seed=0)
    tilt = user.feedback(checkpoint(TILTING))
    assert not tilt.accept and tilt.source == "simulated"
    assert any(w in tilt.text.lower() for w in ("tip", "upright", "vertical", "tilt"))
    assert "10 degrees" in tilt.text
    toss = user.feedback(checkpoint(TOSSING)).text.lower()
    assert any(w in toss for w in ("toss", "throw"))
    miss = user.feedback(checkpoint(MISSING)).text.lower()
    assert any(w in miss for w in ("mark", "target", "pad"))
    assert user.judge(checkpoint(MISSING))["category"] == "off_target"


def test_simulated_user_accepts_when_metrics_meet_intent():
    # the default user is demanding (the paper's final level); an easy-going one accepts 85 %
    assert not SimulatedUser(seed=3).feedback(checkpoint(GOOD)).accept
    user = SimulatedUser(intent={"accept_success": 0.8}, seed=3)
    fb = user.feedback(checkpoint(GOOD))
    assert fb.accept and fb.source == "simulated"
    picky = SimulatedUser(intent={"accept_success": 0.9})
    assert not picky.feedback(checkpoint(GOOD)).accept
    upright_picky = SimulatedUser(intent={"min_upright_success": 0.95})
    assert not upright_picky.feedback(checkpoint(GOOD)).accept
    patient = SimulatedUser(intent={"accept_success": 0.99, "max_cycles": 3})
    assert not patient.feedback(checkpoint(TILTING, cycle=2)).accept
    assert patient.feedback(checkpoint(TILTING, cycle=3)).accept


def test_simulated_user_is_deterministic_and_insists():
    cp = checkpoint(TILTING, cycle=2)
    a = [SimulatedUser(seed=s).feedback(cp).text for s in range(6)]
    b = [SimulatedUser(seed=s).feedback(cp).text for s in range(6)]
    assert a == b
    first = SimulatedUser(seed=1).feedback(checkpoint(TILTING, cycle=1)).text
    again = SimulatedUser(seed=1).feedback(checkpoint(TILTING, cycle=2, history=[first])).text
    assert "much" in again.lower() and "still" in again.lower()
    other = SimulatedUser(seed=1).feedback(checkpoint(TILTING, cycle=2, history=["place it more precisely"]))
    assert "much" not in other.text.lower()


def test_simulated_user_edge_cases():
    assert SimulatedUser().feedback(checkpoint([])) == Feedback("", False, "simulated")
    vague = SimulatedUser(noise=1.0).feedback(checkpoint(TILTING)).text
    assert "tip" not in vague.lower() and vague
    # no failure modes: falls back to the lower of place / upright success
    cp = checkpoint([metrics_row(0, 0.1, 0.8, 0.2)])
    assert SimulatedUser().judge(cp)["category"] == "tilt"
    with pytest.raises(ValueError, match="unknown intent keys"):
        SimulatedUser(intent={"max_tilt": 10})
    assert failure_category("never_grasped") == "no_grasp"
    assert failure_category("dropped") == "drop"
    assert failure_category("mystery") is None


@pytest.mark.parametrize("metrics", [TILTING, TOSSING, MISSING,
                                     [metrics_row(0, 0.0, 0.0, 1.0, never_grasped=0.9)],
                                     [metrics_row(0, 0.0, 0.0, 1.0, timeout=0.9)],
                                     [metrics_row(0, 0.0, 0.0, 1.0, dropped=0.9)]])
def test_simulated_feedback_is_understood_by_the_offline_author(metrics):
    base = parse_instruction(DEFAULT_INSTRUCTION)
    for seed in range(4):
        user = SimulatedUser(intent={"max_tilt_deg": 10.0}, seed=seed)
        first = user.feedback(checkpoint(metrics, cycle=1))
        second = user.feedback(checkpoint(metrics, cycle=2, history=[first.text]))
        for fb in (first, second):
            spec, unmapped = apply_feedback(base, fb.text)
            assert unmapped == [], fb.text
            assert spec.describe() != base.describe(), fb.text


def test_simulated_channel_and_factory(monkeypatch):
    ch = make_feedback_channel("simulated", intent={"max_tilt_deg": 10.0}, seed=2)
    assert isinstance(ch, SimulatedFeedback) and ch.user.seed == 2
    fb = ch.request(checkpoint(TILTING))
    assert fb.source == "simulated" and ch.log == [(1, fb)]
    user = SimulatedUser(seed=5)
    assert make_feedback_channel("simulated", user=user).user is user
    assert isinstance(make_feedback_channel("CLI", stream_in=io.StringIO(), stream_out=io.StringIO()), CLIFeedback)
    with pytest.raises(FeedbackChannelError, match="unknown feedback channel"):
        make_feedback_channel("carrier-pigeon")
    with pytest.raises(FeedbackChannelError, match="needs path"):
        make_feedback_channel("file")
    with pytest.raises(FeedbackChannelError, match="bad arguments"):
        make_feedback_channel("cli", colour=True)


def test_web_channel_is_resolved_lazily(monkeypatch):
    fake = types.ModuleType("prism.web.server")

    class WebFeedback:
        name = "web"

        def __init__(self, run_dir, **kw):
            self.run_dir, self.kw = run_dir, kw

    fake.WebFeedback = WebFeedback
    monkeypatch.setitem(sys.modules, "prism.web.server", fake)
    ch = make_feedback_channel("web", run_dir="runs/x", timeout_s=3)
    assert isinstance(ch, WebFeedback) and ch.run_dir == "runs/x" and ch.kw == {"timeout_s": 3}
    monkeypatch.setitem(sys.modules, "prism.web.server", None)    # import fails
    monkeypatch.setitem(sys.modules, "prism.web", None)
    with pytest.raises(FeedbackChannelError, match="prism.web.server.WebFeedback"):
        make_feedback_channel("web", run_dir="runs/x")
