"""Tests for prism.policies: GMM-RNN policy, actor-critic, checkpoints, export."""
from __future__ import annotations

import json
import math

import pytest
import torch

from prism.policies import (ActorCritic, CheckpointError, GMMParams, GMMRNNConfig, GMMRNNPolicy,
                            check_export_parity, export_policy, load_checkpoint, load_exported,
                            save_checkpoint)


def make_policy(seed=0, **kw) -> GMMRNNPolicy:
    torch.manual_seed(seed)
    cfg = dict(obs_dim=6, act_dim=3, rnn_hidden=16, rnn_layers=2, mlp_hidden=(16,), num_modes=4)
    cfg.update(kw)
    p = GMMRNNPolicy(GMMRNNConfig(**cfg))
    g = torch.Generator().manual_seed(seed + 100)
    p.set_normalization(torch.randn(cfg["obs_dim"], generator=g),
                        torch.rand(cfg["obs_dim"], generator=g) + 0.5)
    return p


# ---------------------------------------------------------------------------------------------
# distribution
# ---------------------------------------------------------------------------------------------
def test_log_prob_known_values():
    # single standard-normal mode in 2-D at the mean: log N(0; 0, I) = -log(2 pi)
    p1 = GMMParams(torch.zeros(1, 1), torch.zeros(1, 1, 2), torch.ones(1, 1, 2))
    lp = GMMRNNPolicy.log_prob(p1, torch.zeros(1, 2))
    assert lp.shape == (1,)
    assert lp.item() == pytest.approx(-math.log(2 * math.pi), abs=1e-6)

    # two equal-weight 1-D modes at +-1 with std 0.5, evaluated at 0, 1, 3 (closed form)
    logits = torch.zeros(3, 2)
    means = torch.tensor([[-1.0], [1.0]]).expand(3, 2, 1)
    scales = torch.full((3, 2, 1), 0.5)
    a = torch.tensor([[0.0], [1.0], [3.0]])

    def npdf(x, m, s):
        return math.exp(-0.5 * ((x - m) / s) ** 2) / (s * math.sqrt(2 * math.pi))

    expected = [math.log(0.5 * npdf(x, -1, 0.5) + 0.5 * npdf(x, 1, 0.5)) for x in (0.0, 1.0, 3.0)]
    got = GMMRNNPolicy.log_prob(GMMParams(logits, means, scales), a)
    assert torch.allclose(got, torch.tensor(expected), atol=1e-5)

    # unequal weights: logits log(0.9), log(0.1) at x = 1
    lw = torch.log(torch.tensor([[0.9, 0.1]]))
    got = GMMRNNPolicy.log_prob(GMMParams(lw, means[:1], scales[:1]), torch.tensor([[1.0]]))
    assert got.item() == pytest.approx(math.log(0.9 * npdf(1, -1, 0.5) + 0.1 * npdf(1, 1, 0.5)), abs=1e-5)


def test_log_prob_matches_torch_distributions():
    torch.manual_seed(1)
    B, T, K, A = 4, 5, 5, 7
    params = GMMParams(torch.randn(B, T, K) * 2, torch.tanh(torch.randn(B, T, K, A)),
                       torch.rand(B, T, K, A) * 0.5 + 1e-3)
    actions = torch.randn(B, T, A)
    D = torch.distributions
    ref = D.MixtureSameFamily(D.Categorical(logits=params.logits),
                              D.Independent(D.Normal(params.means, params.scales), 1)).log_prob(actions)
    got = GMMRNNPolicy.log_prob(params, actions)
    assert got.shape == (B, T)
    assert torch.allclose(got, ref, atol=1e-4, rtol=1e-5)

    # and through the policy's own head
    pol = make_policy()
    params, _ = pol(torch.randn(2, 3, 6))
    acts = torch.rand(2, 3, 3) * 2 - 1
    assert torch.allclose(pol.log_prob(params, acts), pol.distribution(params).log_prob(acts), atol=1e-4)


