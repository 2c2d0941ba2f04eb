"""The offline reward author: instruction parsing, code generation, reward shaping and revisions."""
from __future__ import annotations

import ast
import math

import numpy as np
import pytest

from prism.personalize import offline_author as oa
from prism.personalize.offline_author import (DEFAULT_INSTRUCTION, InstructionError, OfflineAuthor,
                                              apply_feedback, parse_instruction, parse_reflection,
                                              revise_from_reflection, spec_from_code, spec_to_code)
from prism.personalize.types import AuthorRequest
from prism.tasks.state_api import CUBE_HALF, STATE_FIELDS, STATE_NAMES

try:
    from prism.personalize.sandbox import compile_reward, validate_source
except ImportError:  # pragma: no cover - the sandbox is written by another engineer
    compile_reward = validate_source = None

STAGES = {"reach", "grasp", "carry", "place"}
EVERYTHING = ("Place the cube on the marked spot within 2 cm instead of tossing it and keep it upright, "
              "within 10 degrees. Move slowly and smoothly, keep it below 30 cm, lift it at least 5 cm, "
              "stay away from the cupboard, avoid the left side, keep the gripper pointing down, "
              "finish within 5 seconds, and put it down gently.")
# the numpy functions the brief promises generated code restricts itself to
NP_USED_ALLOWED = {"clip", "exp", "linalg", "norm", "where", "abs", "sqrt", "arccos", "minimum", "maximum",
                   "sum", "tanh", "pi", "square", "cos"}


def prims(text: str) -> set[str]:
    return {t.name for t in parse_instruction(text).terms}


# ----------------------------------------------------------------------------------------------
# parsing
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("text", [
    "Place the cube on the marked spot",
    "put the block down on the marker",
    "set the cube onto the target spot",
    "Put it on the X",
    "bring the cube to the pad and release it",
])
def test_placement_paraphrases_map_to_place_and_its_stages(text):
    assert prims(text) == STAGES


@pytest.mark.parametrize("text", [
    "keep it upright", "don't let it tip over", "keep it vertical", "without tilting",
    "never let the cube fall over", "make sure it doesn't topple", "keep the cube level",
])
def test_upright_paraphrases(text):
    assert prims(text) == {"upright"}


@pytest.mark.parametrize("text, expected", [
    ("don't toss it", {"no_toss"}),
    ("instead of throwing it", {"no_toss"}),
    ("stop flinging the cube", {"no_toss"}),
    ("move slowly", {"speed_limit"}),
    ("take your time", {"speed_limit"}),
    ("don't move fast", {"speed_limit"}),
    ("move smoothly, no jerky motions", {"smooth"}),
    ("stay away from the cupboard", {"keep_out_cupboard"}),
    ("don't go near the cabinet", {"keep_out_cupboard"}),
    ("avoid the left side", {"keep_out_left"}),
    ("stay on the left side", {"keep_out_right"}),
    ("keep the gripper pointing down", {"gripper_down"}),
    ("keep the gripper vertical", {"gripper_down"}),
    ("approach the cube from above", {"reach", "gripper_down"}),
    ("avoid the right side", {"keep_out_right"}),
    ("finish quickly", {"time"}),
    ("keep it low", {"height_max"}),
    ("don't drop it", {"gentle_release", "no_toss"}),
])
def test_other_primitives(text, expected):
    assert prims(text) == expected


def test_default_instruction():
    spec = parse_instruction(DEFAULT_INSTRUCTION)
    assert {t.name for t in spec.terms} == STAGES | {"upright", "no_toss"}
    assert spec.unmapped == []
    assert spec.param("upright", "max_tilt_deg") == pytest.approx(15.0)
    assert spec.param("place", "tolerance_m") == pytest.approx(0.03)
    # canonical order: stages first
    assert [t.name for t in spec.terms][:4] == ["reach", "grasp", "carry", "place"]


@pytest.mark.parametrize("text, term, param, value", [
    ("place it within 2 cm of the mark", "place", "tolerance_m", 0.02),
    ("place it within 5 mm of the target", "place", "tolerance_m", 0.005),
    ("put it within 0.03 m of the pad", "place", "tolerance_m", 0.03),
    ("place it on the mark, 1 cm tolerance", "place", "tolerance_m", 0.01),
    ("place it on the mark within fifteen millimetres", "place", "tolerance_m", 0.015),
    ("keep it upright, within 10 degrees", "upright", "max_tilt_deg", 10.0),
    ("keep the tilt under 10°", "upright", "max_tilt_deg", 10.0),
    ("don't tilt it more than 0.2 rad", "upright", "max_tilt_deg", math.degrees(0.2)),
    ("max speed 0.1 m/s", "speed_limit", "max_speed_mps", 0.1),
    ("move slowly, under 10 cm/s", "speed_limit", "max_speed_mps", 0.1),
    ("keep the cube below 20 cm", "height_max", "max_height_m", 0.2),
    ("don't lift it higher than 12 cm", "height_max", "max_height_m", 0.12),
    ("lift it at least 10 cm", "height_min", "min_height_m", 0.1),
    ("stay at least 30 cm away from the cupboard", "keep_out_cupboard", "radius_m", 0.3),
    ("finish within 5 seconds", "time", "deadline_s", 5.0),
    ("finish within 60 steps", "time", "deadline_s", 3.0),
    ("finish within 1 minute", "time", "deadline_s", 60.0),
    ("move slowly, at most 5 cm per second", "speed_limit", "max_speed_mps", 0.05),
    ("place it within 1,5 cm of the mark", "place", "tolerance_m", 0.015),
    ("keep the gripper pointing down, within 10 degrees", "gripper_down", "max_angle_deg", 10.0),
    # imperial units and "a / an" before a unit
    ("place it within an inch of the mark", "place", "tolerance_m", 0.0254),
    ("keep the cube below 4 inches", "height_max", "max_height_m", 4 * 0.0254),
    ("move slowly, under 1 ft/s", "speed_limit", "max_speed_mps", 0.3048),
    ("move slowly, at most half a foot per second", "speed_limit", "max_speed_mps", 0.1524),
    ("finish within a minute", "time", "deadline_s", 60.0),
])
def test_numbers_are_parsed(text, term, param, value):
    spec = parse_instruction(text)
    assert spec.param(term, param) == pytest.approx(value)
    assert spec.unmapped == []


