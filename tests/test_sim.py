import math

import gymnasium as gym
import numpy as np
import pytest

import prism.sim  # noqa: F401  (registers the Gymnasium ids)
from prism.sim.vec_env import OBS_DIM, OBS_DIMS, OBS_KEYS, BatchedEnv
from prism.tasks.experts import run_expert
from prism.tasks.specs import get_task, pick_place_upright_success, pick_toss_success
from prism.tasks.state_api import CUBE_HALF, STATE_NAMES, state_api_markdown
from prism.sim import scene


def _rollout(seed, steps=15, n=4):
    env = BatchedEnv("PickToss", n, seed=seed, threads=2)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for _ in range(steps):
        obs, *_ = env.step(rng.uniform(-1, 1, (n, 7)))
        out.append(obs)
    return np.stack(out)


def test_determinism_for_a_seed():
    a, b, c = _rollout(3), _rollout(3), _rollout(4)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_state_save_restore_round_trip():
    env = BatchedEnv("PickPlaceUpright", 3, seed=1)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(5):
        env.step(rng.uniform(-1, 1, (3, 7)))
    saved = [env.get_env_state(i) for i in range(3)]
    actions = rng.uniform(-1, 1, (6, 3, 7))
    first = [env.step(a)[0] for a in actions]
    for i in range(3):
        env.set_env_state(i, saved[i])
    second = [env.step(a)[0] for a in actions]
    np.testing.assert_allclose(np.stack(first), np.stack(second), atol=1e-9)
    with pytest.raises(ValueError, match="env state must have shape"):
        env.set_env_state(0, saved[0][:-1])


def test_observation_layout_and_state_api():
    env = BatchedEnv("PickToss", 2, seed=0)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (2, OBS_DIM) and obs.dtype == np.float32
    named = env.named_obs()
    assert list(named) == list(OBS_KEYS)
    assert all(named[k].shape == (2, OBS_DIMS[k]) for k in OBS_KEYS)
    np.testing.assert_allclose(np.concatenate([named[k] for k in OBS_KEYS], 1), obs)
    assert STATE_NAMES <= set(env.state), STATE_NAMES - set(env.state)
    doc = state_api_markdown()
    assert all(f"`{n}`" in doc for n in STATE_NAMES)


def _state(n=1, **kw):
    base = {
        "cube_pos": np.array([[0.5, 0.1, CUBE_HALF]]), "cube_linvel": np.zeros((1, 3)),
        "cube_angvel": np.zeros((1, 3)), "cube_to_target": np.zeros((1, 3)),
        "cube_height": np.array([CUBE_HALF]), "finger_contacts": np.zeros(1), "gripper_cmd": -np.ones(1),
        "max_tilt": np.zeros(1), "cube_in_cupboard": np.zeros(1),
    }
    base.update({k: np.asarray(v, dtype=float) for k, v in kw.items()})
    return base


def test_success_predicates_on_constructed_states():
    inside = scene.CUPBOARD_POS + np.array([0, 0, CUBE_HALF])
    from prism.tasks.specs import cube_in_cupboard
    assert cube_in_cupboard(inside[None])[0]
    assert not cube_in_cupboard((inside + [0, 0, 0.5])[None])[0]
    assert not cube_in_cupboard(np.array([[0.5, -0.1, CUBE_HALF]]))[0]
    assert pick_toss_success(_state(cube_in_cupboard=[1.0]))["success"][0]
    moving = _state(cube_in_cupboard=[1.0], cube_linvel=[[0.3, 0, 0]])
    assert not pick_toss_success(moving)["success"][0]

    ok = pick_place_upright_success(_state())
    assert ok["success"][0] and ok["place_success"][0] and ok["upright_success"][0]
    tilted = pick_place_upright_success(_state(max_tilt=[math.radians(20)]))
    assert tilted["place_success"][0] and not tilted["upright_success"][0] and not tilted["success"][0]
    off = pick_place_upright_success(_state(cube_to_target=[[0.04, 0.0, 0.0]]))
    assert not off["place_success"][0] and off["upright_success"][0]
    still_moving = pick_place_upright_success(_state(cube_angvel=[[0, 0, 2.0]]))
    assert not still_moving["place_success"][0]
    held = pick_place_upright_success(_state(finger_contacts=[2.0], gripper_cmd=[1.0]))
    assert not held["place_success"][0]
    pushed_by_one_finger = pick_place_upright_success(_state(finger_contacts=[1.0], gripper_cmd=[-1.0]))
    assert not pushed_by_one_finger["place_success"][0]
    # let go and closed again beside the cube without touching it: the cube is placed
    closed_beside = pick_place_upright_success(_state(finger_contacts=[0.0], gripper_cmd=[1.0]))
    assert closed_beside["success"][0]