def test_forward_shapes_ranges_and_std_bounds():
    pol = make_policy(min_std=0.01)
    params, (h, c) = pol(torch.randn(3, 7, 6) * 5)
    assert params.logits.shape == (3, 7, 4)
    assert params.means.shape == (3, 7, 4, 3) and params.scales.shape == (3, 7, 4, 3)
    assert h.shape == c.shape == (2, 3, 16)
    assert params.means.abs().max() <= 1.0
    assert params.scales.min() >= 0.01 - 1e-7

    assert pol.std_bounds == (None, None)
    pol.set_std_bounds(0.1, 0.2)
    assert pol.std_bounds == pytest.approx((0.1, 0.2))
    p2, _ = pol(torch.randn(3, 7, 6) * 5)
    assert p2.scales.min() >= 0.1 - 1e-7 and p2.scales.max() <= 0.2 + 1e-7
    # bounds are buffers: they travel in the state_dict
    assert float(pol.state_dict()["std_lo"]) == pytest.approx(0.1)
    pol.set_std_bounds(None, None)
    p3, _ = pol(torch.zeros(1, 1, 6))
    p0, _ = make_policy(min_std=0.01)(torch.zeros(1, 1, 6))
    assert torch.allclose(p3.scales, p0.scales)
    with pytest.raises(ValueError):
        pol.set_std_bounds(0.3, 0.1)


def test_sampling_modes():
    torch.manual_seed(0)
    # two well separated modes, mode 1 most likely
    logits = torch.tensor([[0.0, 2.0]]).expand(4000, 2)
    means = torch.tensor([[[-0.5, 0.2], [0.5, -0.3]]]).expand(4000, 2, 2)
    scales = torch.tensor([[[0.05, 0.05], [0.1, 0.2]]]).expand(4000, 2, 2)
    params = GMMParams(logits, means, scales)
    pol = make_policy(act_dim=2, num_modes=2)

    best = pol.sample(params, mode="mean_of_best")
    assert torch.equal(best, means[:, 1])

    g = torch.Generator().manual_seed(3)
    low = pol.sample(params, mode="low_noise", generator=g)
    d = torch.stack([(low - means[:, k]).abs().max(-1).values for k in range(2)], -1).min(-1).values
    assert d.max() < 1e-3  # every low-noise action sits on one of the mode means
    frac_mode1 = ((low - means[:, 1]).abs().max(-1).values < 1e-3).float().mean().item()
    assert frac_mode1 == pytest.approx(math.exp(2) / (1 + math.exp(2)), abs=0.03)

    assert pol.config.low_noise_eval
    det = pol.sample(params, deterministic=True, generator=torch.Generator().manual_seed(3))
    assert torch.allclose(det, low)  # deterministic=True is robomimic low-noise eval by default
    pol.config.low_noise_eval = False
    assert torch.equal(pol.sample(params, deterministic=True), best)

    st = pol.sample(params, generator=torch.Generator().manual_seed(4))
    in1 = (st[:, 0] > 0)
    assert in1.float().mean().item() == pytest.approx(0.881, abs=0.03)
    assert st[in1].std(0) == pytest.approx(torch.tensor([0.1, 0.2]), abs=0.02)
    assert st[in1].mean(0) == pytest.approx(torch.tensor([0.5, -0.3]), abs=0.02)

    ent = pol.entropy_estimate(GMMParams(logits[:1, :1], means[:1, :1], scales[:1, :1]), n_samples=2000)
    exact = 0.5 * 2 * (1 + math.log(2 * math.pi)) + 2 * math.log(0.05)  # mode 0 alone
    assert ent.item() == pytest.approx(exact, abs=0.1)
    with pytest.raises(ValueError):
        pol.sample(params, mode="bogus")


def test_step_matches_sequence_forward():
    pol = make_policy()
    obs = torch.randn(2, 6, 6)
    params_seq, state_seq = pol(obs)
    state = pol.initial_state(2)
    for t in range(6):
        a, lp, state = pol.step(obs[:, t], state, mode="mean_of_best")
        best = params_seq.logits[:, t].argmax(-1)
        assert torch.allclose(a, params_seq.means[torch.arange(2), t, best], atol=1e-6)
        ref_lp = pol.log_prob(GMMParams(*(p[:, t] for p in params_seq)), a)
        assert torch.allclose(lp, ref_lp, atol=1e-5)
        assert a.shape == (2, 3) and lp.shape == (2,)
    assert torch.allclose(state[0], state_seq[0], atol=1e-6)
    assert torch.allclose(state[1], state_seq[1], atol=1e-6)