def test_complaint_distances_tighten_instead_of_setting_the_tolerance():
    base = parse_instruction(DEFAULT_INSTRUCTION)
    spec, unmapped = apply_feedback(base, "it misses the target by 5 cm")
    assert spec.param("place", "tolerance_m") < 0.03          # not loosened to 5 cm
    assert unmapped == []


def test_comparatives_scale_parameters():
    slow = parse_instruction("move slowly").param("speed_limit", "max_speed_mps")
    slower = parse_instruction("move slower").param("speed_limit", "max_speed_mps")
    much = parse_instruction("move much slower").param("speed_limit", "max_speed_mps")
    bit = parse_instruction("move a bit slower").param("speed_limit", "max_speed_mps")
    assert much < slower < bit < slow
    assert parse_instruction("place it more precisely on the mark").param("place", "tolerance_m") < 0.03
    assert parse_instruction("place it roughly on the mark").param("place", "tolerance_m") > 0.03
    assert parse_instruction("carry it a bit higher").param("height_min", "min_height_m") > 0.10
    tight = parse_instruction("keep it upright, tighter tilt").param("upright", "max_tilt_deg")
    assert tight < 15.0
    gentle = parse_instruction("put it down gently on the mark")
    gentler = parse_instruction("put it down gentler on the mark")
    assert gentler.weight("gentle_release") > gentle.weight("gentle_release")
    assert gentler.param("gentle_release", "release_speed_mps") < gentle.param("gentle_release",
                                                                               "release_speed_mps")


def test_unmapped_phrases_are_reported_not_dropped():
    spec = parse_instruction("Place it on the mark, sing a song and keep it upright")
    assert {t.name for t in spec.terms} == STAGES | {"upright"}
    assert spec.unmapped == ["sing a song"]
    spec = parse_instruction("place it upside down on the target")
    assert len(spec.unmapped) == 1 and "not supported" in spec.unmapped[0]
    # filler is not an unmapped phrase
    assert parse_instruction("Please place it on the mark, thanks!").unmapped == []
    reply = OfflineAuthor().propose(AuthorRequest("Place it on the mark and juggle", num_candidates=2, iteration=0))
    assert all(c.unmapped == ["juggle"] for c in reply.candidates)
    assert "juggle" in reply.candidates[0].rationale


@pytest.mark.parametrize("text, fragment", [
    ("", "empty"),
    ("   \n ", "empty"),
    ("sing a song", "could not map"),
    ("please, thanks", "says nothing"),
    ("toss it into the cupboard", "could not map"),
    ("keep it upright and flip it over", "contradictory"),
    ("move fast and move slowly", "contradictory"),
    ("place it on the mark, then toss it into the cupboard", "contradictory"),
    ("carry it above 20 cm and keep it below 10 cm", "contradictory"),
])
def test_bad_instructions_raise(text, fragment):
    with pytest.raises(InstructionError, match=fragment):
        parse_instruction(text)


def test_contradiction_message_names_both_phrases():
    with pytest.raises(InstructionError) as e:
        parse_instruction("Keep it upright, and flip it over")
    assert "flip it over" in str(e.value) and "Keep it upright" in str(e.value)


def test_author_raises_instruction_error():
    with pytest.raises(InstructionError):
        OfflineAuthor().propose(AuthorRequest("", num_candidates=2, iteration=0))


# ----------------------------------------------------------------------------------------------
# generated code
# ----------------------------------------------------------------------------------------------

def _shape(s: str) -> tuple[int, ...]:
    return tuple(int(p) for p in s.strip("()").split(",") if p.strip())


