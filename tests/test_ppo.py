import numpy as np
import pytest
import torch

from prism.sim.vec_env import OBS_DIM
from prism.evaluate import evaluate_policy
from prism.policies.gmm_rnn import ActorCritic, GMMRNNConfig
from prism.rl.ppo import PPOConfig, PPOTrainer, RefineError, clipped_surrogate, compute_gae


def _reference_gae(r, v, d, last_v, gamma, lam):
    """Textbook definition: A_t = sum_k (gamma*lam)^k delta_{t+k}, truncated at episode ends."""
    T, N = r.shape
    v_next = np.concatenate([v[1:], last_v[None]], 0)
    delta = r + gamma * v_next * (1 - d) - v
    adv = np.zeros_like(r)
    for n in range(N):
        for t in range(T):
            acc, disc = 0.0, 1.0
            for k in range(t, T):
                acc += disc * delta[k, n]
                if d[k, n]:
                    break
                disc *= gamma * lam
            adv[t, n] = acc
    return adv


def test_gae_matches_reference():
    rng = np.random.default_rng(0)
    T, N = 12, 3
    r, v = rng.normal(size=(T, N)), rng.normal(size=(T, N))
    d = (rng.random((T, N)) < 0.2).astype(float)
    last = rng.normal(size=N)
    adv, ret = compute_gae(*(torch.tensor(x, dtype=torch.float64) for x in (r, v, d, last)), 0.97, 0.9)
    ref = _reference_gae(r, v, d, last, 0.97, 0.9)
    np.testing.assert_allclose(adv.numpy(), ref, atol=1e-10)
    np.testing.assert_allclose(ret.numpy(), ref + v, atol=1e-10)


def test_clipped_objective_on_hand_made_numbers():
    old = torch.zeros(4)
    new = torch.log(torch.tensor([1.5, 0.5, 1.05, 0.7]))
    adv = torch.tensor([1.0, 1.0, -2.0, -1.0])
    loss, kl, frac = clipped_surrogate(new, old, adv, clip=0.2)
    # per sample min(r*A, clip(r)*A): 1.2, 0.5, -2.1, -0.8 -> mean -0.05; loss is its negative
    assert loss.item() == pytest.approx(-(1.2 + 0.5 - 2.1 - 0.8) / 4)
    assert frac.item() == pytest.approx(0.75)
    assert kl.item() > 0


def _small_cfg(**kw):
    base = dict(task="PickToss", num_envs=8, rollout_len=16, bptt_len=8, total_steps=8 * 16 * 3, bc_coef=0.0,
                critic_warmup_iters=0, eval_every=0, epochs=2, minibatches=2, threads=1, torch_threads=1)
    base.update(kw)
    return PPOConfig(**base)


def _model(seed=0):
    torch.manual_seed(seed)
    return ActorCritic(GMMRNNConfig(obs_dim=OBS_DIM, rnn_hidden=32, mlp_hidden=(32,), num_modes=2, critic_hidden=(32,)))


def test_bc_term_raises_demo_log_likelihood(tmp_path, small_demos):
    from prism.il.dataset import SequenceDataset
    from prism.il.train import masked_nll
    demos = SequenceDataset(small_demos, seq_length=10)
    model = _model()
    cfg = _small_cfg(bc_coef=5.0, actor_lr=1e-3)
    model.actor.set_std_bounds(cfg.std_min, cfg.std_max)  # compare likelihoods under the same std clamp
    batch = demos.get_batch(np.arange(min(64, len(demos))))
    with torch.no_grad():
        before = masked_nll(model.actor, batch).item()
    trainer = PPOTrainer(model, cfg, tmp_path, demo_dataset=demos, progress=False)
    trainer.train()
    with torch.no_grad():
        after = masked_nll(model.actor, batch).item()
    assert after < before - 0.5, (before, after)


