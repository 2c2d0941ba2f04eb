"""The personalization loop end to end with tiny budgets: real envs, real PPO, real worker processes."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from prism.sim.vec_env import OBS_DIM
from prism.personalize.loop import PersonalizationLoop, PersonalizeConfig, PersonalizeError
from prism.personalize.types import AuthorReply, Feedback, RewardCandidate

TINY_PPO = {"num_envs": 16, "rollout_len": 16, "bptt_len": 16, "eval_every": 0, "bc_coef": 0.0,
            "critic_warmup_iters": 0, "epochs": 1, "minibatches": 1}


def tiny_cfg(**kw):
    base = dict(mode="hybrid", iterations_per_cycle=1, cycles=2, candidates=2, candidate_steps=256,
                fitness_episodes=8, final_episodes=8, ppo=dict(TINY_PPO), video_envs=1)
    base.update(kw)
    return PersonalizeConfig(**base)


@pytest.fixture(scope="module")
def init_policy(tmp_path_factory):
    from prism.policies.gmm_rnn import GMMRNNConfig, GMMRNNPolicy, save_checkpoint
    path = tmp_path_factory.mktemp("pol") / "policy.pt"
    save_checkpoint(path, GMMRNNPolicy(GMMRNNConfig(obs_dim=OBS_DIM, rnn_hidden=32, mlp_hidden=(32,))),
                    {"task": "PickToss"})
    return str(path)


class RecordingFeedback:
    name = "recording"

    def __init__(self, texts):
        self.texts, self.seen, self.progress_calls = list(texts), [], []

    def request(self, cp):
        self.seen.append(cp)
        return Feedback(text=self.texts.pop(0) if self.texts else "", source="human")

    def progress(self, info):
        self.progress_calls.append(info)

    def close(self):
        pass


class SpyAuthor:
    """Wraps the offline author and records each request it gets."""
    name = "spy"

    def __init__(self, inner=None, codes=None):
        from prism.personalize.offline_author import OfflineAuthor
        self.inner, self.codes, self.requests = inner or OfflineAuthor(), codes, []

    def propose(self, req):
        self.requests.append(req)
        if self.codes is not None:
            return AuthorReply(candidates=[RewardCandidate(code=c, author="spy") for c in self.codes.pop(0)])
        return self.inner.propose(req)


def test_whole_loop_with_offline_author_and_feedback(tmp_path, init_policy, capsys):
    fb = RecordingFeedback(["keep it upright, within 10 degrees", "place it more precisely"])
    author = SpyAuthor()
    instruction = "Place the cube on the mark and keep it upright while humming"
    loop = PersonalizationLoop(tiny_cfg(instruction=instruction), tmp_path, init_policy, author, fb, progress=False)
    loop.progress_print = True
    s = loop.run()
    # a phrase the intent could not map was shown with it; the loop does not repeat it every iteration
    assert any("humming" in u for u in s["intent"]["unmapped"])
    assert "could not map" not in capsys.readouterr().out
    assert s["iterations"] == 2 and s["mode"] == "hybrid"
    for key in ("success_rate", "place_success", "upright_success", "best_code_path", "env_steps", "wall_s"):
        assert key in s
    assert s["env_steps"] >= 2 * 2 * 256
    # one human checkpoint per cycle; the text reached the author in the very next iteration
    assert [c.cycle for c in fb.seen] == [1, 2]
    assert author.requests[1].human_feedback == "keep it upright, within 10 degrees"
    assert author.requests[1].feedback_history == ["keep it upright, within 10 degrees"]
    assert author.requests[1].reflection.startswith("Iteration 1")
    assert fb.seen[0].metrics and fb.seen[0].best_code
    assert fb.progress_calls
    for it in ("iter_000", "iter_001"):
        d = tmp_path / it
        assert (d / "reply.json").exists() and (d / "reflection.txt").exists()
        for c in ("cand_0", "cand_1"):
            assert json.loads((d / c / "validation.json").read_text())["ok"]
            assert json.loads((d / c / "train" / "result.json").read_text())["status"] == "ok"
    assert Path(s["best_code_path"]).read_text().strip()
    # the stage's result: policy.pt, and its TorchScript step module with the intent in its interface
    assert Path(s["policy"]) == tmp_path / "policy.pt" and Path(s["export"]["torchscript"]).is_file()
    interface = json.loads(Path(s["export"]["interface"]).read_text())
    assert interface["meta"]["intent"] == s["intent"] and "max_tcp_speed_mps" in interface["meta"]
    assert [r["text"] for r in s["feedback"]] == ["keep it upright, within 10 degrees", "place it more precisely"]


def test_first_iteration_starts_from_the_policy_with_amplified_goal_inputs(tmp_path, init_policy):
    from prism.policies.gmm_rnn import load_checkpoint
    from prism.sim.vec_env import GRIPPER_ACTION_DIM, goal_obs_dims
    loop = PersonalizationLoop(tiny_cfg(goal_input_gain=4.0, gripper_mean_gain=0.5), tmp_path / "a", init_policy,
                               SpyAuthor(), progress=False)
    start = loop.state["best"]["policy"]
    assert Path(start) == tmp_path / "a" / "start_policy.pt"
    ref, _ = load_checkpoint(init_policy)
    amp, meta = load_checkpoint(start)
    dims = goal_obs_dims("PickPlaceUpright")
    assert torch_allclose(amp.obs_std[dims] * 4.0, ref.obs_std[dims])
    others = [i for i in range(OBS_DIM) if i not in dims]
    assert torch_allclose(amp.obs_std[others], ref.obs_std[others])
    assert "amplified x4" in meta["source"] and "scaled x0.5" in meta["source"] and meta["task"] == "PickToss"
    # the gripper mean's pre-activation (every mode) is halved, the other action dims untouched
    K, A = ref.config.num_modes, ref.config.act_dim
    grip = [K + k * A + GRIPPER_ACTION_DIM for k in range(K)]
    assert torch_allclose(amp.head.bias[grip], 0.5 * ref.head.bias[grip])
    assert torch_allclose(amp.head.weight[grip], 0.5 * ref.head.weight[grip])
    assert torch_allclose(amp.head.weight[K + 0], ref.head.weight[K + 0])
    # gains of 1 fine-tune the given checkpoint itself; a bad gain is refused up front
    assert PersonalizationLoop(tiny_cfg(goal_input_gain=1.0, gripper_mean_gain=1.0), tmp_path / "b", init_policy,
                               SpyAuthor(), progress=False).state["best"]["policy"] == init_policy
    for name in ("goal_input_gain", "gripper_mean_gain"):
        for bad in (0, -1.0, float("nan"), True):
            with pytest.raises(PersonalizeError, match=name):
                tiny_cfg(**{name: bad})
    # a policy trained on another observation layout is refused before any candidate trains,
    # whatever the gains (nothing written in the run folder)
    from prism.policies.gmm_rnn import GMMRNNConfig, GMMRNNPolicy, save_checkpoint
    older = save_checkpoint(tmp_path / "older.pt", GMMRNNPolicy(GMMRNNConfig(obs_dim=OBS_DIM - 1, rnn_hidden=32,
                                                                             mlp_hidden=(32,))), {"task": "PickToss"})
    for gains in ({}, {"goal_input_gain": 1.0, "gripper_mean_gain": 1.0}):
        with pytest.raises(PersonalizeError, match=rf"older\.pt: obs_dim mismatch: checkpoint has {OBS_DIM - 1}, "
                                                   rf"expected {OBS_DIM} \(trained on another observation layout"):
            PersonalizationLoop(tiny_cfg(**gains), tmp_path / "c", str(older), SpyAuthor(), progress=False)
        assert not (tmp_path / "c" / "start_policy.pt").exists()


def torch_allclose(a, b):
    import torch
    return bool(torch.allclose(a, b, rtol=1e-6))


GOOD = "def compute_reward(state):\n    r = -np.linalg.norm(state['eef_to_cube'], axis=-1)\n    return r, {'reach': r}\n"
HOSTILE = "import os\ndef compute_reward(state):\n    return os.system('true')\n"
NAN = "def compute_reward(state):\n    r = state['cube_height'] * np.nan\n    return r, {'bad': r}\n"


def test_failing_candidates_fail_alone_and_all_failed_is_retried_with_errors(tmp_path, init_policy):
    author = SpyAuthor(codes=[[HOSTILE, NAN], [HOSTILE, GOOD], [GOOD, GOOD]])
    cfg = tiny_cfg(mode="auto", cycles=1, max_retries=2)
    s = PersonalizationLoop(cfg, tmp_path, init_policy, author, None, progress=False).run()
    assert s["iterations"] == 1
    # attempt 1: both rejected; attempt 2 gets the reasons and its good candidate trains
    assert len(author.requests) == 2
    errs = " ".join(author.requests[1].errors)
    assert "import" in errs and ("NaN" in errs or "finite" in errs), errs
    row = s["metrics_per_iteration"][0]
    assert row["status"] == "ok" and row["candidate"] == 1
    assert row["candidates"][0]["status"] == "invalid"


def test_eureka_only_starts_from_a_fresh_policy_and_modes_are_checked(tmp_path):
    with pytest.raises(PersonalizeError, match="unknown mode"):
        tiny_cfg(mode="sometimes")
    with pytest.raises(PersonalizeError, match="instruction is empty"):
        tiny_cfg(instruction="  ")
    with pytest.raises(PersonalizeError, match="refined policy"):
        PersonalizationLoop(tiny_cfg(), tmp_path, None, SpyAuthor(), None)
    cfg = tiny_cfg(mode="eureka-only", cycles=1, candidates=1)
    loop = PersonalizationLoop(cfg, tmp_path, None, SpyAuthor(), None, progress=False)
    s = loop.run()
    job = json.loads((tmp_path / "iter_000" / "cand_0" / "train" / "config.json").read_text())
    assert job["fresh"] is True and s["iterations"] == 1


LOOP_SCRIPT = r"""
import sys
from tests.test_personalize_loop import tiny_cfg, SpyAuthor
from prism.personalize.loop import PersonalizationLoop
if __name__ == "__main__":
    cfg = tiny_cfg(mode="auto", cycles=2, candidates=2, candidate_steps=512)
    PersonalizationLoop(cfg, sys.argv[1], sys.argv[2], SpyAuthor(), None, progress=False).run()
