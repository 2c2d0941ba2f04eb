"""`prism run --preset quick` end to end through the CLI, interrupted between stages and resumed."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def prism(*args, **kw):
    return subprocess.run([sys.executable, "-m", "prism.cli", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=900, **kw)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("runs") / "quick"
    # a shell that runs us in the background (`cmd &`) ignores SIGINT and children inherit that; give the
    # run the default disposition back so Python installs its Ctrl-C handler
    proc = subprocess.Popen([sys.executable, "-m", "prism.cli", "run", "--preset", "quick", "--out", str(run)],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    marker = run / "il" / "stage.json"
    deadline = time.time() + 600
    try:
        while not marker.exists() and proc.poll() is None and time.time() < deadline:
            time.sleep(0.5)
        assert marker.exists(), proc.communicate()[0][-3000:]
        proc.send_signal(signal.SIGINT)          # Ctrl-C between stages
        out, _ = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:                  # never leave a run behind when the test fails
            proc.kill()
    assert proc.returncode == 130, out[-3000:]
    assert "--resume" in out
    il_mtime = marker.stat().st_mtime_ns
    t0 = time.perf_counter()
    res = prism("run", "--resume", str(run))
    resume_waited_s = time.perf_counter() - t0
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert "il already complete, skipped" in res.stdout
    assert marker.stat().st_mtime_ns == il_mtime
    return run, resume_waited_s


def test_quick_run_summary_and_outputs(quick_run):
    run, _ = quick_run
    s = json.loads((run / "summary.json").read_text())
    for stage in ("il", "refine", "personalize"):
        assert 0.0 <= s[stage]["success_rate"] <= 1.0
        assert s[stage]["wall_s"] > 0
        assert "env_steps" in s[stage]
    assert s["refine"]["env_steps"] > 0 and s["personalize"]["env_steps"] > 0
    for k in ("place_success", "upright_success"):
        assert 0.0 <= s["personalize"][k] <= 1.0
    assert s["total_wall_s"] > 0 and s["seed"] == 0 and "mujoco" in s["versions"]
    # the resolved config is stored beside the run: the quick preset's, every field of it
    from prism.config import PRESETS, to_dict
    assert json.loads((run / "run_config.json").read_text())["config"] == to_dict(PRESETS["quick"])
    # every stage's outputs exist and load
    import prism.demos as demos
    from prism.policies.gmm_rnn import load_checkpoint
    demos.validate(str(run / "demos" / "demos.hdf5"))
    for ckpt in (s["il"]["policy"], s["refine"]["policy"]):
        model, _ = load_checkpoint(ckpt)
    assert "def compute_reward" in Path(s["personalize"]["best_code_path"]).read_text()
    html = (run / "report.html").read_text()
    assert "<video" in html and "data:image/png;base64" in html and "Final reward code" in html
    assert (run / "report.md").read_text().startswith("# PRISM run")


def test_total_wall_time_is_what_the_user_waited(quick_run):
    """The summary's split covers the command from its start-up to the report written: it sums to
    ``total_wall_s``, and the resumed invocation's own time is the wait its caller measured, less
    only the interpreter's start before PRISM is imported and the process's exit."""
    run, resume_waited_s = quick_run
    s = json.loads((run / "summary.json").read_text())
    split = s["stage_wall_s"]
    assert list(split) == ["startup", "demos", "augment", "il", "refine", "personalize", "videos_report"]
    assert all(v > 0 for v in split.values()), split
    assert s["total_wall_s"] == pytest.approx(sum(split.values()), abs=0.02)
    # the resumed invocation ran its start-up, refine, personalize and the report (demos to il were skipped)
    ran_here = sum(split[k] for k in ("startup", "refine", "personalize", "videos_report"))
    assert ran_here <= s["this_invocation_wall_s"] + 0.05
    # the interpreter's start and exit take about a second alone and several on a loaded host; a
    # phase left uncounted (the videos and report once were 40 % of a quick run) is far above this
    slack = max(3.0, 0.1 * resume_waited_s)
    assert resume_waited_s - slack <= s["this_invocation_wall_s"] <= resume_waited_s, (s, resume_waited_s)


def test_resume_inside_personalization(quick_run):
    run, _ = quick_run
    pz = run / "personalize"
    result = pz / "iter_000" / "cand_0" / "train" / "result.json"
    refine_marker = (run / "refine" / "stage.json").stat().st_mtime_ns
    (pz / "stage.json").unlink()
    state = json.loads((pz / "state.json").read_text())
    state["completed"] = 0                       # as if killed before the iteration was recorded
    state["metrics"] = []
    (pz / "state.json").write_text(json.dumps(state))
    before = result.stat().st_mtime_ns
    res = prism("run", "--resume", str(run))
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert result.stat().st_mtime_ns == before       # the finished candidate was reused
    assert (run / "refine" / "stage.json").stat().st_mtime_ns == refine_marker
    assert json.loads((pz / "stage.json").read_text())["iterations"] == 1


def test_existing_run_is_not_overwritten_and_bad_resume_is_explained(quick_run, tmp_path):
    run, _ = quick_run
    res = prism("run", "--preset", "quick", "--out", str(run))
    assert res.returncode == 2 and "already exists" in res.stderr
    bad = tmp_path / "old"
    bad.mkdir()
    (bad / "run_config.json").write_text(json.dumps({"format": "prism-run-0"}))
    res = prism("run", "--resume", str(bad))
    assert res.returncode == 2 and "another PRISM version" in res.stderr
    (bad / "run_config.json").write_text("{not json")
    res = prism("run", "--resume", str(bad))
    assert res.returncode == 2 and "run_config.json" in res.stderr


def test_compare_reuses_the_run_and_adds_auto_and_eureka_only(quick_run, tmp_path):
    import shutil
    run, _ = quick_run
    out = tmp_path / "cmp"
    shutil.copytree(run, out / "seed0")          # seed 0 is this finished run: compare resumes it
    # two parts at a time, each in its own process; Ctrl-C once eureka-only's first candidate trains
    cmd = [sys.executable, "-m", "prism.cli", "compare", "--preset", "quick", "--seeds", "1", "--out", str(out),
           "--jobs", "2"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    marker = out / "seed0" / "personalize_eureka-only" / "iter_000" / "cand_0" / "train"
    deadline = time.time() + 300
    try:
        while not marker.exists() and proc.poll() is None and time.time() < deadline:
            time.sleep(0.2)
        assert marker.exists(), proc.communicate()[0][-3000:]
        proc.send_signal(signal.SIGINT)
        printed, _ = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, printed[-3000:]
    assert "run the same command again" in printed and "seed 0 eureka-only was interrupted" in printed
    log = (out / "logs" / "seed0_eureka-only.log").read_text()   # beside the seed folders, not in them
    assert "eureka-only interrupted; a later compare resumes it" in log
    assert not (out / "seed0" / "personalize_eureka-only" / "summary.json").exists()
    res = prism("compare", "--preset", "quick", "--seeds", "1", "--out", str(out), "--jobs", "2")
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert "seed 0 eureka-only finished" in res.stdout
    s_run = json.loads((out / "seed0" / "summary.json").read_text())
    c = json.loads((out / "compare.json").read_text())
    t = c["table"]
    assert t["success"]["il"]["values"] == [s_run["il"]["success_rate"]]
    assert t["success"]["hybrid"]["values"] == [s_run["personalize"]["success_rate"]]
    from prism.pipeline import PRESETS
    p = PRESETS["quick"].personalize
    budget = p.candidate_steps * p.candidates * p.iterations_per_cycle * p.cycles
    for mode in ("auto", "eureka-only"):
        ms = json.loads((out / "seed0" / f"personalize_{mode}" / "summary.json").read_text())
        assert ms["mode"] == mode and ms["env_steps"] == budget      # the hybrid run's budget
        assert t["success"][mode]["values"] == [ms["success_rate"]]
        assert t["wall_s"][mode]["values"] == [ms["wall_s"]]
    assert set(t["wall_s"]) >= {"demos", "il", "refine", "hybrid", "auto", "eureka-only"}
    assert set(c["per_seed"][0]["learned_step"]) == {"hybrid", "auto", "eureka-only"}
    levels = json.loads((out / "seed0" / "levels_PickPlaceUpright.json").read_text())   # IL-only level
    assert levels["il"]["episodes"] == 100 and t["success"]["il_on_personalization_task"]["values"] == [
        levels["il"]["success"]]
    assert (out / "figure3.png").stat().st_size > 10_000
    md = (out / "compare.md").read_text()
    assert "eureka-only" in md and "Steps to \"learned\"" in md
    # a second compare trains nothing again
    before = (out / "seed0" / "personalize_auto" / "summary.json").stat().st_mtime_ns
    res = prism("compare", "--preset", "quick", "--seeds", "1", "--out", str(out))
    assert res.returncode == 0, res.stderr[-3000:]
    assert (out / "seed0" / "personalize_auto" / "summary.json").stat().st_mtime_ns == before