def test_ppo_learns_reaching_from_scratch(tmp_path):
    cfg = PPOConfig(task="Reach", num_envs=64, rollout_len=32, total_steps=64 * 32 * 40, bc_coef=0.0,
                    critic_warmup_iters=0, eval_every=0, actor_lr=3e-4, clip=0.2, std_min=0.1, std_max=0.5,
                    reward_terms={"task_success": 1.0, "reach_tanh": 0.1}, seed=0)
    torch.manual_seed(0)
    model = ActorCritic(GMMRNNConfig(obs_dim=OBS_DIM, rnn_hidden=64, mlp_hidden=(64,), num_modes=1))
    before = evaluate_policy(model.actor, "Reach", episodes=64, seed=3)["success_rate"]
    PPOTrainer(model, cfg, tmp_path, progress=False).train()
    after = evaluate_policy(model.actor, "Reach", episodes=64, seed=3, mode="mean_of_best")["success_rate"]
    assert before == 0.0 and after >= 0.1, (before, after)


def test_resume_reproduces_the_same_next_iteration(tmp_path):
    cfg = _small_cfg(total_steps=8 * 16 * 3)
    full = PPOTrainer(_model(), cfg, tmp_path / "full", progress=False)
    full.train()
    # a run stopped after 2 iterations, then resumed from its checkpoint in a new trainer
    part = PPOTrainer(_model(), PPOConfig(**{**cfg.__dict__, "total_steps": 8 * 16 * 2}), tmp_path / "part",
                      progress=False)
    part.train()
    resumed = PPOTrainer(_model(seed=99), cfg, tmp_path / "part", progress=False)
    resumed.load(tmp_path / "part" / "last.pt")
    resumed.train()
    assert resumed.iteration == full.iteration == 3
    a, b = full.history[-1], resumed.history[-1]
    for k in ("train_success", "value_loss", "pg_loss", "approx_kl"):
        if k in a:
            assert a[k] == pytest.approx(b[k], rel=1e-6, abs=1e-9, nan_ok=True), k
    for (n, p), (_, q) in zip(full.model.state_dict().items(), resumed.model.state_dict().items()):
        assert torch.equal(p, q), n


def test_rollout_values_are_the_critics_of_each_stored_step(tmp_path):
    # the runner takes the critic's values after the rollout in one pass: they must be the values
    # of the observations the policy acted on, step by step, and the bootstrap the last one's
    trainer = PPOTrainer(_model(), _small_cfg(), tmp_path, progress=False)
    trainer.collect()
    buf = trainer.buf
    with torch.no_grad():
        for t in range(buf.T):
            assert torch.equal(buf.values[t], trainer.model.value(buf.obs[t])), t
        assert torch.equal(buf.last_value, trainer.model.value(torch.as_tensor(trainer.obs)))
    assert buf.values.abs().sum() > 0


def test_segments_run_in_length_groups_give_the_padded_log_probs_and_gradients(tmp_path):
    # short episodes cut many chunks in two; the update runs the short pieces as their own batch,
    # cut to their longest, which must be the same computation as padding every one to bptt_len
    trainer = PPOTrainer(_model(), _small_cfg(rollout_len=32, bptt_len=16), tmp_path, progress=False)
    buf = trainer.buf
    trainer.collect()
    buf.starts[5, :3] = 1.0     # episode starts mid-chunk: pieces of 5, 11, 2 and 14 steps
    buf.starts[18, 2:5] = 1.0
    adv, ret = buf.advantages(0.99, 0.95)
    seg = buf.actor_segments(adv, ret, 16)
    lengths = seg["mask"].sum(1).long()
    assert (lengths <= 8).any() and (lengths > 8).any()
    idx = torch.arange(len(lengths)).flip(0)     # any order of the segments
    actor, alg = trainer.model.actor, trainer.alg

    def grads(loss):
        actor.zero_grad()
        loss.backward()
        return [p.grad.clone() for p in actor.parameters()]

    new, old, a, steps_run = alg._segment_log_probs(seg, idx)
    got = grads((new * a).mean())
    params, _ = actor(seg["obs"][idx], (seg["h0"][:, idx], seg["c0"][:, idx]))
    padded = actor.log_prob(params, seg["act"][idx])
    m = seg["mask"][idx] > 0
    short = lengths[idx] <= 8
    order = [short, ~short]     # the groups' order: the short segments first
    want_new = torch.cat([padded[g][m[g]] for g in order])
    assert torch.equal(old, torch.cat([seg["logp"][idx][g][m[g]] for g in order]))
    assert torch.equal(a, torch.cat([seg["adv"][idx][g][m[g]] for g in order]))
    assert torch.allclose(new, want_new, atol=1e-5, rtol=1e-5)
    want = grads((want_new * a).mean())
    for g, w in zip(got, want):
        assert torch.allclose(g, w, atol=1e-6, rtol=1e-4)
    assert int(m.sum()) <= steps_run < len(idx) * 16