def test_hidden_state_reset():
    pol = make_policy()
    torch.manual_seed(5)
    state = pol.initial_state(3)
    for _ in range(4):
        _, _, state = pol.step(torch.randn(3, 6), state, mode="mean_of_best")
    h_before, c_before = state[0].clone(), state[1].clone()
    assert h_before.abs().min(-1).values.min() > 0  # all rows non-trivial

    done = torch.tensor([True, False, True])
    h, c = pol.reset_state(state, done)
    fresh = pol.initial_state(3)
    for row in (0, 2):
        assert torch.equal(h[:, row], fresh[0][:, row]) and torch.equal(c[:, row], fresh[1][:, row])
    assert torch.equal(h[:, 1], h_before[:, 1]) and torch.equal(c[:, 1], c_before[:, 1])
    assert torch.equal(state[0], h_before)  # input not modified in place

    # the next step of a reset row equals a fresh episode's first step
    obs = torch.randn(3, 6)
    a_reset, _, _ = pol.step(obs, (h, c), mode="mean_of_best")
    a_fresh, _, _ = pol.step(obs[[0]], None, mode="mean_of_best")
    a_cont, _, _ = pol.step(obs[[1]], (h_before[:, [1]], c_before[:, [1]]), mode="mean_of_best")
    assert torch.allclose(a_reset[0], a_fresh[0], atol=1e-6)
    assert torch.allclose(a_reset[1], a_cont[0], atol=1e-6)
    with pytest.raises(ValueError):
        pol.reset_state(state, torch.tensor([True, False]))


def test_gmm_fits_bimodal_actions():
    """A constant observation with actions at +-0.6: the GMM must put mass on both modes."""
    torch.manual_seed(0)
    pol = GMMRNNPolicy(GMMRNNConfig(obs_dim=2, act_dim=1, rnn_hidden=16, rnn_layers=1,
                                    mlp_hidden=(16,), num_modes=3))
    opt = torch.optim.Adam(pol.parameters(), lr=1e-2)
    obs = torch.ones(64, 3, 2)
    acts = torch.where(torch.arange(64) % 2 == 0, 0.6, -0.6).view(64, 1, 1).expand(64, 3, 1)
    acts = acts + 0.02 * torch.randn(64, 3, 1)
    for _ in range(250):
        params, _ = pol(obs)
        loss = -pol.log_prob(params, acts).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert loss.item() < -1.0  # a unimodal Gaussian can do no better than about +0.9 here
    with torch.no_grad():
        params, _ = pol(obs[:1])
        s = pol.sample(GMMParams(*(p[0, 0].expand(2000, *p.shape[2:]) for p in params)),
                       generator=torch.Generator().manual_seed(0))
    near_pos = ((s - 0.6).abs() < 0.1).float().mean().item()
    near_neg = ((s + 0.6).abs() < 0.1).float().mean().item()
    assert 0.35 < near_pos < 0.65 and 0.35 < near_neg < 0.65


# ---------------------------------------------------------------------------------------------
# actor-critic
# ---------------------------------------------------------------------------------------------
def test_actor_critic_from_policy():
    pol = make_policy()
    ac = ActorCritic.from_policy(pol)
    for k, v in pol.state_dict().items():
        assert torch.equal(ac.actor.state_dict()[k], v)
    obs = torch.randn(5, 4, 6)
    assert ac.value(obs).shape == (5, 4)
    assert ac.value(obs[0, 0]).shape == ()
    params, values, _ = ac(obs)
    ref, _ = pol(obs)
    assert torch.allclose(params.means, ref.means) and values.shape == (5, 4)
    # critic input is normalised with the actor's buffers
    v0 = ac.value(obs)
    ac.actor.set_normalization(torch.zeros(6), torch.ones(6))
    assert not torch.allclose(ac.value(obs), v0)
    assert not torch.equal(pol.obs_mean, ac.actor.obs_mean)  # the original policy was copied, not shared
    assert ActorCritic.from_policy(pol, critic_hidden=(8,)).critic[0][0].out_features == 8