def random_state(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Every STATE_FIELDS entry with its documented shape, random values."""
    rng = np.random.default_rng(seed)
    st = {f.name: rng.normal(0.0, 0.3, (n,) + _shape(f.shape)) for f in STATE_FIELDS}
    st["cube_tilt"] = np.abs(st["cube_tilt"])
    st["max_tilt"] = st["cube_tilt"] + np.abs(st["max_tilt"])
    st["grasped"] = (rng.random(n) < 0.5).astype(float)
    st["finger_contacts"] = rng.integers(0, 3, n).astype(float)
    st["step"] = rng.integers(0, 120, n).astype(float)
    st["horizon"] = np.full(n, 120.0)
    return st


def run_code(code: str, state: dict) -> tuple[np.ndarray, dict]:
    if compile_reward is not None:
        return compile_reward(code)(state)
    ns = {"np": np}
    exec(code, ns)  # noqa: S102 - our own generated code
    return ns["compute_reward"](state)


def _np_attrs(code: str) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(code)):
        if isinstance(node, ast.Attribute):
            cur = node
            chain = []
            while isinstance(cur, ast.Attribute):
                chain.append(cur.attr)
                cur = cur.value
            if isinstance(cur, ast.Name) and cur.id == "np":
                out.update(chain)
    return out


@pytest.mark.parametrize("text", [DEFAULT_INSTRUCTION, EVERYTHING, "keep it upright", "stay on the right"])
def test_generated_code_is_valid_and_bounded(text):
    reply = OfflineAuthor().propose(AuthorRequest(text, num_candidates=4, iteration=0))
    assert len(reply.candidates) == 4
    for cand in reply.candidates:
        code = cand.code
        assert cand.author == "offline"
        if validate_source is not None:
            assert validate_source(code) == []
        tree = ast.parse(code)
        assert not any(isinstance(n, (ast.Import, ast.ImportFrom, ast.While)) for n in ast.walk(tree))
        names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
        assert not any(nm.startswith("_") for nm in names)
        assert _np_attrs(code) <= NP_USED_ALLOWED
        keys = {n.slice.value for n in ast.walk(tree) if isinstance(n, ast.Subscript)
                and isinstance(n.value, ast.Name) and n.value.id == "state"}
        assert keys <= STATE_NAMES
        spec = spec_from_code(code)
        for n in (1, 7, 64):
            st = random_state(n, seed=n)
            reward, comps = run_code(code, st)
            assert reward.shape == (n,) and np.all(np.isfinite(reward))
            assert set(comps) == {t.name for t in spec.terms}
            total = sum(comps.values())
            np.testing.assert_allclose(total, reward, rtol=1e-9, atol=1e-12)
            for t in spec.terms:
                c = comps[t.name]
                assert c.shape == (n,) and np.all(np.isfinite(c))
                horizon = float(np.max(st["horizon"]))
                bound = t.weight * (2 + 2 * oa.TERMINAL_PENALTY)
                if t.primitive == "place":  # the terminal bonus / off-table charge cover the remaining steps
                    bound += sum(tt.weight for tt in spec.terms) * horizon
                if t.primitive == "upright":  # withholds part of the progress once the limit was broken
                    bound += sum(tt.weight for tt in spec.terms) * (1 + horizon)
                if oa.PRIMITIVES[t.primitive].kind == "constraint":
                    assert np.all(c <= 1e-12), t.name                           # constraints cost
                elif t.primitive == "carry":    # moving the held cube away from the pad costs
                    assert np.all(c >= -t.weight - 1e-12), t.name
                elif t.primitive != "place":
                    assert np.all(c >= -1e-12), t.name                          # progress rewards
                assert np.all(np.abs(c) <= bound), t.name  # bounded


def test_plain_exec_namespace_works():
    code = spec_to_code(parse_instruction(EVERYTHING))
    ns = {"np": np, "__builtins__": {}}
    exec(code, ns)  # noqa: S102
    reward, comps = ns["compute_reward"](random_state(5))
    assert reward.shape == (5,)


def base_state() -> dict[str, np.ndarray]:
    """One env: cube resting upright and released on the target pad, gripper open 10 cm above it."""
    st = {f.name: np.zeros((1,) + _shape(f.shape)) for f in STATE_FIELDS}
    target = np.array([[0.5, 0.1, 0.0]])
    st["target_pos"] = target.copy()
    st["goal_pos"] = target.copy()
    st["cupboard_pos"] = np.array([[0.32, 0.5, 0.0]])
    st["cube_pos"] = target + [0.0, 0.0, CUBE_HALF]
    st["cube_quat"] = np.array([[1.0, 0.0, 0.0, 0.0]])
    st["cube_up"] = np.array([[0.0, 0.0, 1.0]])
    st["eef_pos"] = st["cube_pos"] + [0.0, 0.0, 0.10]
    st["eef_quat"] = np.array([[0.0, 1.0, 0.0, 0.0]])       # pointing down
    st["gripper_opening"] = np.array([0.08])
    st["gripper_cmd"] = np.array([-1.0])
    st["horizon"] = np.array([120.0])
    st["step"] = np.array([40.0])
    return _refresh(st)


def _refresh(st):
    st["cube_height"] = st["cube_pos"][:, 2].copy()
    st["eef_to_cube"] = st["cube_pos"] - st["eef_pos"]
    st["cube_to_target"] = st["target_pos"] - st["cube_pos"]
    return st


def variant(**kw):
    st = base_state()
    for k, v in kw.items():
        st[k] = np.asarray(v, dtype=float).reshape(st[k].shape)
    return _refresh(st)


def score(code, st) -> float:
    return float(run_code(code, st)[0][0])


def test_rewards_rank_sensible_states():
    code = OfflineAuthor().propose(AuthorRequest(DEFAULT_INSTRUCTION, 1, 0)).candidates[0].code
    t10, t40 = math.radians(10), math.radians(40)
    on_target = score(code, base_state())
    slightly_tilted = score(code, variant(cube_tilt=t10, max_tilt=t10))            # still a success
    far = score(code, variant(cube_pos=[0.5, -0.1, CUBE_HALF], eef_pos=[0.5, -0.1, CUBE_HALF + 0.1]))
    knocked_over = score(code, variant(cube_tilt=t40, max_tilt=t40))
    tossed = score(code, variant(cube_pos=[0.4, 0.3, 0.2], cube_linvel=[0.0, 1.0, 0.5]))
    # within the limit, a released cube's tilt costs nothing: the placement still counts
    assert on_target >= slightly_tilted > far > knocked_over
    assert far > tossed
    # carrying: holding the cube near the pad beats holding it far away; releasing on the pad beats both
    hold = dict(grasped=1.0, finger_contacts=2.0, gripper_cmd=1.0)
    near_hold = score(code, variant(cube_pos=[0.5, 0.1, 0.04], eef_pos=[0.5, 0.1, 0.04], **hold))
    far_hold = score(code, variant(cube_pos=[0.5, -0.1, 0.08], eef_pos=[0.5, -0.1, 0.08], **hold))
    assert on_target > near_hold > far_hold
    # tilting the cube in hand costs; putting it down near the pad is never worth less than holding on
    t12 = math.radians(12)
    near = dict(cube_pos=[0.5, 0.12, CUBE_HALF], eef_pos=[0.5, 0.12, CUBE_HALF])
    assert score(code, variant(cube_tilt=t12, max_tilt=t12, **near, **hold)) < score(code, variant(**near, **hold))
    let_go = dict(near, eef_pos=[0.5, 0.12, CUBE_HALF + 0.1])
    assert score(code, variant(**let_go)) >= score(code, variant(**near, **hold))
    # letting go on the pad pays at each step of the skill: commanding the gripper open while it
    # still holds the cube, then lifting the open hand, then the cube lying free and at rest
    on_pad = dict(cube_pos=[0.51, 0.1, CUBE_HALF], eef_pos=[0.51, 0.1, CUBE_HALF], step=40.0)
    closed = score(code, variant(**on_pad, **hold, action=[0, 0, 0, 0, 0, 0, 1.0]))
    opening = score(code, variant(**on_pad, **hold, action=[0, 0, 0, 0, 0, 0, 0.05]))
    opened = dict(finger_contacts=1.0, gripper_cmd=-1.0, action=[0, 0, 0, 0, 0, 0, -1.0])
    open_low = score(code, variant(**on_pad, **opened))
    open_lifted = score(code, variant(**dict(on_pad, eef_pos=[0.51, 0.1, CUBE_HALF + 0.03]), **opened))
    assert closed < opening < open_lifted and open_low < open_lifted
    # holding the cube just off the pad centre is never worth more than leaving it there
    free_on_pad = score(code, variant(**dict(on_pad, eef_pos=[0.51, 0.1, CUBE_HALF + 0.03]),
                                      finger_contacts=0.0, gripper_cmd=-1.0, cube_linvel=[0.2, 0, 0]))
    assert free_on_pad > closed
    # reaching: gripper near the cube beats gripper far away (cube not picked yet)
    start = dict(cube_pos=[0.5, -0.1, CUBE_HALF])
    assert score(code, variant(eef_pos=[0.5, -0.1, 0.05], **start)) > \
        score(code, variant(eef_pos=[0.3, 0.2, 0.3], **start))
    # a tipped-over cube that ends the episode on the pad costs a terminal penalty (worse than far)
    assert knocked_over < far - 1.0


def test_tolerance_and_tilt_parameters_change_the_reward():
    strict = spec_to_code(parse_instruction("place it within 1 cm of the mark, keep it upright within 8 degrees"))
    loose = spec_to_code(parse_instruction("place it on the mark and keep it upright"))
    off2 = variant(cube_pos=[0.5, 0.12, CUBE_HALF])                                     # 2 cm off
    assert score(strict, off2) < score(strict, variant(cube_pos=[0.5, 0.105, CUBE_HALF]))
    assert score(strict, off2) < score(loose, off2)
    t12 = math.radians(12)
    assert score(strict, variant(cube_tilt=t12, max_tilt=t12)) < score(loose, variant(cube_tilt=t12, max_tilt=t12))


def test_constraint_primitives_penalize_their_violation():
    cases = [
        ("move slowly", dict(eef_linvel=[0.8, 0.0, 0.0])),
        ("move smoothly", dict(action=[1, 1, 1, 0, 0, 0, 0], prev_action=[-1, -1, -1, 0, 0, 0, 0])),
        ("keep the cube below 10 cm", dict(cube_pos=[0.5, 0.1, 0.2], grasped=1.0, finger_contacts=2.0)),
        ("stay away from the cupboard", dict(eef_pos=[0.33, 0.48, 0.1])),
        ("avoid the left side", dict(eef_pos=[0.5, 0.4, 0.1])),
        ("keep the gripper pointing down", dict(eef_quat=[1.0, 0.0, 0.0, 0.0])),
        ("don't toss it", dict(cube_pos=[0.4, 0.3, 0.2], cube_linvel=[0.0, 1.0, 0.5])),
        ("put it down gently", dict(cube_linvel=[0.0, 0.0, -0.6])),
        ("finish quickly", dict(cube_pos=[0.5, -0.1, CUBE_HALF], step=110.0)),
    ]
    for text, bad in cases:
        spec = parse_instruction(text)
        code = spec_to_code(spec)
        name = [t.name for t in spec.terms if t.name not in STAGES][0]
        good_val = run_code(code, base_state())[1][name][0]
        bad_val = run_code(code, variant(**bad))[1][name][0]
        assert good_val == pytest.approx(0.0, abs=1e-9), text
        assert bad_val < -0.01, text


def test_a_fast_drop_onto_the_target_costs_like_the_toss_the_success_check_sees():
    """The env counts a free cube above TOSS_HEIGHT faster than TOSS_SPEED as tossed, on the pad too."""
    from prism.tasks.specs import TOSS_HEIGHT, TOSS_SPEED

    spec = parse_instruction("move the cube to the pad and don't throw it")
    code = spec_to_code(spec)
    falling = [0.0, 0.0, -(TOSS_SPEED + 0.2)]
    dropped = variant(cube_pos=[0.5, 0.1, TOSS_HEIGHT + 0.01], cube_linvel=falling)
    landing = variant(cube_pos=[0.5, 0.1, CUBE_HALF + 0.002], cube_linvel=falling)
    assert run_code(code, dropped)[1]["no_toss"][0] < -1e-3
    assert run_code(code, landing)[1]["no_toss"][0] == pytest.approx(0.0, abs=1e-9)
    # and a placement after a toss earns no finish, as the success check passes none
    placed_after_toss = run_code(code, variant(ever_tossed=1.0))[0][0]
    assert placed_after_toss < run_code(code, base_state())[0][0] - 1.0


def test_the_carry_stays_under_a_height_cap():
    """The carry term aims no higher than a height cap: its best carry height is not one the cap forbids."""
    capped = spec_to_code(parse_instruction("place it on the mark and keep the cube below 6 cm"))
    free = spec_to_code(parse_instruction("place it on the mark"))
    hold = dict(grasped=1.0, finger_contacts=2.0, gripper_cmd=1.0)

    def carry(code, z):         # the cube held 20 cm from the pad with its centre at z
        return run_code(code, variant(cube_pos=[0.5, -0.1, z], eef_pos=[0.5, -0.1, z], **hold))[1]["carry"][0]
    assert carry(capped, 0.05) > carry(capped, 0.075)
    assert carry(free, 0.075) > carry(free, 0.05)      # uncapped, the carry aims 5 cm above resting


def _intent_code(instruction: str) -> str:
    from prism.intent.parse import compile_instruction
    intent = compile_instruction(instruction).model_dump()
    return OfflineAuthor().propose(AuthorRequest(instruction, 1, 0, intent=intent)).candidates[0].code


def test_a_finish_pays_in_full_only_while_the_every_step_constraints_held():
    """Placing the cube ends the episode with the remaining steps' progress paid once. A placement
    after the cube went above a height cap (or the gripper too fast, or into a keep-out zone) is not
    a success: its share of that falls with how far past the threshold the episode went, to none at
    the constraint's cost scale. The gate sits at the intent's threshold, not the cost's margin."""
    code = _intent_code("Place the cube on the marked spot and never lift it above 4 cm")
    placed = variant(step=40.0)

    def at(code, state, **aggregates):
        return score(code, dict(state, **{k: np.array([v]) for k, v in aggregates.items()}))
    low, over_margin, a_little_over, far_over = (at(code, placed, max_cube_height=h) for h in (0.03, 0.036, 0.05, 0.2))
    assert low == pytest.approx(over_margin)        # 3.6 cm: inside the intent's 4 cm, past the cost's 3.2
    assert low > a_little_over > far_over           # 1 cm over keeps most of the finish, 16 cm over none
    assert low - far_over > 50.0                    # the 80 remaining steps' progress, paid once
    assert (low - a_little_over) == pytest.approx(0.2 * (low - far_over), rel=1e-6)
    # the same state before it is placed (the cube 5 cm off the pad): the gate changes nothing there
    off_pad = variant(cube_pos=[0.5, 0.15, CUBE_HALF])
    assert at(code, off_pad, max_cube_height=0.03) == pytest.approx(at(code, off_pad, max_cube_height=0.2))
    # a stated keep-out and a speed limit gate the same way; with no constraint the finish always pays
    keep = _intent_code("Place the cube on the marked spot and stay away from the cupboard")
    assert at(keep, placed, min_cupboard_dist=0.3) - at(keep, placed, min_cupboard_dist=0.0) > 50.0
    toss = _intent_code("Toss the cube into the cupboard, but move slowly, at most 0.6 m/s")
    in_cup = variant(cube_pos=[0.32, 0.5, CUBE_HALF], cube_in_cupboard=1.0)
    assert at(toss, in_cup, max_eef_speed=0.55) - at(toss, in_cup, max_eef_speed=1.5) > 50.0
    plain = _intent_code("Place the cube on the marked spot")
    assert at(plain, placed, max_cube_height=0.3, max_eef_speed=2.0) == pytest.approx(score(plain, placed))


def test_a_finish_is_gated_by_the_constraints_checked_at_the_end_too():
    """The constraints judged when the episode ends are known when the cube is placed: the carry's
    highest point, the step it ended at, how fast and from how high the cube was let go."""
    def at(code, state, **aggregates):
        return score(code, dict(state, **{k: np.array([v]) for k, v in aggregates.items()}))
    placed = variant(step=40.0)
    high = _intent_code("Place the cube on the marked spot, lifting it at least 12 cm on the way")
    ok, short, never = (at(high, placed, max_carry_height=h) for h in (0.13, 0.11, 0.03))
    assert ok > short > never and ok - never > 50.0
    assert (ok - short) == pytest.approx(0.2 * (ok - never), rel=1e-6)       # 1 cm short of 5 cm ramp
    late = _intent_code("Place the cube on the marked spot and finish within 4 seconds")
    # 80 steps is the deadline; the remaining steps' progress differs too, so compare to the ungated
    plain = _intent_code("Place the cube on the marked spot")
    for step, share in ((70.0, 1.0), (100.0, 0.75), (170.0, 0.0)):
        finish = at(plain, variant(step=step)) - at(plain, variant(step=step, cube_pos=[0.5, 0.15, CUBE_HALF]))
        gated = at(late, variant(step=step)) - at(late, variant(step=step, cube_pos=[0.5, 0.15, CUBE_HALF]))
        assert gated == pytest.approx(share * finish, rel=0.05, abs=1.0), step
    gentle = _intent_code("Put the cube down gently on the marked spot")
    soft = at(gentle, placed, max_release_speed=0.05, max_release_height=0.01)
    assert soft - at(gentle, placed, max_release_speed=0.5, max_release_height=0.01) > 50.0
    assert soft - at(gentle, placed, max_release_speed=0.05, max_release_height=0.05) > 50.0


def test_the_carry_aims_at_the_carry_height_asked_for():
    code = spec_to_code(parse_instruction("place it on the mark and lift it at least 12 cm"))
    hold = dict(grasped=1.0, finger_contacts=2.0, gripper_cmd=1.0)

    def carry(z):         # the cube held 20 cm from the pad with its centre at z
        return run_code(code, variant(cube_pos=[0.5, -0.1, z], eef_pos=[0.5, -0.1, z], **hold))[1]["carry"][0]
    assert carry(0.14) > carry(0.075)


def test_spec_limits_round_trip_and_untrusted_limits_are_refused():
    code = _intent_code("Place the cube on the marked spot and keep it below 10 cm")
    spec = spec_from_code(code)
    assert spec.limits == {"height_max": pytest.approx(0.10)}
    assert spec.param("height_max", "max_height_m") == pytest.approx(0.08)      # the cost's margin
    marker = next(ln for ln in code.splitlines() if ln.startswith(oa.SPEC_MARKER))
    bad = marker.replace('"limits":{"height_max":0.1}', '"limits":["height_max"]')
    assert bad != marker and spec_from_code(bad) is None
    assert spec_from_code(marker.replace('"limits":{"height_max":0.1}', '"limits":{"height_max":"x"}')) is None


def test_spec_round_trips_through_code():
    spec = parse_instruction(EVERYTHING)
    back = spec_from_code(spec_to_code(spec))
    assert [t.name for t in back.terms] == [t.name for t in spec.terms]
    for a, b in zip(spec.terms, back.terms):
        assert a.weight == pytest.approx(b.weight)
        assert a.params == pytest.approx(b.params) if all(isinstance(v, float) for v in a.params.values()) \
            else a.params == b.params
    assert back.same_instruction(EVERYTHING)
    assert spec_from_code("def compute_reward(state):\n    return 0.0\n") is None
    assert spec_from_code("# prism-offline-spec: {not json\n") is None


# ----------------------------------------------------------------------------------------------
# reflection and feedback
# ----------------------------------------------------------------------------------------------

REFLECTION = """Iteration 3: the best candidate reached 30% success.
- success: 0.30
place_success 0.70
upright_success=0.35
failure_mode tilted 0.42
failure_mode tossed 0.10
failure_mode wobbly_unknown 0.5
component reach mean 9.0
component grasp mean 12.0
component carry mean 5.0
component place mean 10.0
component upright mean -12
"""


def test_reflection_parsing():
    r = parse_reflection(REFLECTION)
    assert r.success == pytest.approx(0.30)
    assert r.place_success == pytest.approx(0.70) and r.upright_success == pytest.approx(0.35)
    assert r.failure_modes == {"tilted": 0.42, "tossed": 0.10, "wobbly_unknown": 0.5}
    assert r.components["upright"]["mean"] == pytest.approx(-12.0)
    assert parse_reflection("free text only\nsuccess: n/a").success is None
    r2 = parse_reflection("* failure_mode: tilted = 42%\n> SUCCESS=0.3")
    assert r2.failure_modes == {"tilted": pytest.approx(0.42)} and r2.success == pytest.approx(0.3)


def test_reflection_raises_weights_of_failing_terms():
    base = parse_instruction(DEFAULT_INSTRUCTION)
    rev = revise_from_reflection(base, REFLECTION)
    assert rev.weight("upright") == pytest.approx(base.weight("upright") * 1.42)
    assert rev.weight("no_toss") == pytest.approx(base.weight("no_toss") * 1.10)
    # per-episode sums / weight: reach 90, grasp 80, carry 20, place 20 -> carry is the bottleneck
    assert rev.weight("carry") == pytest.approx(base.weight("carry") * 1.25)
    assert rev.weight("place") == base.weight("place")
    assert rev.weight("reach") == base.weight("reach")
    assert any("wobbly_unknown" in n for n in rev.notes)
    # a failure mode for a term the spec lacks adds it
    rev2 = revise_from_reflection(parse_instruction("place it on the mark"), "failure_mode tilted 0.5")
    assert rev2.weight("upright") == pytest.approx(1.5 * oa.PRIMITIVES["upright"].weight)
    # high success: nothing changes
    same = revise_from_reflection(base, "success 0.95\nfailure_mode tilted 0.05")
    assert [t.weight for t in same.terms] == [t.weight for t in base.terms]
    # weights stay bounded under repeated revision
    spec = base
    for _ in range(20):
        spec = revise_from_reflection(spec, "failure_mode tilted 0.9")
    assert spec.weight("upright") == pytest.approx(oa.WEIGHT_RANGE[1] * oa.PRIMITIVES["upright"].weight)


def test_a_cube_held_on_the_goal_to_the_time_limit_shifts_weight_to_letting_go():
    from prism.intent import compile_instruction
    from prism.intent.task import intent_failure_modes
    intent = compile_instruction("Place the cube on the marked spot")
    n = 3      # held on the pad, held 10 cm off it, let go on the pad; all at rest at the time limit
    state = {"cube_to_target": np.array([[0.005, 0.0, 0.0], [0.10, 0.0, 0.0], [0.005, 0.0, 0.0]]),
             "cube_height": np.full(n, CUBE_HALF), "finger_contacts": np.array([2.0, 2.0, 0.0]),
             "grasped": np.array([1.0, 1.0, 0.0]), "cube_linvel": np.zeros((n, 3)), "cube_angvel": np.zeros((n, 3))}
    generic = {"dropped": np.zeros(n, bool), "never_grasped": np.zeros(n, bool), "timeout": np.ones(n, bool)}
    modes = intent_failure_modes(intent, state, generic)
    assert modes["held_at_goal"].tolist() == [True, False, False]
    assert modes["timeout"].tolist() == [False, True, True]
    # the reflection answers it as the person's "let go of it" does: the place stage gains on the
    # others, though it already sits at its cap (a timeout elsewhere raises the carry and place)
    spec = parse_instruction(DEFAULT_INSTRUCTION)
    for _ in range(4):
        spec = revise_from_reflection(spec, "failure_mode timeout 0.9")
    assert spec.weight("place") == pytest.approx(oa.WEIGHT_RANGE[1] * oa.PRIMITIVES["place"].weight)
    held = revise_from_reflection(spec, "failure_mode held_at_goal 0.9")
    assert held.weight("place") == pytest.approx(spec.weight("place"))
    for stage in ("reach", "grasp", "carry"):
        assert held.weight(stage) == pytest.approx(spec.weight(stage) / 1.9, rel=1e-3)
    assert held.weight("upright") == spec.weight("upright")


def test_human_feedback_revises_in_the_expected_direction():
    base = parse_instruction(DEFAULT_INSTRUCTION + ", and move slowly")
    spec, unmapped = apply_feedback(base, "it keeps knocking the cube over, be gentler")
    assert unmapped == []
    assert spec.weight("upright") > base.weight("upright")
    assert spec.param("speed_limit", "max_speed_mps") < base.param("speed_limit", "max_speed_mps")
    assert spec.has("gentle_release") and not base.has("gentle_release")
    spec2, _ = apply_feedback(base, "Close, but it stops a few centimetres off the mark; place it more precisely.")
    assert spec2.param("place", "tolerance_m") < base.param("place", "tolerance_m")
    assert spec2.weight("place") > base.weight("place")
    spec3, _ = apply_feedback(base, "keep it upright, within 10 degrees")
    assert spec3.param("upright", "max_tilt_deg") == pytest.approx(10.0)
    # a comparative with a number that restates the current value still changes it ("more" asks for
    # a change); a number asking for more than the comparative wins
    assert base.param("place", "tolerance_m") == pytest.approx(0.03)
    tighter, _ = apply_feedback(base, "place it more precisely, within 3 cm")
    assert tighter.param("place", "tolerance_m") == pytest.approx(0.03 * 0.67)
    much, _ = apply_feedback(base, "place it more precisely, within 1 cm")
    assert much.param("place", "tolerance_m") == pytest.approx(0.01)
    assert apply_feedback(base, "keep it more upright, within 15 degrees")[0].param(
        "upright", "max_tilt_deg") < 15.0
    spec4, _ = apply_feedback(base, "move faster")
    assert spec4.param("speed_limit", "max_speed_mps") > base.param("speed_limit", "max_speed_mps")
    # unsupported / contradictory feedback is reported, not raised
    spec5, unmapped5 = apply_feedback(base, "flip it over")
    assert unmapped5 and "not supported" in unmapped5[0]
    assert [t.weight for t in spec5.terms] == [t.weight for t in base.terms]
    _, unmapped6 = apply_feedback(base, "move faster, and slower")
    assert any("ignored" in u for u in unmapped6)
    # the same feedback text is applied once
    again, _ = apply_feedback(spec, "it keeps knocking the cube over, be gentler")
    assert again.weight("upright") == spec.weight("upright")


def test_feedback_on_a_stage_at_its_cap_still_shifts_the_stage_balance():
    base = parse_instruction(DEFAULT_INSTRUCTION)
    capped = base.copy()
    for t in capped.terms:        # where the reflection had driven carry and place (as in a default run)
        if t.primitive in ("carry", "place"):
            t.weight = oa.WEIGHT_RANGE[1] * t.nominal_weight
    text = "It never finishes: put the cube down on the mark and let go of it."
    spec, unmapped = apply_feedback(capped, text)
    assert unmapped == []
    # place stays at its cap; the other stages give way by the emphasis, so the complaint counts
    assert spec.weight("place") == pytest.approx(capped.weight("place"))
    for stage in ("reach", "grasp", "carry"):
        assert spec.weight(stage) == pytest.approx(capped.weight(stage) / oa.FEEDBACK_EMPHASIS)
    assert [spec.weight(c) for c in ("upright", "no_toss")] == [capped.weight(c) for c in ("upright", "no_toss")]
    # below the cap the emphasis is a plain raise and nothing else moves
    plain, _ = apply_feedback(base, text)
    assert plain.weight("place") == pytest.approx(base.weight("place") * oa.FEEDBACK_EMPHASIS)
    assert plain.weight("carry") == base.weight("carry")


def test_author_candidates_are_deterministic_variations():
    author = OfflineAuthor()
    req = AuthorRequest(DEFAULT_INSTRUCTION, num_candidates=6, iteration=0)
    a, b = author.propose(req), OfflineAuthor().propose(req)
    codes = [c.code for c in a.candidates]
    assert codes == [c.code for c in b.candidates]
    assert len(set(codes)) == 6
    assert codes[0] == spec_to_code(parse_instruction(DEFAULT_INSTRUCTION))   # 0 is nominal
    assert "nominal" in a.candidates[0].rationale
    s1 = spec_from_code(codes[1])
    assert s1.weight("upright") == pytest.approx(1.5 * parse_instruction(DEFAULT_INSTRUCTION).weight("upright"))
    many = author.propose(AuthorRequest(DEFAULT_INSTRUCTION, num_candidates=12, iteration=0))
    assert len({c.code for c in many.candidates}) == 12
    assert len(author.propose(AuthorRequest(DEFAULT_INSTRUCTION, num_candidates=0, iteration=0)).candidates) == 1


def test_author_revises_from_previous_best_reflection_feedback_and_errors():
    author = OfflineAuthor()
    first = author.propose(AuthorRequest(DEFAULT_INSTRUCTION, 3, 0)).candidates
    w0 = spec_from_code(first[0].code).weight("upright")
    second = author.propose(AuthorRequest(DEFAULT_INSTRUCTION, 3, 1, reflection="failure_mode tilted 0.5",
                                          previous_best_code=first[0].code)).candidates
    w1 = spec_from_code(second[0].code).weight("upright")
    assert w1 == pytest.approx(1.5 * w0)
    # chains from the previous best: another round raises it again
    third = author.propose(AuthorRequest(DEFAULT_INSTRUCTION, 3, 2, reflection="failure_mode tilted 0.5",
                                         previous_best_code=second[0].code)).candidates
    assert spec_from_code(third[0].code).weight("upright") == pytest.approx(1.5 * w1)
    # human feedback
    fb = "It still tosses the cube; put it down gently on the mark."
    fourth = author.propose(AuthorRequest(DEFAULT_INSTRUCTION, 3, 3, human_feedback=fb,
                                          previous_best_code=third[0].code)).candidates
    s4 = spec_from_code(fourth[0].code)
    assert s4.has("gentle_release")
    assert s4.weight("no_toss") > spec_from_code(third[0].code).weight("no_toss")
    assert fourth[0].unmapped == []
    # the same feedback passed again is not applied twice
    fifth = author.propose(AuthorRequest(DEFAULT_INSTRUCTION, 3, 4, human_feedback=fb,
                                         previous_best_code=fourth[0].code)).candidates
    assert spec_from_code(fifth[0].code).weight("no_toss") == pytest.approx(s4.weight("no_toss"))
    # errors: back to nominal weights (the human feedback is kept), reflection ignored
    err = author.propose(AuthorRequest(DEFAULT_INSTRUCTION, 3, 5, reflection="failure_mode tilted 0.9",
                                       previous_best_code=fourth[0].code,
                                       errors=["candidate 0: line 3: NameError"])).candidates
    se = spec_from_code(err[0].code)
    assert se.weight("upright") == pytest.approx(w0)
    assert se.has("gentle_release")
    assert "nominal" in err[0].rationale
    # a different instruction ignores the previous best's spec
    other = author.propose(AuthorRequest("keep it upright", 1, 6, previous_best_code=third[0].code)).candidates
    assert {t.name for t in spec_from_code(other[0].code).terms} == {"upright"}


def test_vocabulary_markdown_lists_every_primitive():
    md = oa.vocabulary_markdown()
    for name in oa.PRIMITIVES:
        assert f"`{name}`" in md


def test_feedback_survives_iterations_that_did_not_become_the_best():
    author = OfflineAuthor()
    first = author.propose(AuthorRequest(DEFAULT_INSTRUCTION, 2, 0)).candidates
    fb = "keep it upright, within 8 degrees"
    author.propose(AuthorRequest(DEFAULT_INSTRUCTION, 2, 1, human_feedback=fb, previous_best_code=first[0].code))
    # the loop's best is still the iteration-0 code and no feedback is passed any more
    later = author.propose(AuthorRequest(DEFAULT_INSTRUCTION, 2, 2, previous_best_code=first[0].code)).candidates
    assert spec_from_code(later[0].code).param("upright", "max_tilt_deg") == pytest.approx(8.0)
    # a fresh author (e.g. after a resume) only knows what the best code carries
    fresh = OfflineAuthor().propose(AuthorRequest(DEFAULT_INSTRUCTION, 1, 2, previous_best_code=first[0].code))
    assert spec_from_code(fresh.candidates[0].code).param("upright", "max_tilt_deg") == pytest.approx(15.0)


def test_reads_the_loops_reflection_builder():
    reflection = pytest.importorskip("prism.personalize.reflection")
    result = {"fitness": 0.2, "metrics": {"place_success": 0.6, "upright_success": 0.3},
              "failure_modes": {"tilted": 0.5, "tossed": 0.1, "off_target": 0.2, "never_grasped": 0.0},
              "env_steps": 300_000,
              "term_curves": {"pers/upright": [-30.0, -20.0], "pers/place": [-60.0, -50.0],
                              "pers/reach": [-2.0, -1.0], "task_success": [0.1, 0.2]}}
    text = reflection.build_reflection(result, "code", 100, 3)
    r = parse_reflection(text)
    assert r.success == pytest.approx(0.2) and r.place_success == pytest.approx(0.6)
    assert r.failure_modes["tilted"] == pytest.approx(0.5)
    assert r.components["upright"]["mean"] == pytest.approx(-25.0)
    rev = revise_from_reflection(parse_instruction(DEFAULT_INSTRUCTION), text)
    base = parse_instruction(DEFAULT_INSTRUCTION)
    assert rev.weight("upright") == pytest.approx(1.5 * base.weight("upright"))
    assert rev.weight("place") > base.weight("place")


def test_a_table_half_pays_no_credit_for_a_cube_never_picked_up():
    # a half is wide: a policy that never grasps (an upright bound penalises the grasp's tilt) must
    # not be paid for where the cube already lies
    from prism.intent import compile_instruction
    from prism.personalize.language import parse_instruction
    from prism.personalize.offline_author import sync_spec_with_intent
    text = "Put the cube on the back half of the table and don't let it tilt more than 10 degrees"
    code = spec_to_code(sync_spec_with_intent(parse_instruction(text), compile_instruction(text)))
    lying = dict(cube_pos=[0.6, -0.1, CUBE_HALF], eef_pos=[0.3, 0.0, 0.3], gripper_cmd=-1.0)
    _, untouched = run_code(code, variant(**lying))
    _, put_down = run_code(code, variant(ever_grasped=1.0, **lying))
    place = next(k for k in untouched if k.endswith("place"))
    carry = next(k for k in untouched if k.endswith("carry"))
    assert float(untouched[place][0]) == 0.0 and float(untouched[carry][0]) == 0.0
    assert float(put_down[place][0]) > 0.0 and float(put_down[carry][0]) > 0.0
