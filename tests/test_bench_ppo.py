"""`prism bench ppo`: the RecurrentPPO and env-only figures, on a tiny budget (not a measurement)."""
import sys
import tomllib
from pathlib import Path

import pytest

TINY = dict(num_envs=16, threads=1, iterations=1, rollout_len=16, rnn_hidden=32, critic_hidden=(32, 16))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """The bench on a tiny budget, with the process's temporary directory pointed at a fresh one
    (returned as ``tiny["_tempdir"]``) to see what the bench leaves there."""
    import tempfile

    from prism.bench.ppo import bench_ppo
    before, tempfile.tempdir = tempfile.tempdir, str(tmp_path_factory.mktemp("tempdir"))
    try:
        return bench_ppo(**TINY) | {"_tempdir": Path(tempfile.tempdir)}
    finally:
        tempfile.tempdir = before


def test_recurrentppo_and_env_only_figures_sit_next_to_prism_and_sb3(tiny):
    r = tiny
    keys = list(r)
    assert keys[:7] == ["env_steps_per_s", "recurrentppo_env_steps_per_s", "ratio_vs_recurrentppo",
                        "env_only_env_steps_per_s", "ratio_to_env_only", "sb3_env_steps_per_s", "ratio_vs_sb3"]
    assert "recurrentppo_missing" not in r
    for k in ("env_steps_per_s", "recurrentppo_env_steps_per_s", "env_only_env_steps_per_s", "sb3_env_steps_per_s"):
        assert r[k] > 0, k
    assert r["ratio_vs_recurrentppo"] == pytest.approx(r["env_steps_per_s"] / r["recurrentppo_env_steps_per_s"], rel=0.01)
    assert r["ratio_to_env_only"] == pytest.approx(r["env_steps_per_s"] / r["env_only_env_steps_per_s"], rel=0.01)
    # PRISM steps the same env and does more, so it is slower than the env alone
    assert r["ratio_to_env_only"] < 1
    # the bounds against SB3's MLP hold as before
    assert r["ratio_vs_sb3"] < r["ratio_vs_sb3_upper_bound"]
    assert r["ratio_vs_sb3"] < r["ratio_vs_sb3_at_matmul_peak"] <= r["ratio_vs_sb3_at_matmul_peak_actor_only"]
    assert r["ratio_vs_sb3"] < r["ratio_vs_sb3_lstm_kernel_only"] < r["ratio_vs_sb3_upper_bound"]
    # the like-for-like ratios' bounds: above the measured ratio, and the same FLOP model as SB3's
    assert r["ratio_vs_recurrentppo"] < r["ratio_vs_recurrentppo_at_matmul_peak"]
    assert r["ratio_to_env_only"] < r["ratio_to_env_only_at_matmul_peak"]
    assert r["ratio_vs_recurrentppo"] < r["ratio_vs_recurrentppo_lstm_kernel_only"]
    assert r["ratio_to_env_only"] < r["ratio_to_env_only_lstm_kernel_only"]
    assert r["ratio_vs_recurrentppo_at_matmul_peak"] / r["ratio_vs_sb3_at_matmul_peak"] == pytest.approx(
        r["ratio_vs_recurrentppo"] / r["ratio_vs_sb3"], rel=0.02)