def test_bad_inputs_fail_clearly(tmp_path):
    bad = ActorCritic(GMMRNNConfig(obs_dim=10))
    with pytest.raises(RefineError, match="obs_dim=10"):
        PPOTrainer(bad, _small_cfg(), tmp_path)
    with pytest.raises(RefineError, match="demo buffer"):
        PPOTrainer(_model(), _small_cfg(bc_coef=0.1), tmp_path)
    trainer = PPOTrainer(_model(), _small_cfg(), tmp_path, progress=False)
    trainer.collect()
    trainer.buf.rewards[3, 1] = float("nan")
    with pytest.raises(RefineError, match="non-finite advantages"):
        trainer.update()


def test_ablation_runs_each_variant_per_seed_and_reads_finished_runs_back(tmp_path, small_demos):
    import json

    from prism.policies.gmm_rnn import GMMRNNPolicy, load_checkpoint, save_checkpoint
    from prism.rl.refine import ablate
    torch.manual_seed(0)
    il = GMMRNNPolicy(GMMRNNConfig(obs_dim=OBS_DIM, rnn_hidden=32, mlp_hidden=(32,), num_modes=2))
    save_checkpoint(tmp_path / "il.pt", il, {"task": "PickToss"})
    cfg = _small_cfg(total_steps=8 * 16 * 2, bc_coef=0.1, eval_every=1, eval_episodes=8, epochs=1)
    out = tmp_path / "ablate"
    res = ablate(tmp_path / "il.pt", small_demos, out, cfg, seeds=2, eval_episodes=8, progress=False)
    assert set(res) == {"prism", "no_bc", "scratch", "reach"}
    for name in ("prism", "no_bc", "scratch"):
        assert res[name]["seeds"] == [0, 1] and res[name]["env_steps"] == 8 * 16 * 2
        assert len(res[name]["success_per_seed"]) == 2 and len(res[name]["steps_to_reach_per_seed"]) == 2
    rows = list(__import__("csv").DictReader(open(out / "ablation.csv")))
    assert len(rows) == 3 * 2 * 2 and {r["eval_success"] != "" for r in rows} == {True}
    assert (out / "ablation.png").stat().st_size > 0
    # (b) is (a) without the BC term; (c) has the imitation policy's architecture but not its weights
    cfgs = {n: json.loads((out / n / "seed0" / "config.json").read_text()) for n in ("prism", "no_bc", "scratch")}
    assert (cfgs["prism"]["ppo"]["bc_coef"], cfgs["no_bc"]["ppo"]["bc_coef"], cfgs["scratch"]["ppo"]["bc_coef"]) == (0.1, 0, 0)
    scratch, _ = load_checkpoint(out / "scratch" / "seed0" / "policy.pt")
    assert scratch.config.rnn_hidden == 32 and scratch.config.num_modes == 2
    diff = (scratch.actor.rnn.weight_hh_l0 - il.rnn.weight_hh_l0).abs().max().item()
    assert diff > 0.05, diff
    seed_runs = [json.loads((out / "prism" / f"seed{k}" / "summary.json").read_text()) for k in (0, 1)]
    assert [s["seed"] for s in seed_runs] == [0, 1]
    # a second call reads the finished runs back instead of training or evaluating them again
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("*/seed*/policy.pt")}
    assert ablate(tmp_path / "il.pt", small_demos, out, cfg, seeds=2, eval_episodes=8, progress=False) == res
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    # another budget in the same folder is refused, naming the run, and nothing is touched
    with pytest.raises(RefineError, match="holds another run"):
        ablate(tmp_path / "il.pt", small_demos, out, _small_cfg(total_steps=8 * 16 * 3, bc_coef=0.1), seeds=1,
               progress=False)
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    with pytest.raises(RefineError, match="seeds"):
        ablate(tmp_path / "il.pt", small_demos, out, cfg, seeds=0, progress=False)


