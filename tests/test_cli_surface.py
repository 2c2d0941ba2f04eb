"""The command line as a new user meets it: --version, piping into head, `env render` outputs,
resume checkpoints passed as policies, the observation layout carried into exports, and one naming
scheme (inputs, outputs, --resume, an example in every --help) with the older spellings still parsed."""
import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

import prism
from prism.cli import _print_json, main
from prism.policies.gmm_rnn import ActorCritic, GMMRNNConfig, GMMRNNPolicy, load_checkpoint, save_checkpoint
from prism.sim.vec_env import OBS_DIM, OBS_KEYS

PRISM = str(Path(sys.executable).with_name("prism"))


def tiny_policy() -> GMMRNNPolicy:
    torch.manual_seed(0)
    return GMMRNNPolicy(GMMRNNConfig(obs_dim=OBS_DIM, rnn_hidden=8, rnn_layers=1, mlp_hidden=(8,), num_modes=2,
                                     critic_hidden=(8,)))


def tiny_ppo_config(**kw):
    from prism.rl.ppo import PPOConfig
    return PPOConfig(**{"num_envs": 2, "rollout_len": 2, "total_steps": 4, "bc_coef": 0.0, "eval_every": 0,
                        "critic_warmup_iters": 0, "threads": 1, "torch_threads": 1, **kw})


# ------------------------------------------------------------------ --version
def test_version(capsys):
    with pytest.raises(SystemExit) as ei:
        main(["--version"])
    assert ei.value.code == 0
    assert capsys.readouterr().out.strip() == f"prism {prism.__version__}"


# ------------------------------------------------------------------ resume checkpoints
@pytest.fixture(scope="module")
def ppo_resume_checkpoint(tmp_path_factory):
    """last.pt exactly as the PPO trainer writes it every iteration."""
    from prism.rl.ppo import PPOTrainer
    out = tmp_path_factory.mktemp("refine")
    trainer = PPOTrainer(ActorCritic.from_policy(tiny_policy()), tiny_ppo_config(), out, progress=False)
    trainer.save(out / "last.pt")
    return out / "last.pt"


def test_resume_checkpoint_is_named_without_unsafe_load(ppo_resume_checkpoint, monkeypatch):
    from prism.policies.gmm_rnn import CheckpointError
    calls = []
    real_load = torch.load

    def spy(*args, **kw):
        calls.append(kw.get("weights_only"))
        return real_load(*args, **kw)
    monkeypatch.setattr(torch, "load", spy)
    with pytest.raises(CheckpointError) as ei:
        load_checkpoint(ppo_resume_checkpoint)
    msg = str(ei.value)
    assert calls == [True]                       # only the safe load was tried
    assert "resume checkpoint" in msg and "prism-ppo" in msg
    assert str(ppo_resume_checkpoint.parent / "policy.pt") in msg
    assert "corrupt" not in msg and "\x1b" not in msg and "weights_only=False" not in msg