@pytest.mark.parametrize("task", ["PickToss", "PickPlaceUpright"])
def test_scripted_expert_solves_task(task):
    res = run_expert(task, num_envs=100, seed=123)
    assert res["success"].mean() >= 0.95, res["success"].mean()


def test_gymnasium_env_passes_check_env():
    from gymnasium.utils.env_checker import check_env
    for env_id in ("prism/PickToss-v0", "prism/PickPlaceUpright-v0"):
        env = gym.make(env_id)
        check_env(env.unwrapped, skip_render_check=True)
        env.close()


def test_vector_autoreset_same_step_semantics():
    env = BatchedEnv("PickToss", 3, seed=0)
    env.reset(seed=0)
    zero = np.zeros((3, 7))
    for t in range(env.horizon - 1):
        obs, r, term, trunc, info = env.step(zero)
        assert not (term | trunc).any()
    obs, r, term, trunc, info = env.step(zero)
    assert trunc.all() and not term.any()
    assert set(info["final_rows"]) == {0, 1, 2}
    # the returned obs belong to new episodes: step counter reset, final obs differ
    assert np.all(env.state["step"] == 0)
    assert not np.allclose(info["final_obs"], obs)
    assert info["episode"]["length"].tolist() == [env.horizon] * 3
    assert info["episode"]["failure_modes"]["timeout"].all()


def test_per_term_reward_logging_and_runtime_terms():
    env = BatchedEnv("PickToss", 2, seed=0, reward_terms={"task_success": 1.0, "action_rate": -0.5})
    env.reward_manager.add_term("height", lambda s: s["cube_height"], 2.0)
    env.reset(seed=0)
    a = np.zeros((2, 7))
    total = np.zeros(2)
    for t in range(env.horizon):
        a[:, 0] = 1.0 if t % 2 else -1.0
        _, r, _, _, info = env.step(a)
        total += r
        terms = info["reward_terms"]
        np.testing.assert_allclose(sum(terms.values()), r, rtol=1e-5, atol=1e-6)
    ep = info["episode"]["reward_terms"]
    assert set(ep) == {"task_success", "action_rate", "height"}
    assert np.all(ep["action_rate"] < 0) and np.all(ep["height"] > 0)
    np.testing.assert_allclose(sum(ep.values()), total, rtol=1e-4)
    with pytest.raises(ValueError, match="already exists"):
        env.reward_manager.add_term("height", lambda s: s["cube_height"])


def test_bad_actions_and_unknown_task():
    env = BatchedEnv("PickToss", 2, seed=0)
    env.reset(seed=0)
    before = env._phys.copy()
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((3, 7)))
    with pytest.raises(TypeError, match="dtype"):
        env.step(np.array([["a"] * 7] * 2))
    bad = np.zeros((2, 7))
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match="NaN or inf for envs \\[1\\]"):
        env.step(bad)
    np.testing.assert_array_equal(env._phys, before)  # nothing stepped
    _, _, _, _, info = env.step(np.full((2, 7), 3.0))
    assert info["clipped_actions"] == 2
    with pytest.raises(ValueError, match="unknown task 'Nope'"):
        get_task("Nope")