def test_bench_ppo_splits_both_sides_time_into_phases():
    from prism.bench.ppo import bench_ppo
    r = bench_ppo(num_envs=8, threads=1, iterations=2, rollout_len=16, rnn_hidden=32, critic_hidden=(32, 16))
    assert r["env_steps"] == 8 * 16 * 2
    assert r["policy"].startswith("GMM-LSTM 2x32, critic 32x16 (PRISM)")
    for side in ("prism", "sb3"):
        ph = r["phases_s"][side]
        assert ph["env_stepping"] > 0 and ph["update"] > 0 and ph["policy_and_storage"] > 0, (side, ph)
        parts = ph["env_stepping"] + ph["policy_and_storage"] + ph["update"] + ph["other"]
        assert parts == pytest.approx(ph["total"], abs=0.01), (side, ph)
    # env stepping is the same work on both sides, so PRISM cannot beat SB3 by more than that
    assert r["ratio_vs_sb3_upper_bound"] == pytest.approx(r["phases_s"]["sb3"]["total"] / r["phases_s"]["prism"]["env_stepping"], rel=0.01)
    assert r["ratio_vs_sb3"] < r["ratio_vs_sb3_upper_bound"]
    # a PRISM running every FLOP at the machine's matmul peak lies between the two; a free critic helps
    assert r["ratio_vs_sb3"] < r["ratio_vs_sb3_at_matmul_peak"] <= r["ratio_vs_sb3_at_matmul_peak_actor_only"]
    assert r["ratio_vs_sb3_at_matmul_peak_actor_only"] < r["ratio_vs_sb3_upper_bound"]
    ph_p = r["phases_s"]["prism"]
    # the LSTM kernel is part of PRISM's policy and update time, so its bound lies above the ratio
    assert 0 < r["prism_lstm_kernel_s"] < ph_p["policy_and_storage"] + ph_p["update"]
    assert r["ratio_vs_sb3"] < r["ratio_vs_sb3_lstm_kernel_only"] < r["ratio_vs_sb3_upper_bound"]
    fl = r["flops"]
    assert fl["prism_achieved_gflop_s"] < fl["matmul_peak_gflop_s"]
    assert 0 < fl["prism_actor_gflop"] < fl["prism_rollout_gflop"] + fl["prism_update_gflop"]


def test_bench_ppo_policy_sizes_from_the_command_line_are_checked(capsys):
    from prism.cli import build_parser
    for flag, value in (("--rnn-hidden", "0"), ("--rnn-hidden", "64,64"), ("--critic-hidden", "64,x"),
                        ("--critic-hidden", "")):
        with pytest.raises(SystemExit) as exc:
            build_parser().parse_args(["bench", "ppo", flag, value])
        assert exc.value.code == 2
        assert f"argument {flag}: not" in capsys.readouterr().err
    a = build_parser().parse_args(["bench", "ppo", "--rnn-hidden", "64", "--critic-hidden", "64,64"])
    assert (a.rnn_hidden, a.critic_hidden) == (64, (64, 64))


def test_forward_flops_count_every_weight_matrix_once_per_step():
    from prism.bench.ppo import forward_flops_per_step
    cfg = GMMRNNConfig(obs_dim=3, act_dim=2, rnn_hidden=4, rnn_layers=1, mlp_hidden=(5,), num_modes=2,
                       critic_hidden=(6,))
    # actor: LSTM 16x3 + 16x4, MLP 5x4, head (2 logits + 2x2x2 means/scales) x 5; critic 6x3 + 1x6
    assert forward_flops_per_step(ActorCritic(cfg)) == (2 * (48 + 64 + 20 + 50), 2 * (18 + 6))