def test_eval_of_resume_checkpoint_points_to_policy_pt(ppo_resume_checkpoint, capsys):
    assert main(["eval", "--policy", str(ppo_resume_checkpoint), "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("prism: error: ") and "resume checkpoint" in err and "policy.pt" in err
    assert "\x1b" not in err and "Traceback" not in err


def test_other_unsafe_pickle_is_not_called_corrupt(tmp_path):
    from prism.policies.gmm_rnn import CheckpointError
    path = tmp_path / "arrays.pt"
    torch.save({"weights": np.zeros(3)}, path)   # numpy objects: loads only with weights_only=False
    with pytest.raises(CheckpointError) as ei:
        load_checkpoint(path)
    msg = str(ei.value)
    assert "not a PRISM policy checkpoint" in msg and "best.pt" in msg and "policy.pt" in msg
    assert "corrupt" not in msg and "\x1b" not in msg


# ------------------------------------------------------------------ env render
def _entries(d: Path) -> set:
    return {p.name for p in d.iterdir()}


@pytest.mark.parametrize("out", ["DIR/", "clip.gif", "noext"])
def test_render_rejects_directories_and_other_suffixes(tmp_path, capsys, out):
    target = str(tmp_path / out) + ("/" if out.endswith("/") else "")
    assert main(["env", "render", "--out", target]) == 2
    err = capsys.readouterr().err
    assert ".mp4" in err and ".png" in err and "Traceback" not in err
    assert _entries(tmp_path) == set()           # nothing written, no temp folder


def test_render_existing_directory_is_rejected(tmp_path, capsys):
    (tmp_path / "videos").mkdir()
    assert main(["env", "render", "--out", str(tmp_path / "videos")]) == 2
    assert "is a directory" in capsys.readouterr().err
    assert _entries(tmp_path) == {"videos"} and _entries(tmp_path / "videos") == set()


def test_render_png_writes_one_frame(tmp_path, capsys):
    import imageio.v2 as imageio
    out = tmp_path / "scene.png"
    assert main(["env", "render", "--out", str(out), "--width", "160", "--height", "120"]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = imageio.imread(out)
    assert img.shape == (120, 160, 3) and img.std() > 0
    assert _entries(tmp_path) == {"scene.png"}
    assert "wrote" in capsys.readouterr().out


def test_render_mp4_writes_a_video_and_no_temp_folder(tmp_path, capsys):
    out = tmp_path / "sub" / "rollout.mp4"
    assert main(["env", "render", "--out", str(out), "--width", "96", "--height", "64"]) == 0
    assert out.read_bytes()[4:8] == b"ftyp"      # an MP4 container
    assert _entries(tmp_path) == {"sub"} and _entries(out.parent) == {"rollout.mp4"}


def test_render_failure_leaves_no_temp_folder(tmp_path, capsys):
    assert main(["env", "render", "--policy", str(tmp_path / "missing.pt"), "--out", str(tmp_path / "r.mp4")]) == 2
    assert "not found" in capsys.readouterr().err
    assert _entries(tmp_path) == set()


# ------------------------------------------------------------------ broken pipe
class _ClosedPipe(io.StringIO):
    def write(self, s):
        raise BrokenPipeError(32, "Broken pipe")


def test_print_json_exits_quietly_on_broken_pipe(monkeypatch):
    monkeypatch.setattr(sys, "stdout", _ClosedPipe())
    with pytest.raises(SystemExit) as ei:
        _print_json({"a": 1})
    assert ei.value.code == 141


@pytest.fixture(scope="module")
def two_demos(tmp_path_factory):
    import prism.demos as demos
    path = tmp_path_factory.mktemp("demos") / "two.hdf5"
    demos.collect(operator="scripted", task="PickToss", n=2, out=str(path), seed=0, skill=0.9, num_envs=2)
    return str(path)


@pytest.mark.parametrize("json_flag", [["--json"], []])
def test_demos_info_into_a_closed_pipe_is_quiet(two_demos, json_flag):
    # the reader is gone before prism writes: every write to stdout fails with EPIPE
    proc = subprocess.Popen([PRISM, "demos", "info", two_demos, *json_flag], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) in (0, 141)
    assert "Traceback" not in err and "BrokenPipe" not in err and "Exception ignored" not in err, err


def test_demos_info_piped_into_head_is_quiet(two_demos):
    res = subprocess.run(f"'{PRISM}' demos info --json '{two_demos}' | head -1", shell=True,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and res.stdout == "{\n" and res.stderr == "", res.stderr


# ------------------------------------------------------------------ obs_keys through refine and export
def test_refined_policy_and_export_carry_obs_keys(tmp_path, capsys):
    from prism.rl.refine import refine
    # a layout distinct from the env's default shows it is carried from the IL checkpoint, not re-derived
    keys = list(reversed(OBS_KEYS))
    il = save_checkpoint(tmp_path / "il" / "best.pt", tiny_policy(), {"task": "PickToss", "obs_keys": keys})
    s = refine(il, tmp_path / "refine", tiny_ppo_config(), eval_episodes=2, progress=False)
    _, meta = load_checkpoint(s["policy"])
    assert meta["obs_keys"] == keys and meta["task"] == "PickToss"

    assert main(["export", "--policy", s["policy"], "--out", str(tmp_path / "export")]) == 0
    out, err = capsys.readouterr()
    interface = json.loads((tmp_path / "export" / "policy_step.json").read_text())
    assert interface["meta"]["obs_keys"] == keys and interface["meta"]["task"] == "PickToss"
    try:
        import onnx  # noqa: F401
    except ImportError:
        assert "onnx_skipped" in interface
        lines = [ln for ln in err.splitlines() if "ONNX" in ln]
        assert len(lines) == 1 and "prism-robot[onnx]" in lines[0]


def test_refine_from_fresh_init_records_the_env_layout(tmp_path):
    from prism.rl.refine import refine
    s = refine(None, tmp_path / "fresh", tiny_ppo_config(), fresh=True, eval_episodes=2, progress=False,
               policy_cfg={"rnn_hidden": 8, "rnn_layers": 1, "mlp_hidden": (8,), "num_modes": 2,
                           "critic_hidden": (8,)})
    assert load_checkpoint(s["policy"])[1]["obs_keys"] == list(OBS_KEYS)


def test_every_option_of_every_subcommand_shows_its_default():
    import argparse

    from prism.cli import build_parser

    def walk(parser, path):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    yield from walk(sub, path + [name])
            elif action.option_strings and action.help is not argparse.SUPPRESS and \
                    not isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
                yield path, action      # hidden aliases (older spellings) are not shown, so carry no default

    missing = [f"prism {' '.join(p)} {a.option_strings[0]}" for p, a in walk(build_parser(), [])
               if "(default" not in (a.help or "") and "(required)" not in (a.help or "")]
    assert missing == []
    help_text = build_parser()._subparsers._group_actions[0].choices["eval"].format_help()
    assert "--episodes EPISODES   (default: 500)" in help_text


# ------------------------------------------------------------------ one naming scheme
def _subcommands(parser=None, path=()):
    """(path, parser) of every subcommand, groups (`demos`, `il`, `env`) included."""
    import argparse

    from prism.cli import build_parser
    parser = parser or build_parser()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield (*path, name), sub
                yield from _subcommands(sub, (*path, name))


SUBCOMMANDS = sorted(" ".join(p) for p, _ in _subcommands())


def test_every_command_is_listed():
    assert {"demos info", "demos augment", "il train", "refine", "run", "ui", "env state-api"} <= set(SUBCOMMANDS)


def test_top_level_help_names_every_benchmark():
    import argparse

    from prism.cli import build_parser
    bench = dict(_subcommands())[("bench",)]
    what = next(a for a in bench._actions if a.dest == "what" and not isinstance(a, argparse._SubParsersAction))
    line = next(ln for ln in build_parser().description.splitlines() if ln.strip().startswith("prism bench"))
    assert line.split()[2].split("|") == list(what.choices)


@pytest.mark.parametrize("path", SUBCOMMANDS)
def test_every_subcommand_help_ends_with_an_example_that_parses(path):
    import shlex

    from prism.cli import build_parser
    text = dict((" ".join(p), sp) for p, sp in _subcommands())[path].format_help()
    head, sep, example = text.rpartition("example:\n")
    assert sep, f"prism {path} --help has no example"
    lines = [ln.strip() for ln in example.strip().splitlines()]
    assert len(lines) == 1 and lines[0].startswith(f"prism {path}"), lines
    build_parser().parse_args(shlex.split(lines[0])[1:])     # a real invocation: it parses


def _parse(*argv):
    from prism.cli import build_parser
    return vars(build_parser().parse_args(list(argv)))


@pytest.mark.parametrize("old, new", [
    (["demos", "info", "d.hdf5"], ["demos", "info", "--dataset", "d.hdf5"]),
    (["demos", "replay", "d.hdf5", "--demo", "3"], ["demos", "replay", "--dataset", "d.hdf5", "--demo", "3"]),
    (["demos", "augment", "--source", "d.hdf5", "--out", "a.hdf5"],
     ["demos", "augment", "--dataset", "d.hdf5", "--out", "a.hdf5"]),
    (["demos", "augment", "d.hdf5", "--out", "a.hdf5"], ["demos", "augment", "--dataset", "d.hdf5", "--out", "a.hdf5"]),
    (["demos", "filter", "d.hdf5", "--out", "ok.hdf5"], ["demos", "filter", "--dataset", "d.hdf5", "--out", "ok.hdf5"]),
    (["demos", "merge", "a.hdf5", "b.hdf5", "--out", "ab.hdf5"],
     ["demos", "merge", "--dataset", "a.hdf5", "b.hdf5", "--out", "ab.hdf5"]),
    (["intent", "keep it upright"], ["intent", "--instruction", "keep it upright"]),
    (["ui", "runs/"], ["ui", "--runs", "runs/"]),
    (["run", "--resume", "runs/q"], ["run", "--out", "runs/q", "--resume"]),
    (["refine", "--resume", "runs/r", "--policy", "il.pt"],
     ["refine", "--policy", "il.pt", "--out", "runs/r", "--resume"]),
    (["il", "train", "--dataset", "d.hdf5", "--resume", "runs/il"],
     ["il", "train", "--dataset", "d.hdf5", "--out", "runs/il", "--resume"]),
])
def test_old_and_new_spellings_parse_to_the_same_values(old, new):
    a, b = _parse(*old), _parse(*new)
    assert a == b
    assert not [k for k in a if k.startswith("_old_")]       # the aliases leave nothing behind


def test_inputs_have_one_name_in_every_subcommand():
    a = _parse("demos", "augment", "--source", "d.hdf5", "--out", "a.hdf5")
    assert a["dataset"] == "d.hdf5" and "source" not in a
    assert _parse("demos", "merge", "a.hdf5", "b.hdf5", "--out", "ab.hdf5")["dataset"] == ["a.hdf5", "b.hdf5"]
    assert _parse("demos", "replay", "d.hdf5", "--demo", "demo_3")["demo"] == "demo_3"   # a name, as outputs use
    assert _parse("demos", "replay", "d.hdf5", "--demo", "3")["demo"] == 3
    assert _parse("ui")["runs"] == "runs"
    assert _parse("intent", "--json")["instruction"] is None


@pytest.mark.parametrize("argv, message", [
    (["demos", "info"], "required: --dataset"),
    (["demos", "augment", "--out", "a.hdf5"], "required: --dataset"),
    (["demos", "augment", "--source", "a.hdf5", "--dataset", "b.hdf5", "--out", "o.hdf5"], "with different values"),
    (["refine", "--policy", "il.pt"], "required: --out"),
    (["run", "--resume"], "give --out DIR"),
    (["refine", "--resume"], "give --out DIR"),
    (["run", "--resume", "runs/a", "--out", "runs/b"], "short for --out runs/a --resume"),
])
def test_naming_errors_are_usage_errors(argv, message, capsys):
    from prism.cli import build_parser
    with pytest.raises(SystemExit) as ei:
        build_parser().parse_args(argv)
    assert ei.value.code == 2
    err = capsys.readouterr().err
    assert message in err and f"usage: prism {argv[0]}" in err


@pytest.mark.parametrize("path, needed", [("run", []), ("refine", []), ("il train", ["--dataset", "d.hdf5"])])
def test_resume_means_the_same_everywhere(path, needed):
    """--resume is a switch that continues the work in --out; --resume DIR is short for --out DIR --resume."""
    cmd = [*path.split(), *needed]
    base = [*cmd, "--out", "runs/x"]
    assert _parse(*base)["resume"] is False
    assert _parse(*base, "--resume")["resume"] is True
    assert _parse(*cmd, "--resume", "runs/x") == _parse(*base, "--resume")
    assert _parse(*cmd, "--resume", "runs/x", "--out", "runs/x")["out"] == "runs/x"
    help_text = " ".join(dict((" ".join(p), sp) for p, sp in _subcommands())[path].format_help().split())
    assert "--resume DIR is short for --out DIR --resume" in help_text


def test_run_resume_reaches_the_pipeline_as_the_run_directory(monkeypatch, capsys):
    import prism.pipeline as pipeline
    seen = []
    monkeypatch.setattr(pipeline, "run_pipeline", lambda **kw: seen.append(kw) or {"run_dir": kw["out"]})
    monkeypatch.setattr("prism.interrupt.install_interrupt_handler", lambda: None)
    assert main(["run", "--resume", "runs/q"]) == 0
    assert main(["run", "--out", "runs/q", "--resume"]) == 0
    assert main(["run", "--out", "runs/new"]) == 0
    assert [(kw["out"], kw["resume"]) for kw in seen] == [("runs/q", "runs/q"), ("runs/q", "runs/q"),
                                                          ("runs/new", None)]
