"""PRISM's error hierarchy and how the CLI reports errors: user errors as one line, bugs with a traceback."""
import importlib
import inspect
import subprocess
import sys
from pathlib import Path

import pytest

import prism.cli as cli
from prism.errors import (ConfigError, DatasetError, FeedbackError, InstructionError, LLMError, PersonalizeError,
                          PipelineError, PrismError, RewardError)

ROOT = Path(__file__).resolve().parents[1]


def _prism_modules():
    """Every module under prism/ (personalize/, rl/, rewards/ are namespace packages: walk the files)."""
    for f in sorted((ROOT / "prism").rglob("*.py")):
        rel = f.relative_to(ROOT)
        if any((ROOT / d).with_suffix(".py").exists() for d in rel.parents if d.parts):
            continue                         # a folder shadowed by a module of the same name is not importable
        yield importlib.import_module(".".join(rel.with_suffix("").parts).removesuffix(".__init__"))


def test_every_project_exception_is_a_prism_error():
    found = {}
    for mod in _prism_modules():
        for obj in vars(mod).values():
            if inspect.isclass(obj) and issubclass(obj, BaseException) and obj.__module__.startswith("prism"):
                found[f"{obj.__module__}.{obj.__qualname__}"] = obj
    assert len(found) >= 20, sorted(found)
    # private names (_NRejected, ...) are control-flow signals caught where they are raised
    stray = sorted(n for n, c in found.items() if not issubclass(c, PrismError) and not c.__name__.startswith("_"))
    assert not stray, f"not PrismError subclasses: {stray}"


def test_duplicated_classes_are_one_class_under_their_old_names():
    import prism.demos
    import prism.demos.dataset_io
    import prism.il
    import prism.il.dataset
    import prism.personalize.llm_author
    import prism.personalize.loop
    import prism.personalize.sandbox
    import prism.rewards.manager
    assert prism.il.dataset.DatasetError is prism.demos.dataset_io.DatasetError is prism.demos.DatasetError \
        is prism.il.DatasetError is DatasetError
    assert prism.rewards.manager.RewardError is prism.personalize.sandbox.RewardError is RewardError
    assert issubclass(prism.personalize.sandbox.RewardTimeout, RewardError)
    assert prism.personalize.loop.PersonalizeError is PersonalizeError
    assert prism.personalize.llm_author.LLMError is LLMError


def test_former_value_and_runtime_errors_still_are():
    from prism.il.dataset import EmptySplitError
    from prism.personalize.feedback import FeedbackChannelError, FeedbackFileError
    from prism.personalize.prompts import NoCodeError
    for cls in (ConfigError, InstructionError, FeedbackFileError, NoCodeError):
        assert issubclass(cls, ValueError), cls
    for cls in (DatasetError, EmptySplitError, PersonalizeError, LLMError, RewardError, FeedbackChannelError):
        assert issubclass(cls, RuntimeError), cls
    assert issubclass(FeedbackFileError, FeedbackError) and issubclass(FeedbackChannelError, FeedbackError)
    assert issubclass(NoCodeError, LLMError)


def test_dataset_error_plain_and_located():
    e = DatasetError("dataset a.hdf5: file not found")
    assert str(e) == "dataset a.hdf5: file not found" and e.path is None
    e = DatasetError("a.hdf5", "contains NaN or inf", "demo_1", "actions")
    assert str(e) == "dataset a.hdf5, demo 'demo_1', field 'actions': contains NaN or inf"
    assert (e.path, e.demo, e.field, e.reason) == ("a.hdf5", "demo_1", "actions", "contains NaN or inf")


def test_user_input_value_checks_raise_config_errors():
    from prism.demos.collect import collect
    from prism.il.train import ILConfig
    from prism.personalize.executors import make_executor
    from prism.policies.gmm_rnn import GMMRNNConfig
    with pytest.raises(ConfigError, match="operator"):
        collect("joystick", "PickToss", 1, "unused.hdf5")
    with pytest.raises(ConfigError, match="lr"):
        ILConfig(lr=0.0)
    with pytest.raises(ConfigError, match="min_std"):
        GMMRNNConfig(obs_dim=3, act_dim=2, min_std=0.0)
    with pytest.raises(ConfigError, match="executor"):
        make_executor("slurm")