"""


def test_resume_after_kill_does_not_redo_finished_candidates(tmp_path, init_policy):
    script = tmp_path / "run_loop.py"
    script.write_text(LOOP_SCRIPT)
    out = tmp_path / "loop"
    root = Path(__file__).resolve().parents[1]
    proc = subprocess.Popen([sys.executable, str(script), str(out), init_policy], cwd=root,
                            env={**os.environ, "PYTHONPATH": str(root)}, start_new_session=True)
    first = out / "iter_000" / "cand_0" / "train" / "result.json"
    deadline = time.time() + 240
    while not first.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert first.exists(), "the loop never finished a candidate"
    os.killpg(proc.pid, signal.SIGKILL)   # kill -9 the loop and its workers mid-iteration
    proc.wait()
    stamp = first.stat().st_mtime_ns
    author = SpyAuthor()
    s = PersonalizationLoop(tiny_cfg(mode="auto", cycles=2, candidates=2, candidate_steps=512), out,
                            init_policy, author, None, progress=False).run()
    assert s["iterations"] == 2
    assert first.stat().st_mtime_ns == stamp            # the finished candidate was not trained again
    assert len(author.requests) == 1                    # iteration 1's reply was reused from disk
    with pytest.raises(PersonalizeError, match="another instruction or mode"):
        PersonalizationLoop(tiny_cfg(mode="hybrid"), out, init_policy, author, None)


def test_workers_that_cannot_start_stop_the_loop_with_the_reason(tmp_path, init_policy):
    """A script without a __main__ guard: spawned workers die while starting. The loop must say so
    instead of burning every iteration on 'failed candidates'."""
    script = tmp_path / "no_guard.py"
    script.write_text(
        "from prism.personalize.loop import PersonalizationLoop, PersonalizeConfig, PersonalizeError\n"
        "from prism.personalize.offline_author import OfflineAuthor\n"
        f"cfg = PersonalizeConfig(mode='auto', iterations_per_cycle=3, cycles=1, candidates=1, candidate_steps=256,\n"
        f"                        fitness_episodes=4, final_episodes=4, video_envs=0, ppo={TINY_PPO!r})\n"
        "try:\n"
        f"    PersonalizationLoop(cfg, {str(tmp_path / 'out')!r}, {init_policy!r}, OfflineAuthor(), progress=False).run()\n"
        "    print('FINISHED')\n"
        "except PersonalizeError as e:\n"
        "    print('STOPPED:', e)\n")
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300,
                         cwd=tmp_path).stdout
    main_lines = [ln for ln in out.splitlines() if ln.startswith(("STOPPED", "FINISHED"))]
    assert main_lines and main_lines[-1].startswith("STOPPED: iteration 1:"), out[-2000:]
    assert 'if __name__ == "__main__":' in main_lines[-1]
    assert not (tmp_path / "out" / "iter_001").exists()          # it did not go on to iteration 2


def test_auto_takes_over_the_hybrid_iterations_before_its_first_prompt(tmp_path, init_policy):
    from prism.personalize.loop import PREFIX_SNAPSHOT
    hyb_author, fb = SpyAuthor(), RecordingFeedback(["place it more precisely, within 2 cm"])
    hybrid = PersonalizationLoop(tiny_cfg(candidates=1), tmp_path / "hybrid", init_policy, hyb_author, fb,
                                 progress=False).run()
    snap = json.loads((tmp_path / "hybrid" / PREFIX_SNAPSHOT).read_text())
    assert snap["completed"] == 1 and snap["human_feedback"] == "" and snap["init_policy"] == init_policy
    auto_author = SpyAuthor()
    auto = PersonalizationLoop(tiny_cfg(mode="auto", candidates=1), tmp_path / "auto", init_policy, auto_author,
                               progress=False, share_prefix_from=tmp_path / "hybrid").run()
    # iteration 1 came from the hybrid run (not proposed, not trained); iteration 2 is auto's own
    assert [r.iteration for r in auto_author.requests] == [1]
    assert auto["shared_iterations"] == 1 and auto["iterations"] == 2 and hybrid["shared_iterations"] == 0
    assert auto["metrics_per_iteration"][0] == hybrid["metrics_per_iteration"][0]
    assert auto["env_steps"] == hybrid["env_steps"]
    assert auto_author.requests[0].human_feedback == "" and auto_author.requests[0].feedback_history == []
    assert hyb_author.requests[1].human_feedback == "place it more precisely, within 2 cm"
    assert auto_author.requests[0].reflection == hyb_author.requests[1].reflection
    assert (tmp_path / "auto" / "iter_000" / "reply.json").read_text() == \
        (tmp_path / "hybrid" / "iter_000" / "reply.json").read_text()
    # auto's own iteration fine-tuned its copy of the shared best policy
    trained_from = json.loads((tmp_path / "auto" / "iter_001" / "cand_0" / "train" / "config.json").read_text())["policy"]
    assert Path(trained_from).resolve().is_relative_to((tmp_path / "auto").resolve()), trained_from
    # a loop that differs in what it computes (here the seed) trains its own first iteration
    other_author = SpyAuthor()
    other = PersonalizationLoop(tiny_cfg(mode="auto", candidates=1, cycles=1, seed=1), tmp_path / "other",
                                init_policy, other_author, progress=False,
                                share_prefix_from=tmp_path / "hybrid").run()
    assert [r.iteration for r in other_author.requests] == [0] and other["shared_iterations"] == 0


class KilledWhileWaiting(RecordingFeedback):
    def request(self, cp):
        raise KeyboardInterrupt  # the person never answered: the run was stopped at the prompt


def test_a_run_stopped_at_the_human_prompt_asks_again_on_resume(tmp_path, init_policy):
    cfg = tiny_cfg(candidates=1, cycles=1)
    with pytest.raises(KeyboardInterrupt):
        PersonalizationLoop(cfg, tmp_path, init_policy, SpyAuthor(), KilledWhileWaiting([]), progress=False).run()
    assert json.loads((tmp_path / "state.json").read_text())["completed"] == 1
    author, fb = SpyAuthor(), RecordingFeedback(["keep it upright"])
    s = PersonalizationLoop(cfg, tmp_path, init_policy, author, fb, progress=False).run()
    assert [c.cycle for c in fb.seen] == [1] and author.requests == []   # asked again, nothing retrained
    assert [r["text"] for r in s["feedback"]] == ["keep it upright"]


def test_feedback_that_switches_the_goal_trains_the_next_cycle_on_it(tmp_path, init_policy):
    fb = RecordingFeedback(["Actually, just toss it into the cupboard instead", ""])
    author = SpyAuthor()
    loop = PersonalizationLoop(tiny_cfg(instruction="Place the cube gently on the marked spot", candidates=1),
                               tmp_path, init_policy, author, fb, progress=False)
    s = loop.run()
    assert s["intent"]["goal"]["kind"] == "toss_into_cupboard"
    assert not [c for c in s["intent"]["constraints"] if c["kind"] in ("gentle_release", "no_toss")]
    edits = [(e["change"], e["item"]) for e in s["intent"]["edits"]]
    assert ("set", "goal") in edits and ("removed", "gentle_release") in edits
    # the second cycle's candidate trained and was measured on the toss
    job = json.loads((tmp_path / "iter_001" / "cand_0" / "train" / "config.json").read_text())
    assert job["ppo"]["intent"]["goal"]["kind"] == "toss_into_cupboard"
    assert author.requests[1].intent["goal"]["kind"] == "toss_into_cupboard"
    # the final evaluation measured the toss: its goal's rate is reported
    from prism.intent import Intent
    assert Intent.model_validate(s["intent"]).goal.metric in s["intent_metrics"], s["intent_metrics"]