def test_diverged_world_is_reset_and_flagged():
    env = BatchedEnv("PickToss", 2, seed=0)
    env.reset(seed=0)
    qv = env.qvel_off
    env._phys[1, qv:qv + 3] = np.nan
    obs, _, term, _, info = env.step(np.zeros((2, 7)))
    assert info["diverged"].tolist() == [False, True]
    assert term[1] and np.all(np.isfinite(obs))


def test_grasped_cube_does_not_slip_and_toss_flies():
    from prism.tasks.experts import LIFT, TRANSPORT, ScriptedExpert
    env = BatchedEnv("PickPlaceUpright", 8, seed=5, autoreset=False)
    env.reset(seed=5)
    ex = ScriptedExpert("PickPlaceUpright", 8)
    ex.reset()
    offsets = []
    for _ in range(40):
        a = ex.act(env.state)
        env.step(a)
        carrying = (ex.phase == TRANSPORT) & (env.state["grasped"] > 0.5)
        if carrying.any():
            offsets.append((env.state["cube_pos"] - env.state["eef_pos"])[carrying])
    offsets = np.concatenate(offsets)
    assert len(offsets) > 20
    assert np.ptp(offsets, axis=0).max() < 0.01  # the cube moves with the hand (< 1 cm relative motion)
    res = run_expert("PickToss", num_envs=20, seed=9)
    assert res["ever_tossed"].mean() > 0.9  # the generic expert really tosses (cube in free flight)
    assert "fail_tossed" not in res          # and tossing is not a failure of PickToss


def test_personalization_task_starts_in_the_generic_tasks_observation_distribution():
    """Both landmarks are observed in every task and the pad is drawn the same way, so a policy trained
    on PickToss sees exactly the same first observations on PickPlaceUpright (same seed)."""
    toss = BatchedEnv("PickToss", 16, seed=3, autoreset=False)
    place = BatchedEnv("PickPlaceUpright", 16, seed=3, autoreset=False)
    o_toss, _ = toss.reset(seed=3)
    o_place, _ = place.reset(seed=3)
    np.testing.assert_array_equal(o_toss, o_place)
    parts = place.named_obs()
    st = place.state
    np.testing.assert_allclose(parts["target_rel"], st["target_pos"] - st["eef_pos"], atol=1e-6)
    np.testing.assert_allclose(parts["cube_to_target"], st["target_pos"] - st["cube_pos"], atol=1e-6)
    # the goal differs: PickToss's is the cupboard, PickPlaceUpright's the pad
    assert not np.allclose(toss.state["goal_pos"], place.state["goal_pos"])


def test_hand_pressed_down_stays_above_the_table_and_can_still_open():
    # the TCP target stops where the fingertip pads reach the tabletop: pressed into it, the pads
    # stuck by friction and the gripper could not open (it let go of nothing on the table)
    from prism.sim.vec_env import TABLE_Z
    env = BatchedEnv("PickPlaceUpright", 4, seed=2, autoreset=False)
    env.reset(seed=2)
    a = np.zeros((4, 7))
    a[:, 2], a[:, 6] = -1.0, 1.0            # push straight down with the fingers closed
    for _ in range(25):
        env.step(a)
    pad_bottom = env.state["eef_pos"][:, 2] - scene.FINGER_PAD_HALF_HEIGHT
    assert (pad_bottom >= TABLE_Z - 0.0005).all()
    a[:, 6] = -1.0                          # keep pushing, and open
    for _ in range(10):
        env.step(a)
    assert (env.state["finger_qpos"] > 0.9 * scene.FINGER_OPEN).all()