def _main(monkeypatch, capsys, *argv):
    monkeypatch.setattr("prism.interrupt.install_interrupt_handler", lambda: None)
    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_user_error_is_one_line_without_traceback(monkeypatch, capsys, tmp_path):
    rc, _, err = _main(monkeypatch, capsys, "demos", "info", str(tmp_path / "missing.hdf5"))
    assert rc == 2
    assert err.splitlines() == [f"prism: error: dataset {tmp_path / 'missing.hdf5'}: file not found"]
    rc, _, err = _main(monkeypatch, capsys, "eval", "--policy", str(tmp_path / "nonexistent.pt"))
    assert rc == 2 and len(err.splitlines()) == 1 and err.startswith("prism: error: checkpoint ")
    assert "Traceback" not in err
    # a policy of another observation layout: a user error that says so, not a shape error in the env
    from prism.policies.gmm_rnn import GMMRNNConfig, GMMRNNPolicy, save_checkpoint
    from prism.sim.vec_env import OBS_DIM
    older = save_checkpoint(tmp_path / "older.pt", GMMRNNPolicy(GMMRNNConfig(obs_dim=OBS_DIM - 1, rnn_hidden=16,
                                                                             mlp_hidden=(16,))), {"task": "PickToss"})
    rc, _, err = _main(monkeypatch, capsys, "eval", "--policy", str(older), "--episodes", "1")
    assert rc == 2 and len(err.splitlines()) == 1 and "another observation layout" in err, err
    # personalize refuses it before it shows what success will mean, and writes nothing
    rc, out, err = _main(monkeypatch, capsys, "personalize", "--policy", str(older), "--out", str(tmp_path / "p"))
    assert rc == 2 and len(err.splitlines()) == 1 and "another observation layout" in err, err
    assert "Success will be measured" not in out and not (tmp_path / "p").exists()


def test_user_error_exit_status_of_the_command(tmp_path):
    res = subprocess.run([sys.executable, "-m", "prism.cli", "demos", "info", str(tmp_path / "missing.hdf5")],
                         cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 2
    assert res.stderr.splitlines() == [f"prism: error: dataset {tmp_path / 'missing.hdf5'}: file not found"]


@pytest.mark.parametrize("exc", [KeyError("obs"), ValueError("operands could not be broadcast")])
def test_bug_prints_traceback_and_where_to_report(monkeypatch, capsys, exc):
    def broken(a):
        raise exc
    monkeypatch.setattr(cli, "cmd_demos", broken)
    rc, _, err = _main(monkeypatch, capsys, "demos", "info", "any.hdf5")
    assert rc == 1
    assert "Traceback (most recent call last)" in err and f"{type(exc).__name__}: " in err
    assert "in broken" in err
    assert err.rstrip().splitlines()[-1].startswith("prism: this is a bug in PRISM")
    assert "report it" in err and "prism: error:" not in err


# ------------------------------------------------------------------ prism personalize --workers
def test_personalize_workers_precedence():
    from prism.pipeline import PRESETS, resolve_personalize_config
    assert PRESETS["default"].personalize.workers == 1
    assert resolve_personalize_config("default").workers == 1                 # the preset's
    assert resolve_personalize_config("default", workers=3).workers == 3      # the command line wins
    assert resolve_personalize_config("quick").workers == 1                   # PersonalizeConfig's default
    assert resolve_personalize_config("quick", workers=2).workers == 2
    cfg = resolve_personalize_config("default", workers=2, overrides={"goal_input_gain": 4.0}, seed=5)
    assert (cfg.goal_input_gain, cfg.seed, cfg.candidates) == (4.0, 5, PRESETS["default"].personalize.candidates)
    with pytest.raises(ConfigError, match="unknown preset"):
        resolve_personalize_config("huge")


@pytest.mark.parametrize("argv, workers", [((), 1), (("--workers", "3"), 3)])
def test_cli_personalize_workers_reach_the_loop(monkeypatch, capsys, tmp_path, argv, workers):
    import prism.personalize.loop as loop_mod
    seen = {}

    class FakeLoop:
        def __init__(self, cfg, *args, **kwargs):
            seen["cfg"] = cfg

        def run(self):
            return {"task": seen["cfg"].task, "success_rate": 0.5, "place_success": 0.5, "upright_success": 0.5}

    monkeypatch.setattr(loop_mod, "PersonalizationLoop", FakeLoop)
    rc, out, err = _main(monkeypatch, capsys, "personalize", "--preset", "default", "--feedback", "none",
                         "--out", str(tmp_path / "p"), *argv)
    assert rc == 0, err
    assert seen["cfg"].workers == workers
    assert "personalized success" in out
