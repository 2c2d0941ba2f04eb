"""The comparison's arithmetic: the "learned" marker, the per-seed table, the training curve."""
import csv
import json

import pytest

from prism.compare import compare_table, learned_step, training_curve


def test_learned_step_finds_the_start_of_the_plateau():
    steps = [1000.0 * i for i in range(1, 101)]
    reward = [min(i, 40) * 1.0 for i in range(1, 101)]    # rises for 40 points, then flat
    got = learned_step(steps, reward, window_steps=20_000, tol=0.05, smooth=1)
    assert got == pytest.approx(40_000, abs=2_000)


def test_learned_step_is_none_when_the_reward_keeps_moving_or_the_curve_is_short():
    steps = [1000.0 * i for i in range(1, 101)]
    assert learned_step(steps, [float(i) for i in range(100)], window_steps=20_000, tol=0.05) is None
    zigzag = [10.0 if i % 2 else 20.0 for i in range(100)]
    assert learned_step(steps, zigzag, window_steps=20_000, tol=0.1, smooth=1) is None
    assert learned_step(steps[:10], [5.0] * 10, window_steps=20_000) is None   # shorter than the window


def test_learned_step_smoothing_tolerates_noise_around_a_level():
    steps = [1000.0 * i for i in range(1, 201)]
    noisy = [50.0 + (3.0 if i % 2 else -3.0) for i in range(200)]   # +-6 % around 50
    assert learned_step(steps, noisy, window_steps=30_000, tol=0.05, smooth=1) is None
    assert learned_step(steps, noisy, window_steps=30_000, tol=0.05, smooth=2) is not None


def _record(seed, il, hybrid, auto, eo, learned):
    return {"seed": seed, "success": {"il": il, "refine": 1.0, "hybrid": hybrid, "auto": auto, "eureka-only": eo},
            "wall_s": {"il": 100.0 + seed, "hybrid": 600.0, "auto": 500.0, "eureka-only": 700.0},
            "learned_step": {"hybrid": learned, "auto": None, "eureka-only": 1e5},
            "levels": {"il": {"success": 0.01 * seed}}}


def test_compare_table_mean_std_and_missing_markers():
    t = compare_table([_record(0, 0.8, 0.98, 0.85, 0.0, 3e6), _record(1, 0.9, 0.96, 0.95, 0.0, None)])
    assert t["success"]["il"]["mean"] == pytest.approx(0.85)
    assert t["success"]["il"]["std"] == pytest.approx(0.05)
    assert t["success"]["hybrid"]["values"] == [0.98, 0.96]
    assert t["wall_s"]["il"]["mean"] == pytest.approx(100.5)
    assert t["success"]["il_on_personalization_task"]["values"] == [0.0, 0.01]
    assert t["success"]["refine_on_personalization_task"]["n"] == 0          # not measured: no number
    assert list(t["wall_s"]) == ["il", "hybrid", "auto", "eureka-only"]     # pipeline order
    assert t["learned_env_steps"]["hybrid"]["mean"] == 3e6 and t["learned_env_steps"]["hybrid"]["seeds_learned"] == 1
    assert t["learned_env_steps"]["auto"]["mean"] is None and t["learned_env_steps"]["auto"]["seeds_learned"] == 0


def _write_candidate(pdir, it, cand, rows, task="PickPlaceUpright", num_envs=4):
    train = pdir / f"iter_{it:03d}" / f"cand_{cand}" / "train"
    train.mkdir(parents=True)
    (train / "config.json").write_text(json.dumps({"ppo": {"task": task, "num_envs": num_envs}}))
    with open(train / "metrics.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["env_steps", "place_success", "upright_success", "term/task_success",
                                           "term/pers", "term/pers/place"])
        w.writeheader()
        for r in rows:
            w.writerow(r)


def test_training_curve_chains_the_chosen_candidates_and_skips_the_first_horizon(tmp_path):
    # PickPlaceUpright's horizon is 120 steps: with 4 envs, rows up to 480 env steps are left out
    row = lambda s, pers: {"env_steps": s, "place_success": 0.5, "upright_success": 1.0,   # noqa: E731
                           "term/task_success": 0.25, "term/pers": pers, "term/pers/place": 99.0}
    _write_candidate(tmp_path, 0, 0, [row(256, 1.0), row(512, 2.0), row(1024, 3.0)])
    _write_candidate(tmp_path, 1, 0, [row(512, 9.0), row(1024, 9.0)])       # not chosen
    _write_candidate(tmp_path, 1, 1, [row(512, 4.0), row(1024, 5.0), {"env_steps": 1536, "term/pers": ""}])
    (tmp_path / "summary.json").write_text(json.dumps({"metrics_per_iteration": [
        {"iteration": 1, "candidate": 0, "env_steps": 1024}, {"iteration": 2, "candidate": 1, "env_steps": 2048}]}))
    c = training_curve(tmp_path)
    assert c["env_steps"] == [512, 1024, 1024 + 512, 1024 + 1024]
    # total reward: the top-level terms only (task_success + pers), not the sub-terms
    assert c["reward"] == pytest.approx([2.25, 3.25, 4.25, 5.25])
    assert c["place_success"] == [0.5] * 4