def test_amplify_inputs_keeps_the_function_and_speeds_up_learning_on_those_inputs():
    ac = ActorCritic.from_policy(make_policy(seed=5))
    obs = torch.randn(4, 6, 6) * 2.0
    ref_params, ref_values, _ = ac(obs)
    ac.amplify_inputs([1, 3], 8.0)
    params, values, _ = ac(obs)
    assert torch.allclose(params.means, ref_params.means, atol=1e-5)
    assert torch.allclose(params.logits, ref_params.logits, atol=1e-5)
    assert torch.allclose(values, ref_values, atol=1e-5)
    # the amplified inputs reach the network 8x larger, the others unchanged
    z = ac.actor.normalize(obs)
    ac2 = ActorCritic.from_policy(make_policy(seed=5))
    z0 = ac2.actor.normalize(obs)
    assert torch.allclose(z[..., [1, 3]], 8.0 * z0[..., [1, 3]], atol=1e-4)
    assert torch.equal(z[..., [0, 2, 4, 5]], z0[..., [0, 2, 4, 5]])
    # so one Adam step on the first layer moves the output further than without the gain
    def moved(model):
        opt = torch.optim.Adam(model.actor.parameters(), lr=1e-3)
        before = model.actor(obs)[0].means.detach()
        model.actor(obs)[0].means.sum().backward()
        for n, p in model.actor.named_parameters():
            if n != "rnn.weight_ih_l0":
                p.grad = None
        opt.step()
        return (model.actor(obs)[0].means.detach() - before).abs().mean().item()
    assert moved(ac) > 2.0 * moved(ac2)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="gain"):
            ac.amplify_inputs([1], bad)


def test_soften_action_means_keeps_the_sign_and_unsaturates_the_gradient():
    ac = ActorCritic.from_policy(make_policy(seed=6, act_dim=7))
    K, A = ac.actor.config.num_modes, ac.actor.config.act_dim
    with torch.no_grad():                       # a saturated gripper, as after imitation
        ac.actor.head.weight[[K + k * A + 6 for k in range(K)]] *= 4.0
        ac.actor.head.bias[[K + k * A + 6 for k in range(K)]] += 8.0
    obs = torch.randn(3, 5, 6)
    ref = ac.actor(obs)[0]
    ref_values = ac(obs)[1]
    ref_grad = torch.autograd.grad(ac.actor(obs)[0].means[..., 6].sum(), ac.actor.head.bias)[0]
    ac.soften_action_means([6], 0.25)
    out = ac.actor(obs)[0]
    # the gripper mean keeps its sign (the env thresholds it at 0); the other dims are unchanged
    assert torch.equal(torch.sign(out.means[..., 6]), torch.sign(ref.means[..., 6]))
    assert torch.allclose(out.means[..., :6], ref.means[..., :6])
    assert torch.allclose(out.logits, ref.logits) and torch.allclose(out.scales, ref.scales)
    assert torch.allclose(ac(obs)[1], ref_values)
    # and it leaves tanh's flat tail: the gradient reaching the gripper bias grows by orders of magnitude
    grad = torch.autograd.grad(ac.actor(obs)[0].means[..., 6].sum(), ac.actor.head.bias)[0]
    rows = [K + k * A + 6 for k in range(K)]
    assert grad[rows].abs().sum() > 100 * ref_grad[rows].abs().sum()
    with pytest.raises(ValueError, match="gain"):
        ac.soften_action_means([6], 0.0)