def test_recurrentppo_runs_prisms_lstm_rollout_and_update_shape(tiny):
    r = tiny
    assert r["env_steps"] == 16 * 16
    assert r["ppo"] | {"prism_epochs_done": None} == {"rollout_len": 16, "epochs": 4, "minibatches": 4,
                                                       "sb3_batch_size": 16 * 16 // 4, "prism_epochs_done": None}
    assert "LSTM 2x32 + MLP 32, critic 32x16 (RecurrentPPO)" in r["policy"]
    ph = r["phases_s"]["recurrentppo"]
    assert ph["env_stepping"] > 0 and ph["update"] > 0 and ph["policy_and_storage"] > 0, ph
    parts = ph["env_stepping"] + ph["policy_and_storage"] + ph["update"] + ph["other"]
    assert parts == pytest.approx(ph["total"], abs=0.01)
    assert ph["total"] == pytest.approx(r["env_steps"] / r["recurrentppo_env_steps_per_s"], rel=0.01)


def test_the_sb3_learners_leave_no_log_folder_in_the_temporary_directory(tiny):
    # SB3 makes an empty SB3-<date> folder there per learner unless it is given a logger
    assert sorted(p.name for p in tiny["_tempdir"].iterdir() if p.name.startswith("SB3-")) == []


def test_the_pipelines_layout_is_one_process_and_the_env_alone_runs_in_it(tiny):
    assert (tiny["processes"], tiny["startup_s"], list(tiny["env_only_by_layout"])) == (1, 0, ["1x1"])


def test_without_sb3_contrib_prisms_figures_remain_and_the_extra_is_named(monkeypatch):
    from prism.bench.ppo import bench_ppo
    monkeypatch.setitem(sys.modules, "sb3_contrib", None)  # import fails as if not installed
    # over two data-parallel processes: the env alone is stepped in both layouts, the faster the limit
    r = bench_ppo(**(TINY | {"threads": 2}), processes=2)
    assert (r["processes"], r["threads_per_process"], r["threads"]) == (2, 1, 2) and r["startup_s"] > 0
    assert set(r["env_only_by_layout"]) == {"1x2", "2x1"}
    assert r["env_only_env_steps_per_s"] == pytest.approx(max(r["env_only_by_layout"].values()), rel=0.01)
    assert 0 < r["ratio_to_env_only"] < r["ratio_to_env_only_lstm_kernel_only"]
    assert r["recurrentppo_env_steps_per_s"] is None and r["ratio_vs_recurrentppo"] is None
    assert r["ratio_vs_recurrentppo_at_matmul_peak"] is None and r["ratio_to_env_only_at_matmul_peak"] > 0
    assert r["ratio_vs_recurrentppo_lstm_kernel_only"] is None and r["ratio_to_env_only_lstm_kernel_only"] > 0
    assert "sb3-contrib" in r["recurrentppo_missing"] and "prism-robot[bench]" in r["recurrentppo_missing"]
    assert r["env_steps_per_s"] > 0 and r["env_only_env_steps_per_s"] > 0 and r["sb3_env_steps_per_s"] > 0
    assert set(r["phases_s"]) == {"prism", "sb3"}


def test_the_bench_and_dev_extras_install_sb3_contrib():
    extras = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    for name in ("bench", "dev"):
        assert any(d.startswith("sb3-contrib") for d in extras[name]), name
        assert any(d.startswith("stable-baselines3") for d in extras[name]), name


def test_importing_prism_first_shortens_the_openmp_spin_unless_the_user_chose():
    import os
    import subprocess
    import sys

    code = "import os, prism, torch; print(os.environ.get('GOMP_SPINCOUNT'))"
    base = {k: v for k, v in os.environ.items() if k not in ("GOMP_SPINCOUNT", "OMP_WAIT_POLICY")}

    def spin(**env):
        return subprocess.run([sys.executable, "-c", code], env={**base, **env}, capture_output=True,
                              text=True, check=True).stdout.strip()

    assert spin() == "1000"
    assert spin(GOMP_SPINCOUNT="50000") == "50000"
    assert spin(OMP_WAIT_POLICY="PASSIVE") == "None"


def test_a_training_stage_warns_when_torch_was_imported_before_prism(tmp_path, monkeypatch):
    import os
    import subprocess
    import sys
    import warnings

    import prism
    from prism.policies.gmm_rnn import ActorCritic, GMMRNNConfig
    from prism.rl.ppo import PPOConfig, PPOTrainer
    from prism.sim.vec_env import OBS_DIM

    # what prism records at import, in fresh processes (the import order is the point)
    code = "import warnings; warnings.simplefilter('always'); {first}; prism.warn_if_threads_spin()"
    base = {k: v for k, v in os.environ.items() if k not in ("GOMP_SPINCOUNT", "OMP_WAIT_POLICY")}

    def stderr(first, **env):
        return subprocess.run([sys.executable, "-c", code.format(first=first)], env={**base, **env},
                              capture_output=True, text=True, check=True).stderr

    assert "torch was imported before prism" in stderr("import torch, prism")
    assert "torch was imported before prism" not in stderr("import prism, torch")
    assert "torch was imported before prism" not in stderr("import torch, prism", GOMP_SPINCOUNT="1000")
    # and a real PPO trainer checks it when built
    cfg = PPOConfig(num_envs=2, rollout_len=4, total_steps=8, bc_coef=0.0, threads=1, torch_threads=1)
    for spins, expected in ((True, 1), (False, 0)):
        monkeypatch.setattr(prism, "TORCH_IMPORTED_FIRST", spins)
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            PPOTrainer(ActorCritic(GMMRNNConfig(obs_dim=OBS_DIM)), cfg, tmp_path / str(spins), progress=False)
        assert sum("torch was imported before prism" in str(w.message) for w in seen) == expected


def test_the_env_only_figure_is_the_faster_of_a_measurement_before_and_one_after_prism(monkeypatch):
    import prism.bench.ppo as bench
    real, seen = bench.env_only_seconds, []

    def slow_first(*args, **kwargs):  # the first measurement as if the host were three times slower
        s = real(*args, **kwargs) * (3.0 if not seen else 1.0)
        seen.append(s)
        return s
    monkeypatch.setattr(bench, "env_only_seconds", slow_first)
    r = bench.bench_ppo(**TINY)
    assert len(seen) == 2
    assert r["env_only_env_steps_per_s"] == pytest.approx(r["env_steps"] / min(seen), rel=0.01)