def test_corrupt_outputs_and_mismatched_runs_are_named(tmp_path):
    from prism.compare import run_compare
    from prism.pipeline import PipelineError
    _write_candidate(tmp_path, 0, 0, [{"env_steps": 512, "term/pers": 1.0}])
    (tmp_path / "summary.json").write_text(json.dumps({"metrics_per_iteration": [{"iteration": 1, "candidate": 0}]}))
    (tmp_path / "iter_000" / "cand_0" / "train" / "metrics.csv").write_text("garbage\n1,2\n")
    with pytest.raises(PipelineError, match="metrics.csv"):
        training_curve(tmp_path)
    (tmp_path / "summary.json").write_text("{truncated")
    with pytest.raises(PipelineError, match="summary.json"):
        training_curve(tmp_path)
    with pytest.raises(PipelineError, match="at least one seed"):
        run_compare(preset="quick", out=str(tmp_path / "c"), seeds=0, progress=False)
    for jobs in (0, -1, 1.5, True):
        with pytest.raises(PipelineError, match="--jobs"):
            run_compare(preset="quick", out=str(tmp_path / "c"), seeds=1, progress=False, jobs=jobs)
    seed0 = tmp_path / "c" / "seed0"
    seed0.mkdir(parents=True)
    (seed0 / "run_config.json").write_text(json.dumps({"format": "prism-run-2", "preset": "default", "seed": 0}))
    with pytest.raises(PipelineError, match="preset 'default'"):
        run_compare(preset="quick", out=str(tmp_path / "c"), seeds=1, progress=False)
    assert (seed0 / "run_config.json").exists()        # nothing of the other run was touched


def test_outputs_after_each_seed_say_how_many_finished(tmp_path, monkeypatch):
    import prism.compare as cmp

    monkeypatch.setattr(cmp, "plot_figure3", lambda per_seed, path: path.write_bytes(b"png"))
    recs = [dict(_record(0, 0.8, 0.98, 0.85, 0.0, 3e6), curves={}, evals={})]
    cmp.write_outputs(recs, "default", 3, tmp_path)
    md = (tmp_path / "compare.md").read_text()
    assert md.startswith("# PRISM compare: preset `default`, 1 of 3 seeds finished")
    assert "| hybrid | 3.00 M ± 0.00 M | 1 of 1 |" in md
    got = json.loads((tmp_path / "compare.json").read_text())
    assert got["seeds"] == 3 and got["seeds_finished"] == 1 and got["table"]["success"]["hybrid"]["values"] == [0.98]
    recs.append(dict(_record(1, 0.9, 0.96, 0.95, 0.0, None), curves={}, evals={}))
    recs.append(dict(_record(2, 0.9, 0.97, 0.95, 0.0, None), curves={}, evals={}))
    cmp.write_outputs(recs, "default", 3, tmp_path)
    assert (tmp_path / "compare.md").read_text().startswith("# PRISM compare: preset `default`, 3 seeds\n")


def test_a_comparison_without_eureka_only_says_so(tmp_path, monkeypatch):
    import prism.compare as cmp
    from prism.pipeline import PipelineError

    monkeypatch.setattr(cmp, "plot_figure3", lambda per_seed, path: path.write_bytes(b"png"))
    recs = []
    for s, (hyb, auto) in enumerate([(0.99, 0.9), (1.0, 0.7)]):
        r = dict(_record(s, 0.9, hyb, auto, None, 2e6), curves={}, evals={})
        del r["success"]["eureka-only"], r["wall_s"]["eureka-only"], r["learned_step"]["eureka-only"]
        recs.append(r)
    got = cmp.write_outputs(recs, "default", 2, tmp_path, modes=("hybrid", "auto"))
    md = (tmp_path / "compare.md").read_text()
    assert "eureka-only (from scratch)" not in md and "| eureka-only |" not in md
    assert "Hybrid beats auto (mean): **True**." in md and "Not run: eureka-only (--modes)." in md
    assert got["modes"] == ["hybrid", "auto"] and got["eureka_only_fails"] is None and got["hybrid_beats_auto"]
    for bad, what in ((("auto",), "hybrid is always compared"), (("hybrid", "scratch"), "unknown mode")):
        with pytest.raises(PipelineError, match=what):
            cmp.run_compare(preset="quick", out=str(tmp_path / "c"), seeds=1, progress=False, modes=bad)
    assert not (tmp_path / "c").exists()               # refused before any run started
    assert cmp.check_modes(("eureka-only", "hybrid")) == ("hybrid", "eureka-only")