# ---------------------------------------------------------------------------------------------
# checkpoints
# ---------------------------------------------------------------------------------------------
def test_checkpoint_round_trip(tmp_path):
    pol = make_policy(seed=3)
    pol.set_std_bounds(0.05, 0.3)
    path = tmp_path / "sub" / "p.pt"
    save_checkpoint(path, pol, {"task": "lift", "obs_keys": ["a", "b"], "epoch": 7})
    assert [p.name for p in path.parent.iterdir()] == ["p.pt"]  # no temp files left behind
    loaded, meta = load_checkpoint(path, expected_task="lift", expected_obs_dim=6)
    assert isinstance(loaded, GMMRNNPolicy) and not loaded.training
    assert meta["task"] == "lift" and meta["epoch"] == 7 and meta["obs_keys"] == ["a", "b"]
    assert meta["format"] == "prism-policy" and meta["format_version"] == 1
    assert GMMRNNConfig.from_dict(meta["config"]) == pol.config
    obs = torch.randn(2, 5, 6) * 3
    p_ref, s_ref = pol(obs)
    p_new, s_new = loaded(obs)
    for a, b in zip(p_ref + s_ref, p_new + s_new):
        assert torch.equal(a, b)
    assert loaded.std_bounds == pytest.approx((0.05, 0.3))

    ac = ActorCritic.from_policy(pol)
    save_checkpoint(tmp_path / "ac.pt", ac, {"task": "lift"})
    ac2, meta2 = load_checkpoint(tmp_path / "ac.pt")
    assert isinstance(ac2, ActorCritic) and meta2["kind"] == "actor_critic"
    assert torch.equal(ac2.value(obs), ac.value(obs))
    actor, _ = load_checkpoint(tmp_path / "ac.pt", actor_only=True)
    assert isinstance(actor, GMMRNNPolicy)
    with pytest.raises(ValueError):
        save_checkpoint(tmp_path / "x.pt", pol, {"state_dict": {}})


def test_checkpoint_errors(tmp_path):
    pol = make_policy()
    good = tmp_path / "good.pt"
    save_checkpoint(good, pol, {"task": "lift"})

    def err(path, **kw):
        with pytest.raises(CheckpointError) as ei:
            load_checkpoint(path, **kw)
        msg = str(ei.value)
        assert str(path) in msg
        return msg

    assert "not found" in err(tmp_path / "missing.pt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"this is not a torch file at all" * 10)
    assert "not a readable torch checkpoint" in err(junk)
    trunc = tmp_path / "trunc.pt"
    trunc.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    assert "not a readable torch checkpoint" in err(trunc)
    other = tmp_path / "other.pt"
    torch.save({"format": "something-else", "state_dict": {}}, other)
    assert "wrong format" in err(other)
    plain = tmp_path / "plain.pt"
    torch.save(pol.state_dict(), plain)
    assert "wrong format" in err(plain)
    ver = tmp_path / "ver.pt"
    payload = torch.load(good, weights_only=True)
    payload["format_version"] = 99
    torch.save(payload, ver)
    assert "format_version" in err(ver)
    assert "task mismatch" in err(good, expected_task="stack")
    assert "obs_dim mismatch" in err(good, expected_obs_dim=9)
    bad_sd = tmp_path / "bad_sd.pt"
    payload = torch.load(good, weights_only=True)
    payload["config"]["rnn_hidden"] = 32
    torch.save(payload, bad_sd)
    assert "state_dict" in err(bad_sd)
    load_checkpoint(good, expected_task="lift", expected_obs_dim=6)  # still fine


# ---------------------------------------------------------------------------------------------
# export
# ---------------------------------------------------------------------------------------------
def test_export_parity(tmp_path):
    pol = make_policy(seed=7)
    paths = export_policy(pol, tmp_path / "export", meta={"task": "lift"})
    assert paths["torchscript"].exists()
    info = json.loads(paths["interface"].read_text())
    assert info["obs_dim"] == 6 and info["act_dim"] == 3 and info["meta"]["task"] == "lift"
    assert info["inputs"]["h"] == [2, "B", 16]
    assert check_export_parity(pol, paths["torchscript"], n_steps=50) < 1e-5

    # the module carries the normalisation and gives the mean of the best mode, any batch size
    module = load_exported(tmp_path / "export")
    obs = torch.randn(5, 6)
    h0, c0 = pol.initial_state(5)
    a, h1, c1 = module(obs, h0, c0)
    ref, _, (rh, rc) = pol.step(obs, (h0, c0), mode="mean_of_best")
    assert a.shape == (5, 3) and torch.allclose(a, ref, atol=1e-6)
    assert torch.allclose(h1, rh, atol=1e-6) and torch.allclose(c1, rc, atol=1e-6)
    # a different policy does not match the exported one
    assert check_export_parity(make_policy(seed=8), paths["torchscript"], n_steps=5) > 1e-3
