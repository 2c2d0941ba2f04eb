"""Typed run configs: one precedence rule (defaults < preset < file < --set < flags), unknown keys
and wrong types named before any work starts, the resolved config stored and read back on resume."""
from __future__ import annotations

import json

import pytest

from prism.config import (PRESETS, RunConfig, describe, from_dict, parse_set, preset_config, resolve_config,
                          to_dict)
from prism.errors import ConfigError


def test_precedence_defaults_preset_file_set_flags(tmp_path):
    default, quick = RunConfig(), preset_config("quick")
    assert PRESETS["default"] == default
    assert quick.il.train.epochs < default.il.train.epochs                      # the preset < defaults
    assert quick.il.train.rnn_hidden == default.il.train.rnn_hidden              # untouched fields stay
    f = tmp_path / "mine.yaml"
    f.write_text("il:\n  train: {epochs: 7, lr: 0.0005}\nrefine:\n  ppo: {num_envs: 64}\n"
                 "personalize:\n  candidates: 2\n  ppo: {actor_lr: 0.0002}\n")
    cfg = resolve_config("quick", f)
    assert (cfg.il.train.epochs, cfg.il.train.lr, cfg.refine.ppo.num_envs) == (7, 0.0005, 64)   # file > preset
    assert cfg.refine.ppo.total_steps == quick.refine.ppo.total_steps
    # a mapping setting merges key by key: the preset's other PPO settings survive
    assert cfg.personalize.ppo["actor_lr"] == 0.0002 and cfg.personalize.ppo["num_envs"] == 128
    cfg = resolve_config("quick", f, ["il.train.epochs=9", "videos=false"], seed=3)
    assert cfg.il.train.epochs == 9 and cfg.videos is False                     # --set > file
    assert (cfg.seed, cfg.il.train.seed, cfg.refine.ppo.seed, cfg.personalize.seed) == (3, 3, 3, 3)  # flags
    assert from_dict(to_dict(cfg)) == cfg                                        # stored and read back
    text = describe(cfg)
    assert "epochs: 9" in text and "total_steps:" in text and "goal_input_gain:" in text


@pytest.mark.parametrize("sets, match", [
    (["il.train.epoch=3"], "unknown setting 'il.train.epoch' \\(did you mean 'il.train.epochs'\\?\\); il.train has: rnn_hidden"),
    (["il.train.epochs=many"], "'il.train.epochs': expected int"),
    (["refine.ppo.total_steps=1.5"], "expected int"),
    (["personalize.ppo.actr_lr=1"], r"unknown PPO setting\(s\) \['actr_lr'\]"),
    (["personalize.mode=sometimes"], "unknown mode 'sometimes'"),
    (["refine.ppo.seed=4"], "set 'seed' instead"),
    (["epochs"], "expected KEY=VALUE"),
    (["il=3"], "'il' must be a mapping"),
])
def test_bad_settings_are_named(sets, match):
    with pytest.raises(ConfigError, match=match):
        resolve_config("default", sets=sets)