def test_quat_axis_z_is_the_rotation_matrix_third_column():
    from prism.sim.math3d import quat_axis_z, quat_to_mat
    q = np.random.default_rng(3).normal(size=(64, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    np.testing.assert_allclose(quat_axis_z(q), quat_to_mat(q)[:, :, 2], atol=1e-12)
    np.testing.assert_allclose(quat_axis_z(np.array([1.0, 0, 0, 0])), [0, 0, 1])


def test_face_yaw_observation_is_the_turn_that_lines_the_fingers_up():
    from prism.sim.math3d import quat_mul, quat_yaw, wrap_symmetric, yaw_quat
    from prism.sim.vec_env import obs_parts
    rng = np.random.default_rng(5)
    cube_yaw, hand_yaw = rng.uniform(-math.pi, math.pi, 200), rng.uniform(-math.pi, math.pi, 200)
    np.testing.assert_allclose(quat_yaw(yaw_quat(cube_yaw)), cube_yaw, atol=1e-12)
    down = np.array([0.0, 1.0, 0.0, 0.0])                       # hand pointing down, then turned
    hand = quat_mul(yaw_quat(hand_yaw), np.broadcast_to(down, (200, 4)))
    st = {"cube_quat": yaw_quat(cube_yaw), "eef_quat": hand}
    st.update({k: np.zeros((200, 3)) for k in ("eef_to_cube", "target_pos", "eef_pos", "cube_to_target")})
    st.update(joint_pos=np.zeros((200, 7)), joint_vel=np.zeros((200, 7)), finger_qpos=np.zeros((200, 2)),
              action=np.zeros((200, 7)))
    f = obs_parts(st)["object_face_yaw"][:, 0]
    assert np.all(f >= -math.pi / 4) and np.all(f < math.pi / 4)
    # turning the hand by it leaves it square to a pair of faces: 0 up to the cube's 90-degree symmetry
    turned = quat_yaw(quat_mul(yaw_quat(f), hand))
    np.testing.assert_allclose(wrap_symmetric(cube_yaw - turned, 4), 0.0, atol=1e-9)
    # and it is the smallest such turn: every other multiple of 90 degrees is a larger one
    assert np.all(np.abs(f) <= np.abs(wrap_symmetric(f + math.pi / 2, 1)) + 1e-12)


def test_the_expert_closes_on_faces_not_across_a_diagonal():
    """The scripted expert turns the hand to the cube's nearest face pair before it touches the cube:
    the face-yaw observation goes to about zero by the first finger contact."""
    i = sum(OBS_DIMS[k] for k in OBS_KEYS[:OBS_KEYS.index("object_face_yaw")])
    from prism.tasks.experts import ScriptedExpert
    n = 48
    env = BatchedEnv("PickPlaceUpright", n, seed=11, threads=1, autoreset=False)
    obs, _ = env.reset(seed=11)
    expert = ScriptedExpert("PickPlaceUpright", n)
    expert.reset()
    start, at_contact = np.abs(obs[:, i]), np.full(n, np.nan)
    for _ in range(env.horizon):
        obs, *_ = env.step(expert.act(env.state))
        new = (env.state["finger_contacts"] > 0.5) & np.isnan(at_contact)
        at_contact[new] = np.abs(obs[new, i])
    assert np.median(start) > math.radians(10)                # cubes start at any yaw
    assert np.isfinite(at_contact).mean() > 0.9
    assert np.nanpercentile(at_contact, 95) < math.radians(2), np.degrees(np.nanpercentile(at_contact, 95))


def _with_components(s):
    return s["cube_height"], {"height": s["cube_height"], "contacts": s["finger_contacts"]}


@pytest.mark.parametrize("frozen_from", [0, 4])
def test_worlds_left_out_of_a_step_stay_as_they_were_and_the_others_step_as_in_a_full_step(frozen_from):
    n = 5
    envs = []
    for _ in range(2):
        env = BatchedEnv("PickToss", n, seed=2, threads=2, autoreset=False)
        env.reward_manager.add_term("pers", _with_components, 1.0, has_components=True)
        obs, _ = env.reset(seed=2)
        envs.append(env)
    full, part = envs
    active = np.array([True, False, True, False, True])
    rng = np.random.default_rng(5)
    for t in range(30):
        a = rng.uniform(-1, 1, (n, 7))
        ref = full.step(a)
        mask = active if t >= frozen_from else np.ones(n, bool)
        if t == frozen_from:
            held_obs = obs.copy()
            held_states = [part.get_env_state(i) for i in (1, 3)]
            held_sums = {k: v.copy() for k, v in part.reward_manager._episode_sums.items()}
        obs, rew, term, trunc, info = part.step(a, active=mask)
        rows = np.flatnonzero(mask)
        for got, want in zip((obs, rew, term, trunc), ref[:4]):
            np.testing.assert_array_equal(got[rows], want[rows])
        for k, v in info["reward_terms"].items():
            np.testing.assert_array_equal(v[rows], ref[4]["reward_terms"][k][rows])
        if t >= frozen_from:
            np.testing.assert_array_equal(obs[~mask], held_obs[~mask])
            assert not rew[~mask].any() and not (term | trunc)[~mask].any()
            assert not info["done"][~mask].any()
    for i, held in zip((1, 3), held_states):
        np.testing.assert_array_equal(part.get_env_state(i), held)
    sums, ref_sums = part.reward_manager.pop_episode_sums(np.arange(n)), full.reward_manager.pop_episode_sums(np.arange(n))
    assert {"pers", "pers/height", "pers/contacts"} <= set(sums)
    for k in sums:
        np.testing.assert_array_equal(sums[k][active], ref_sums[k][active])
        np.testing.assert_array_equal(sums[k][~active], held_sums.get(k, np.zeros(n))[~active])
    before = part._phys.copy()
    obs, rew, term, trunc, info = part.step(np.zeros((n, 7)), active=np.zeros(n, bool))
    np.testing.assert_array_equal(part._phys, before)
    np.testing.assert_array_equal(obs, part._obs_from_state(part.state))
    assert not (rew.any() or term.any() or trunc.any() or info["done"].any())
    for bad in (np.ones(n, int), np.ones(n + 1, bool)):
        with pytest.raises(ValueError, match="active must be a bool array of shape \\(5,\\)"):
            part.step(np.zeros((n, 7)), active=bad)
    np.testing.assert_array_equal(part._phys, before)   # nothing stepped


def test_expert_episodes_are_the_same_when_finished_worlds_are_not_stepped(monkeypatch):
    frozen = run_expert("PickToss", num_envs=6, seed=1, threads=2)
    assert frozen["length"].min() < frozen["length"].max()   # worlds finished at different steps
    step = BatchedEnv.step
    monkeypatch.setattr(BatchedEnv, "step", lambda self, a, active=None: step(self, a))   # every world, every step
    stepped = run_expert("PickToss", num_envs=6, seed=1, threads=2)
    assert sorted(frozen) == sorted(stepped)
    for k in frozen:
        np.testing.assert_array_equal(frozen[k], stepped[k])


def test_a_training_episode_stops_once_the_cube_lies_still_off_the_goal():
    # worlds 0 and 1 as if the cube had been picked up and let go: it lies still off the pad with
    # the hand far from it. With stop_settled_misses their episodes are truncated (bootstrapped, not
    # ended) after SETTLED_MISS_STEPS; a cube never picked up, or an env without it, runs on
    from prism.intent import compile_instruction, task_from_intent
    from prism.sim.vec_env import SETTLED_MISS_STEPS
    task = task_from_intent(compile_instruction("Place the cube on the marked spot"))
    for flag in (True, False):
        env = BatchedEnv(task, 4, seed=0, threads=1, stop_settled_misses=flag)
        env.reset()
        env._trk.ever_grasped[:2] = True
        act = np.zeros((4, 7), np.float32)
        act[:, 6] = -1.0
        ends = []
        for _ in range(SETTLED_MISS_STEPS + 3):
            _, _, term, trunc, _ = env.step(act)
            assert not term.any()
            ends.append(trunc.copy())
        ends = np.array(ends)
        if flag:
            assert ends[SETTLED_MISS_STEPS - 1, :2].all() and not ends[:SETTLED_MISS_STEPS - 1].any()
            assert not ends[:, 2:].any()
        else:
            assert not ends.any()