def test_a_bad_config_file_names_the_file_and_the_key(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("demos: {n: 10, skil: 0.5}\n")
    with pytest.raises(ConfigError, match=r"c.yaml: unknown setting 'demos.skil'"):
        resolve_config("quick", f)
    f.write_text("[1, 2]")
    with pytest.raises(ConfigError, match="expected a mapping"):
        resolve_config("quick", f)
    with pytest.raises(ConfigError, match="cannot read"):
        resolve_config("quick", tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="unknown preset 'huge'"):
        resolve_config("huge")
    assert parse_set(["a.b=1", "a.c=x"]) == {"a": {"b": 1, "c": "x"}}


def test_run_stores_the_resolved_config_and_a_typo_fails_before_any_work(tmp_path):
    from prism.pipeline import run_pipeline
    out = tmp_path / "run"
    with pytest.raises(ConfigError, match="demos.count"):
        run_pipeline(preset="quick", out=str(out), sets=["demos.count=3"], progress=False)
    assert not out.exists()                       # nothing was started or written
    # an older run's config (no resolved config in it) is refused on resume, clearly
    out.mkdir()
    (out / "run_config.json").write_text(json.dumps({"format": "prism-run-1", "preset": "quick", "seed": 0}))
    from prism.errors import PipelineError
    with pytest.raises(PipelineError, match="another PRISM version"):
        run_pipeline(resume=str(out), progress=False)


def test_prism_config_prints_every_field_and_names_a_typo(tmp_path):
    import subprocess
    import sys
    f = tmp_path / "c.yaml"
    f.write_text("refine:\n  ppo: {total_steps: 4096}\n")
    cmd = [sys.executable, "-m", "prism.cli", "config", "--preset", "quick", "--config", str(f),
           "--set", "il.train.epochs=3", "--json"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    got = json.loads(res.stdout)
    assert got["il"]["train"]["epochs"] == 3 and got["refine"]["ppo"]["total_steps"] == 4096
    assert got["refine"]["ppo"]["num_envs"] == PRESETS["quick"].refine.ppo.num_envs
    res = subprocess.run(cmd[:-1] + ["--set", "refine.ppo.totl_steps=1"], capture_output=True, text=True)
    assert res.returncode == 2 and "unknown setting 'refine.ppo.totl_steps'" in res.stderr
    assert "Traceback" not in res.stderr


def test_stage_flags_default_to_the_config_and_win_over_set():
    """`prism refine` / `prism il train` flags are fields of the run settings: their help shows the
    default preset's value (defined once, in prism.config), and a flag given wins over --set."""
    from dataclasses import replace

    from prism.cli import _settings, build_parser
    p = build_parser()
    a = p.parse_args(["refine", "--policy", "x.pt", "--out", "o", "--set", "refine.ppo.num_envs=64",
                      "--set", "refine.ppo.actor_lr=0.0003", "--envs", "32"])
    stage = resolve_config("default", a.config, a.sets).refine
    cfg = replace(stage.ppo, **_settings(a, "refine.ppo"))
    assert (cfg.num_envs, cfg.actor_lr, cfg.total_steps) == (32, 0.0003, RunConfig().refine.ppo.total_steps)
    a = p.parse_args(["il", "train", "--dataset", "d.hdf5", "--out", "o", "--epochs", "4", "--final-episodes", "9"])
    assert _settings(a, "il.train") == {"epochs": 4} and _settings(a, "il") == {"final_episodes": 9}
    sub = p._subparsers._group_actions[0].choices["refine"].format_help()
    assert f"(default: {RunConfig().refine.ppo.num_envs}; setting refine.ppo.num_envs)" in " ".join(sub.split())


def test_every_setting_has_a_flag_with_its_default():
    """Each field of the run settings is a flag spelt as its `prism config` key (the value read as
    YAML); it wins over --set, a field with a short flag keeps only that one, bad values name the key."""
    import subprocess
    import sys

    from prism.cli import _setting_leaves, build_parser
    p = build_parser()
    run_help = " ".join(p._subparsers._group_actions[0].choices["run"].format_help().split())
    for key, default in _setting_leaves(RunConfig()):
        if key in ("seed", "augment.enabled", "personalize.instruction") or key.endswith(".seed"):
            assert f"--{key} VALUE" not in run_help          # --seed, --no-augment, --instruction
        else:
            assert f"--{key} VALUE (default: {json.dumps(default, default=list)})" in run_help, key
    a = p.parse_args(["config", "--set", "il.train.epochs=3", "--il.train.epochs", "7",
                      "--refine.ppo.bc_segments", "[reach, grasp]", "--personalize.ppo", "{num_envs: 64}"])
    cfg = resolve_config("default", a.config, a.sets)
    assert cfg.il.train.epochs == 7 and cfg.refine.ppo.bc_segments == ("reach", "grasp")
    assert cfg.personalize.ppo["num_envs"] == 64 and cfg.personalize.ppo["actor_lr"] == RunConfig().personalize.ppo["actor_lr"]
    refine_help = p._subparsers._group_actions[0].choices["refine"].format_help()
    assert "--refine.ppo.num_envs" not in refine_help and "--il.train.epochs" not in refine_help   # --envs; not refine's
    res = subprocess.run([sys.executable, "-m", "prism.cli", "config", "--refine.ppo.num_envs", "many"],
                         capture_output=True, text=True)
    assert res.returncode == 2 and "'refine.ppo.num_envs': expected int, got 'many'" in res.stderr


def test_threads_sets_every_stage(tmp_path, capsys, tiny_policy):
    """--threads N is one setting over all stages (and over --set); a resumed run may change it."""
    from prism.cli import main
    from prism.config import with_threads
    from prism.personalize.loop import PersonalizationLoop, PersonalizeConfig
    from prism.personalize.offline_author import OfflineAuthor
    cfg = resolve_config("quick", None, ["refine.ppo.threads=2"], threads=1)
    assert (cfg.il.train.num_threads, cfg.refine.ppo.threads, cfg.refine.ppo.torch_threads,
            cfg.personalize.threads) == (1, 1, 1, 1)
    assert with_threads(cfg, None) is cfg
    with pytest.raises(ConfigError, match="--threads"):
        with_threads(cfg, 0)
    # --threads is the stage's total: a data-parallel refinement gives each rank its share
    cfg = resolve_config("quick", None, ["refine.ppo.processes=2"], threads=4)
    assert (cfg.il.train.num_threads, cfg.refine.ppo.threads, cfg.refine.ppo.torch_threads) == (4, 2, 2)
    assert main(["config", "--preset", "quick", "--threads", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["personalize"]["threads"] == 1
    # candidates trained at once share the threads
    loop = PersonalizationLoop(PersonalizeConfig(instruction="Place the cube on the marked spot", video_envs=0,
                                                 threads=4, workers=2, goal_input_gain=1.0, gripper_mean_gain=1.0),
                               tmp_path, tiny_policy, OfflineAuthor(), progress=False)
    from prism.personalize.types import AuthorRequest
    code = loop.author.propose(AuthorRequest(instruction=loop.cfg.instruction, num_candidates=1, iteration=0,
                                             intent=loop.state["intent"])).candidates[0].code
    _, jobs = loop._validate([code], tmp_path)
    assert jobs[0][1]["ppo"]["threads"] == jobs[0][1]["threads"] == 2
    # ... and so do each candidate's data-parallel ranks
    loop.cfg.ppo = dict(loop.cfg.ppo, processes=2)
    _, jobs = loop._validate([code], tmp_path)
    assert jobs[0][1]["ppo"]["threads"] == jobs[0][1]["threads"] == 1
