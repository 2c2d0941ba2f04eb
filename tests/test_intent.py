"""Intents: predicates on constructed states, the paper's intent against PickPlaceUpright on recorded
states, instruction paraphrases, feedback edits, conflicts, the simulated person, reward sync."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from prism.errors import InstructionError
from prism.intent import (Intent, IntentConflictError, check_intent, compile_instruction, edit_intent,
                          intent_conflicts, intent_notes, task_from_intent)
from prism.intent.schema import CONSTRAINT_TYPES
from prism.personalize.simulated_person import SimulatedPerson, sentence_for
from prism.personalize.types import Checkpoint
from prism.tasks.state_api import CUBE_HALF, STATE_FIELDS

PAPER = ("Place the cube on the table at the marked spot instead of tossing it, and keep it upright the "
         "whole time")


def base_state(n: int = 4) -> dict[str, np.ndarray]:
    """A batch of states: cube resting, released, at rest on the pad; nothing violated."""
    st = {}
    for f in STATE_FIELDS:
        inner = f.shape[1:-1].rstrip(",")
        shape = (n,) + tuple(int(x) for x in inner.split(",") if x.strip()) if inner else (n,)
        st[f.name] = np.zeros(shape)
    st["cube_pos"][:] = [0.25, 0.26, CUBE_HALF]
    st["cube_height"][:] = CUBE_HALF
    st["target_pos"][:] = [0.25, 0.26, 0.0]
    st["cube_to_target"][:] = st["target_pos"] - st["cube_pos"]
    st["cupboard_pos"][:] = [0.32, 0.50, 0.0]
    st["min_cupboard_dist"][:] = 0.3
    st["max_side_y"][:] = 0.26
    st["min_side_y"][:] = -0.1
    st["max_cube_height"][:] = 0.08
    st["max_carry_height"][:] = 0.08
    st["ever_grasped"][:] = 1.0
    st["step"][:] = 60
    return st


# ------------------------------------------------------------------------------- predicates
def test_goals_on_constructed_states():
    st = base_state()
    pad = Intent(goal={"kind": "place_on_pad", "tolerance_m": 0.03})
    assert pad.evaluate(st)["success"].all()
    st2 = base_state()
    st2["cube_to_target"][0, 0] = 0.04           # 4 cm off
    st2["finger_contacts"][1] = 1                # still touched
    st2["cube_linvel"][2] = [0.2, 0, 0]          # moving
    st2["cube_height"][3] = CUBE_HALF + 0.02     # not on the table
    assert not pad.evaluate(st2)["place_success"].any()
    toss = Intent(goal={"kind": "toss_into_cupboard"})
    st3 = base_state()
    st3["cube_in_cupboard"][:2] = 1.0
    assert toss.evaluate(st3)["toss_success"].tolist() == [True, True, False, False]
    left = Intent(goal={"kind": "place_in_region", "region": "left"})
    st4 = base_state()
    st4["cube_pos"][1, 1] = -0.1                 # right half
    st4["ever_grasped"][2] = 0.0                 # never picked up: does not count as placed
    st4["cube_in_cupboard"][3] = 1.0             # inside the cupboard is not on the table's half
    assert left.evaluate(st4)["region_success"].tolist() == [True, False, False, False]
    back = Intent(goal={"kind": "place_in_region", "region": "back"})
    st5 = base_state()
    st5["cube_pos"][:, 0] = [0.3, 0.5, 0.6, 0.44]
    assert back.evaluate(st5)["region_success"].tolist() == [False, True, True, False]


@pytest.mark.parametrize("kind,params,field,ok_value,bad_value", [
    ("upright", {"max_tilt_deg": 10}, "max_tilt", math.radians(9), math.radians(11)),
    ("max_height", {"max_height_m": 0.1}, "max_cube_height", 0.09, 0.11),
    ("min_carry_height", {"min_height_m": 0.1}, "max_carry_height", 0.11, 0.09),
    ("speed_limit", {"max_speed_mps": 0.3}, "max_eef_speed", 0.29, 0.31),
    ("gripper_down", {"max_angle_deg": 20}, "max_gripper_down_angle", math.radians(19), math.radians(21)),
    ("keep_out", {"region": "cupboard", "radius_m": 0.15}, "min_cupboard_dist", 0.16, 0.14),
    ("keep_out", {"region": "left", "boundary_m": 0.3}, "max_side_y", 0.29, 0.31),
    ("keep_out", {"region": "right", "boundary_m": 0.3}, "min_side_y", -0.29, -0.31),
    ("deadline", {"deadline_s": 3.0}, "step", 60, 61),
    ("gentle_release", {"max_release_speed_mps": 0.1, "max_drop_height_m": 0.02}, "max_release_speed", 0.09, 0.11),
    ("gentle_release", {"max_release_speed_mps": 0.1, "max_drop_height_m": 0.02}, "max_release_height", 0.01, 0.03),
    ("no_toss", {}, "ever_tossed", 0.0, 1.0),
])
def test_each_constraint_on_constructed_states(kind, params, field, ok_value, bad_value):
    intent = Intent(goal={"kind": "place_on_pad"}, constraints=[{"kind": kind, **params}])
    st = base_state(2)
    st[field][:] = [ok_value, bad_value]
    m = intent.evaluate(st)
    c = intent.constraints[0]
    assert m[c.metric].tolist() == [True, False]
    assert m["success"].tolist() == [True, False]   # success = goal and every constraint


def test_paper_intent_equals_pick_place_upright_on_recorded_states():
    """The paper's instruction compiles to PickPlaceUpright's predicate, step by step, on states
    recorded from the scripted expert (with noise, so some tilt, miss and toss)."""
    from prism.sim.vec_env import BatchedEnv
    from prism.tasks.experts import ScriptedExpert
    from prism.tasks.specs import pick_place_upright_success
    intent = compile_instruction(PAPER)
    assert intent.goal.kind == "place_on_pad" and [c.name for c in intent.constraints] == ["upright"]
    seen = {"success": 0, "place_success": 0, "not_upright": 0}
    for noise in (0.05, 0.6):
        env = BatchedEnv("PickPlaceUpright", 16, seed=3, threads=1, autoreset=False)
        env.reset(seed=3)
        expert = ScriptedExpert("PickPlaceUpright", 16)
        rng = np.random.default_rng(0)
        for _ in range(env.horizon):
            a = np.clip(expert.act(env.state) + rng.normal(0, noise, (16, 7)), -1, 1)
            env.step(a)
            st = dict(env.state)
            want = pick_place_upright_success(st)
            got = intent.evaluate(st)
            for k in ("success", "place_success", "upright_success"):
                assert np.array_equal(want[k], got[k]), k
            seen["success"] += int(want["success"].sum())
            seen["place_success"] += int(want["place_success"].sum())
            seen["not_upright"] += int((~want["upright_success"]).sum())
    assert seen["place_success"] > 0 and seen["not_upright"] > 0   # both outcomes were compared


# ------------------------------------------------------------------------------- instruction -> intent
@pytest.mark.parametrize("text,goal,constraints", [
    (PAPER, "place_on_pad", {"upright": 15.0}),
    ("Put the block on the marker and don't let it tip over, within 10 degrees", "place_on_pad", {"upright": 10.0}),
    ("place the cube on the marked spot and keep it below 10 cm", "place_on_pad", {"max_height": 0.10}),
    ("set it down on the pad, never lifting it higher than 12 centimetres", "place_on_pad", {"max_height": 0.12}),
    ("toss it into the cupboard but move slowly", "toss_into_cupboard", {"speed_limit": 0.25}),
    ("throw the cube into the cabinet, max speed 0.5 m/s", "toss_into_cupboard", {"speed_limit": 0.5}),
    ("put the cube down on the left half of the table, keeping the gripper pointing down", "place_in_region",
     {"gripper_down": 20.0}),
    ("place it on the far side of the table", "place_in_region", {}),
    ("place it on the marked spot, stay away from the cupboard and finish within 5 seconds", "place_on_pad",
     {"keep_out_cupboard": 0.15, "deadline": 5.0}),
    ("place the cube on the mark, lift it at least 8 cm while carrying it", "place_on_pad", {"min_carry_height": 0.08}),
    ("place it on the target and don't throw it", "place_on_pad", {"no_toss": None}),
    ("place it on the target and put it down gently", "place_on_pad", {"gentle_release": 0.1}),
    ("Place the cube at the marked location without flipping it", "place_on_pad", {"upright": 15.0}),
    ("Drop the cube into the cupboard", "toss_into_cupboard", {}),     # its destination, not a placement
    ("Place the cube 3 cm from the pad centre at most", "place_on_pad", {}),
    ("Throw the cube into the shelf but don't let the gripper tilt", "toss_into_cupboard", {"gripper_down": 20.0}),
    ("Place the cube on the target; keep the hand facing the table", "place_on_pad", {"gripper_down": 20.0}),
    ("place the cube on the pad on the left", "place_on_pad", {}),      # where the pad is, not a region goal
    # a distance after a height word bounds the height, even with the pad named later in the clause
    ("Don't lift the cube more than 5 cm while you carry it to the pad", "place_on_pad", {"max_height": 0.05}),
    # a comparative with a number is that bound, not a change of the default
    ("Throw the cube into the cabinet and keep the gripper slower than 0.5 m/s", "toss_into_cupboard",
     {"speed_limit": 0.5}),
    ("Place the cube on the pad, closer than 2 cm", "place_on_pad", {}),
    # not lifting it: the cube stays on the table
    ("Slide the cube to the marked spot without lifting it", "place_on_pad", {"max_height": CUBE_HALF + 0.015}),
    # a height named after its number: "8 cm above the table" is not a tolerance
    ("Place the cube on the pad while keeping it at least 8 cm above the table during transport", "place_on_pad",
     {"min_carry_height": 0.08}),
    # staying on a side is a keep-out, not the goal's region
    ("Put the cube on the pad but stay on the left side", "place_on_pad", {"keep_out_right": None}),
    ("Place the cube on the mark, keep it from toppling", "place_on_pad", {"upright": 15.0}),
    ("Put the cube on the pad without tilting it past 20 degrees", "place_on_pad", {"upright": 20.0}),
    # which way a height bounds: the bound phrase right before the number, turned round by a
    # negation that governs it ("don't lift ... higher than"), never by one it spells ("no lower than")
    ("Don't lift the cube higher than 50 mm, place it on the target", "place_on_pad", {"max_height": 0.05}),
    ("Carry the cube no lower than 0.1 m and place it on the marked spot", "place_on_pad",
     {"min_carry_height": 0.10}),
    ("Place the cube on the mark, keeping it not below 6 cm while carrying", "place_on_pad",
     {"min_carry_height": 0.06}),
    ("Place the cube on the marked spot and don't let it rise more than 3 inches", "place_on_pad",
     {"max_height": 3 * 0.0254}),
    # moved along the table: an instruction that begins with slide / push is a no-lift one
    ("Slide the cube onto the marked spot", "place_on_pad", {"max_height": CUBE_HALF + 0.015}),
    ("Push the cube to the left half of the table", "place_in_region", {"max_height": CUBE_HALF + 0.015}),
    ("Place the cube on the mark, but never bring the gripper within 10 cm of the cupboard", "place_on_pad",
     {"keep_out_cupboard": 0.10}),
    # a vertical word right before the number makes it a height even beside the target
    ("Place the cube on the marked spot with the cube never going over 9 cm", "place_on_pad", {"max_height": 0.09}),
    # a permission is not a request; with a number it bounds what is allowed
    ("Place the cube on the mark, it's fine if it tilts", "place_on_pad", {}),
    ("Place the cube on the pad; no need to keep it upright", "place_on_pad", {}),
    ("Place the cube on the mark; the cube may tilt up to 40 degrees", "place_on_pad", {"upright": 40.0}),
    ("Place the cube on the pad, the cube may not tilt", "place_on_pad", {"upright": 15.0}),
    ("Place the cube on the pad and you can't let it tilt", "place_on_pad", {"upright": 15.0}),
    # a side the arm must not go to is a keep-out, never the goal's region
    ("Place the cube on the marked spot, don't go to the right side", "place_on_pad", {"keep_out_right": None}),
    # a clearance from the cupboard is a keep-out of that radius, not a placement tolerance
    ("Place the cube on the marked spot, keeping at least 12 cm from the cupboard", "place_on_pad",
     {"keep_out_cupboard": 0.12}),
    # a vertical word right after the number makes it a height too
    ("Place the cube on the pad, holding it at least 10 cm up while moving", "place_on_pad",
     {"min_carry_height": 0.10}),
    # a negated "too" asks for the plain bound (the defaults), not a complaint's tightened one
    ("Put the cube on the target pad, not too fast, not too high", "place_on_pad",
     {"speed_limit": 0.25, "max_height": 0.15}),
    ("Place the cube on the pad and don't go too fast", "place_on_pad", {"speed_limit": 0.25}),
    # a height stated with no bound is one to carry the cube at, never the placement's tolerance
    ("Carry the cube 5 cm above the table to the pad and put it down", "place_on_pad", {"min_carry_height": 0.05}),
    ("Pick up the cube, carry it at about 10 cm, then set it down on the marked spot", "place_on_pad",
     {"min_carry_height": 0.10}),
    ("Place the cube on the pad; while carrying it don't exceed 2 km/h", "place_on_pad", {"speed_limit": 2 / 3.6}),
    ("Place the cube on the pad; tilting is allowed", "place_on_pad", {}),
    ("Place the cube on the pad; no tilting is allowed", "place_on_pad", {"upright": 15.0}),
    ("Toss the cube into the cupboard, speed up to 0.8 m/s", "toss_into_cupboard", {"speed_limit": 0.8}),
    # comparison signs are the bounds they stand for; the pad is a green circle
    ("Place the cube on the pad, height < 8 cm", "place_on_pad", {"max_height": 0.08}),
    ("Place the cube on the pad, tilt <= 10 degrees", "place_on_pad", {"upright": 10.0}),
    ("Put the object on the green circle", "place_on_pad", {}),
    ("Set the cube on the pad with care", "place_on_pad", {"gentle_release": 0.1}),
    ("Place the cube on the pad, never tilt the hand more than 30 degrees", "place_on_pad", {"gripper_down": 30.0}),
    ("Put the cube on the pad, but it doesn't have to be upright", "place_on_pad", {}),
    ("Put the cube on the spot without ever letting it leave the table", "place_on_pad",
     {"max_height": CUBE_HALF + 0.015}),
    # a small lift is not a 10 cm carry minimum
    ("Place the cube on the pad, lifting it just enough to clear the table", "place_on_pad", {}),
    # milliseconds, a quarter, a possessive, asides that ask for nothing, a toss as the means
    ("Put the cube on the pad in under 1500 ms", "place_on_pad", {"deadline": 1.5}),
    ("Put the cube on the pad. Don't rush: a quarter of a metre per second at most", "place_on_pad",
     {"speed_limit": 0.25}),
    ("Keep the cube's tilt under 10 degrees and put it on the mark", "place_on_pad", {"upright": 10.0}),
    ("Put the cube on the table's right half and don't go near the cupboard", "place_in_region",
     {"keep_out_cupboard": 0.15}),
    ("Please, if you can, carry the cube at least 0.25 m high on the way to the target", "place_on_pad",
     {"min_carry_height": 0.25}),
    ("Put the cube on the mark, and whatever you do don't drop it", "place_on_pad",
     {"gentle_release": 0.1, "no_toss": None}),
    ("Place the cube on the pad, slide it along the table", "place_on_pad", {"max_height": CUBE_HALF + 0.015}),
    ("Get the cube into the cabinet by throwing it", "toss_into_cupboard", {}),
    # fractions, ranges, a bound after the number, a tolerance given or taken, asked as a question
    ("Put the cube on the pad and never lift it higher than a tenth of a metre", "place_on_pad",
     {"max_height": 0.1}),
    ("Place the cube on the pad, keeping it between 5 and 8 cm high while carrying it", "place_on_pad",
     {"min_carry_height": 0.05, "max_height": 0.08}),
    ("Carry the cube 3 to 4 inches off the table over to the left half", "place_in_region",
     {"min_carry_height": 3 * 0.0254, "max_height": 4 * 0.0254}),
    ("Put the cube on the pad within 1 centimeter, and keep it 20 centimeters or lower", "place_on_pad",
     {"max_height": 0.2}),
    ("Place the cube on the pad in 4 to 6 seconds", "place_on_pad", {"deadline": 6.0}),
    ("Toss the cube into the cupboard in roughly 2 seconds", "toss_into_cupboard", {"deadline": 2.0}),
    ("Place the cube on the pad, give or take 4 cm", "place_on_pad", {}),
    ("Would you mind tossing the cube into the cupboard?", "toss_into_cupboard", {}),
    ("Move the cube to the front, and don't go faster than 0.15 m/s or higher than 9 cm", "place_in_region",
     {"speed_limit": 0.15, "max_height": 0.09}),
    ("Don't forget not to go near the cupboard when you place the cube on the pad", "place_on_pad",
     {"keep_out_cupboard": 0.15}),
    # a region named as a region; the right-hand side is no hand; dragging slides; a contrast clause
    ("Put the cube in the right region, never going above 0.1 m and never faster than 0.3 m/s", "place_in_region",
     {"max_height": 0.1, "speed_limit": 0.3}),
    ("Set the block down on the right-hand side of the table, gently and without tilting it", "place_in_region",
     {"gentle_release": 0.1, "upright": 15.0}),
    ("Drag the cube along the table to the front region, moving at most 10 cm/s", "place_in_region",
     {"max_height": CUBE_HALF + 0.015, "speed_limit": 0.1}),
    ("Instead of placing it, toss the cube into the cupboard within 4 s", "toss_into_cupboard", {"deadline": 4.0}),
])
def test_instruction_paraphrases(text, goal, constraints):
    intent = compile_instruction(text)
    assert intent.goal.kind == goal
    got = {c.name: c.threshold for c in intent.constraints}
    assert set(got) == set(constraints), (text, got)
    for name, v in constraints.items():
        if v is not None:
            assert got[name] == pytest.approx(v), (text, name)
    if text.endswith("far side of the table"):
        assert intent.goal.region == "back"
    if text.endswith("centre at most") or text.endswith("to the pad"):
        assert intent.goal.tolerance_m == pytest.approx(0.03)      # the stated number, not "centre" x 0.8
    if "give or take" in text or text.endswith("20 centimeters or lower"):
        assert intent.goal.tolerance_m == pytest.approx(0.04 if "give or take" in text else 0.01)
    if text.startswith("Move the cube to the front"):
        assert intent.goal.region == "front"
    if any(w in text for w in ("1500 ms", "quarter", "cube's", "table's", "if you can", "whatever", "along",
                               "by throwing", "tenth", "between", "inches", "or lower", "4 to 6", "roughly",
                               "give or take", "mind", "0.15 m/s or", "forget", "region", "right-hand", "Instead of placing")):
        assert not intent.unmapped, (text, intent.unmapped)     # read whole, nothing left over
    if text.endswith("closer than 2 cm"):
        assert intent.goal.tolerance_m == pytest.approx(0.02)
    if text.endswith(("going over 9 cm", "from the cupboard")):
        assert intent.goal.tolerance_m == pytest.approx(0.03)
    check_intent(intent)


@pytest.mark.parametrize("text,drop_m,tolerance_m", [
    ("Gently place the cube on the spot, releasing it no higher than 1 cm", 0.01, 0.03),
    ("Put the cube down on the marked spot and don't drop it from more than 3 cm", 0.03, 0.03),
    # a distance to the mark is the placement's, even in a clause about letting go
    ("Place the cube gently on the pad, releasing it less than 1.5 cm from the centre", 0.02, 0.015),
])
def test_a_height_to_let_go_from_is_the_release_not_a_carry_limit(text, drop_m, tolerance_m):
    intent = compile_instruction(text)
    names = {c.name for c in intent.constraints}
    assert "max_height" not in names, intent.constraints
    assert intent.get("gentle_release").max_drop_height_m == pytest.approx(drop_m)
    assert intent.goal.tolerance_m == pytest.approx(tolerance_m)


@pytest.mark.parametrize("text,region,constraints", [
    # an avoid word governs the region right after it, not every region of its clause
    ("Put the cube on the left half of the table while avoiding the cupboard", "left", {"keep_out_cupboard"}),
    ("Drop the block in the front half while avoiding the left side", "front", {"keep_out_left"}),
    ("put the cube on the left half and keep away from the right half", "left", {"keep_out_right"}),
    # region phrasings beyond "<side> half"
    ("move the cube to the back of the table, slowly", "back", {"speed_limit"}),
    ("Put the cube on the table's right side", "right", set()),
    ("Put the cube near the front edge of the table", "front", set()),
    ("Place the cube on the left and keep it low", "left", {"max_height"}),
    ("place the cube into the left-hand part of the table", "left", set()),
    # a bare "on the left" before more words of the clause; turning the gripper is not the cube's tilt
    ("Place the cube on the left without turning the gripper", "left", set()),
    ("Put the cube on the right slowly", "right", {"speed_limit"}),
    ("Put the cube on the left half, staying out of the right half", "left", {"keep_out_right"}),
])
def test_region_goals_and_what_is_avoided(text, region, constraints):
    intent = compile_instruction(text)
    assert (intent.goal.kind, intent.goal.region) == ("place_in_region", region)
    assert {c.name for c in intent.constraints} == constraints


def test_a_passive_avoid_names_its_subject():
    intent = compile_instruction("place it on the mark; the cupboard must be avoided")
    assert intent.goal.kind == "place_on_pad" and [c.name for c in intent.constraints] == ["keep_out_cupboard"]


def test_no_goal_lists_the_goals_and_unmapped_phrases_are_kept():
    with pytest.raises(InstructionError, match="goals that exist.*target pad.*cupboard.*half of the table"):
        compile_instruction("keep it below 10 cm")
    i = compile_instruction("place it on the mark and sing a song")
    assert any("sing a song" in u for u in i.unmapped)
    i = compile_instruction("place it on the mark, smoothly")
    assert i.preferences and not i.constraints       # shaped, not measured


@pytest.mark.parametrize("text,reported", [
    ("Toss the cube into the cupboard from at least 20 cm away", "could not tell what 20 cm refers to"),
    ("Place the cube upside down on the pad", "cannot reward turning the cube over"),
    ("Place the cube on the pad rotated 90 degrees", "could not tell what 90 degrees refers to"),
])
def test_what_the_goals_clause_leaves_unread_is_reported(text, reported):
    """A clause that names the goal can still hold a number or a request nothing reads; it is
    reported, not dropped because the goal explained the clause."""
    intent = compile_instruction(text)
    assert any(reported in u for u in intent.unmapped), intent.unmapped
    assert not intent.constraints and not intent.preferences


@pytest.mark.parametrize("text,words", [
    ("Scoot the cube to the marked spot without lifting it", ["scoot"]),
    ("Drop the cube on the pad from high up", ["high"]),          # no height term came of "high"
    ("Toss the cube into the cupboard without hitting the table edge", ["hitting"]),
    ("Place the cube on the left without turning the gripper", ["turning"]),
    ("Put the cube on the target while wiggling it", ["wiggling"]),
])
def test_words_no_term_explains_are_reported_with_their_clause(text, words):
    intent = compile_instruction(text)
    reported = [u for u in intent.unmapped if "no meaning found for" in u]
    assert len(reported) == 1, intent.unmapped
    for w in words:
        assert repr(w) in reported[0]
    assert f"not understood (ignored): {reported[0]}" in intent.describe()


def test_instructions_the_vocabulary_explains_report_no_words():
    import yaml
    from prism.personalize import lexicon
    assert set(lexicon.RX_MEANS) == set(lexicon.RX)        # every pattern says what it can mean
    suite = yaml.safe_load((Path(__file__).parents[1] / "prism/bench/suites/public.yaml").read_text())
    for text in [PAPER] + [c["instruction"] for c in suite["cases"]] + [
            "Set the cube down on the far half of the table, slowly",
            "Deliver the cube to the mark, never exceeding 0.3 m/s",
            "Put the cube onto the target, keeping it level, and finish in 6 s",
            "Move the cube onto the pad within 2 cm, keeping your hand pointed straight down",
            "Place the cube on the marked spot and keep its speed under 20 cm/s",
            "Place the cube on the marked spot before 5 s have passed",
            "Put the cube somewhere on the left half, slowly",
            "Place the cube on the mark, it's fine if it tilts",
            "I'd like the cube to end up in the cupboard"]:
        assert compile_instruction(text).unmapped == [], text


def test_contradictory_and_impossible_intents_are_refused_naming_the_conflict():
    with pytest.raises(InstructionError, match="toss"):
        compile_instruction("toss it into the cupboard and place it on the mark")
    impossible = [
        ("place it on the mark, keep it below 2 cm", "half size"),
        ("toss it into the cupboard, stay away from the cupboard", "keep_out_cupboard"),
        ("place on the mark but stay out of the left side", "target pads"),
        ("place it on the mark and finish within 0.5 seconds", "deadline"),
        # 0.1 m/s for 2 s is 20 cm; the nearest pad is 21 cm from the nearest cube start
        ("place it on the mark within 2 seconds, never faster than 0.1 m/s", "covers at most 20 cm"),
    ]
    for text, words in impossible:
        with pytest.raises(IntentConflictError, match=words):
            check_intent(compile_instruction(text))
    i = compile_instruction("place it on the mark and finish within 2 seconds")
    assert intent_conflicts(i) == []
    assert intent_conflicts(compile_instruction("place it on the mark within 3 seconds, at most 0.1 m/s")) == []
    assert "shorter than every demonstration" in intent_conflicts(i, shortest_demo_s=3.0)[0]
    lo_hi = Intent(goal={"kind": "place_on_pad"}, constraints=[{"kind": "max_height", "max_height_m": 0.1},
                                                              {"kind": "min_carry_height", "min_height_m": 0.12}])
    assert "min_carry_height" in intent_conflicts(lo_hi)[0]


# ------------------------------------------------------------------------------- feedback edits
def test_feedback_tightens_adds_relaxes_removes_and_logs_the_sentence():
    i = compile_instruction(PAPER)
    i, edits, _ = edit_intent(i, "The cube keeps tipping over, keep it upright, within 10 degrees.", iteration=5)
    assert i.get("upright").max_tilt_deg == 10 and edits[0].change == "tightened" and edits[0].iteration == 5
    i, edits, _ = edit_intent(i, "also keep it below 10 cm")
    assert i.get("max_height").max_height_m == pytest.approx(0.10) and edits[0].change == "added"
    i, edits, _ = edit_intent(i, "it may tilt a bit")
    assert i.get("upright").max_tilt_deg > 10 and edits[0].change == "relaxed"
    i, edits, _ = edit_intent(i, "no need to keep it upright")
    assert i.get("upright") is None and edits[0].change == "removed"
    assert [e.sentence for e in i.edits] == ["The cube keeps tipping over, keep it upright, within 10 degrees.",
                                             "also keep it below 10 cm", "it may tilt a bit",
                                             "no need to keep it upright"]
    same, edits, _ = edit_intent(i, "Looks good, accept.")
    assert edits == [] and same.fingerprint() == i.fingerprint()


def test_the_height_it_is_let_go_from_and_its_speed_then_belong_to_a_gentle_release():
    for text, height in (("Place the cube on the mark and don't drop it from higher than 4 cm", 0.04),
                         ("Place the cube on the mark, releasing it no more than 3 cm above the table", 0.03),
                         ("Place the cube on the mark and let go of it from at most 2.5 cm", 0.025),
                         ("Put the cube down on the target and do not let it go from higher than 1 cm", 0.01)):
        i = compile_instruction(text)
        assert i.get("gentle_release").max_drop_height_m == pytest.approx(height), text
        assert i.get("max_height") is None and i.get("min_carry_height") is None, text   # not a carry height
    i = compile_instruction("Place the cube on the mark and put it down gently")
    i, edits, _ = edit_intent(i, "don't let go of it from above 3 cm")
    assert i.get("gentle_release").max_drop_height_m == pytest.approx(0.03) and i.get("max_height") is None
    assert [(e.change, e.item) for e in edits] == [("relaxed", "gentle_release.max_drop_height_m")]      # 2 -> 3 cm
    i, edits, _ = edit_intent(i, "release it slower, under 0.05 m/s")
    assert i.get("gentle_release").max_release_speed_mps == pytest.approx(0.05) and i.get("speed_limit") is None
    i, edits, _ = edit_intent(i, "move slower, at most 0.3 m/s")         # the arm's speed
    assert i.get("speed_limit").max_speed_mps == pytest.approx(0.3)
    assert i.get("gentle_release").max_release_speed_mps == pytest.approx(0.05)


def test_numbers_belong_to_the_words_just_before_them():
    i = compile_instruction("Get the cube onto the marked spot without raising it above 8 cm and without "
                            "tilting it more than 10 degrees")
    assert i.goal.tolerance_m == pytest.approx(0.03)                   # 8 cm is a height, not a tolerance
    assert i.get("max_height").max_height_m == pytest.approx(0.08) and i.get("upright").max_tilt_deg == 10
    i = compile_instruction("Place the cube on the mark gently, no faster than 0.2 m/s when you let go")
    assert i.get("gentle_release").max_release_speed_mps == pytest.approx(0.2) and i.get("speed_limit") is None
    i = compile_instruction("Put the cube on the right half of the table; keep it out of the left half")
    assert i.goal.region == "right" and i.get("keep_out_left") is not None


def test_feedback_sets_the_placement_tolerance_but_a_complaint_only_shapes_the_reward():
    from prism.personalize.loop import _same_episodes
    i = compile_instruction("Place the cube on the marked spot")
    j, edits, _ = edit_intent(i, "Put the cube down on the marked spot, within 2 cm, and let go of it.")
    assert j.goal.tolerance_m == pytest.approx(0.02) and (edits[0].item, edits[0].change) == ("goal", "tightened")
    assert _same_episodes(i.goal, j.goal)                               # re-scored, not reset
    assert not _same_episodes(i.goal, compile_instruction("Place the cube on the left half").goal)
    for same in ("it stops 5 cm off the mark", "you can put it on the mark",
                 "Put the cube down on the marked spot, within 3 cm, and let go of it."):
        assert edit_intent(i, same)[1] == [], same
    assert edit_intent(i, "be more precise")[0].goal.tolerance_m < 0.03
    assert edit_intent(i, "it may be a bit off the mark")[0].goal.tolerance_m > 0.03


def test_a_complaint_tightens_the_constraint_it_names_or_adds_it():
    i = compile_instruction(PAPER)
    i, edits, _ = edit_intent(i, "it tilts too much")
    assert edits[0].change == "tightened" and 9 < i.get("upright").max_tilt_deg < 11
    i, edits, _ = edit_intent(i, "it still tilts a bit")                 # mild: a smaller step
    assert edits[0].change == "tightened" and 8 < i.get("upright").max_tilt_deg < 10
    same, edits, _ = edit_intent(i, "it no longer tilts, good")
    assert edits == [] and same.fingerprint() == i.fingerprint()
    i, edits, _ = edit_intent(compile_instruction("Place the cube on the marked spot"), "it tilts too much")
    assert edits[0].change == "added" and i.get("upright").max_tilt_deg == 15
    i = compile_instruction("Put the cube on the left half, keeping the gripper pointing down")
    i, edits, _ = edit_intent(i, "the gripper still tilts too much")
    assert edits[0].item == "gripper_down" and i.get("gripper_down").max_angle_deg < 20 and i.get("upright") is None


# ------------------------------------------------------------------------------- simulated person
ALL_CONSTRAINTS = Intent(goal={"kind": "place_on_pad"}, constraints=[
    {"kind": "upright", "max_tilt_deg": 10}, {"kind": "max_height", "max_height_m": 0.12},
    {"kind": "min_carry_height", "min_height_m": 0.08}, {"kind": "speed_limit", "max_speed_mps": 0.4},
    {"kind": "gripper_down", "max_angle_deg": 25}, {"kind": "keep_out", "region": "cupboard", "radius_m": 0.12},
    {"kind": "keep_out", "region": "right", "boundary_m": 0.3}, {"kind": "deadline", "deadline_s": 4.5},
    {"kind": "gentle_release", "max_release_speed_mps": 0.15, "max_drop_height_m": 0.012}, {"kind": "no_toss"}])


def test_every_constraint_kind_is_covered_and_the_persons_sentences_edit_the_intent_exactly():
    assert {c.kind for c in ALL_CONSTRAINTS.constraints} == set(CONSTRAINT_TYPES)
    for c in ALL_CONSTRAINTS.constraints:
        text = sentence_for(ALL_CONSTRAINTS, c.name)
        new, edits, _ = edit_intent(Intent(goal={"kind": "place_on_pad"}), text)
        assert [x.name for x in new.constraints] == [c.name], text
        got = new.get(c.name).model_dump()
        for k, v in c.model_dump().items():     # every field it says, not only the threshold
            if k in ("radius_m", "boundary_m") and k not in text_fields(c):
                continue                        # a keep-out's other region field is not said
            assert got[k] == (pytest.approx(v) if isinstance(v, float) else v), (text, k)


def text_fields(c) -> tuple[str, ...]:
    return ("radius_m",) if getattr(c, "region", None) == "cupboard" else ("boundary_m",)


def test_simulated_person_judges_its_own_intent_on_the_rollouts(tmp_path):
    from prism.io import write_npz_atomic
    hidden = Intent(goal={"kind": "place_on_pad"}, constraints=[{"kind": "max_height", "max_height_m": 0.1}])
    st = base_state(10)
    st["max_cube_height"][:6] = 0.15                 # 6 of 10 carried too high; all placed
    write_npz_atomic(tmp_path / "ep.npz", st)
    cp = Checkpoint(cycle=1, iteration=5, instruction="place it on the mark", metrics=[], reward_curves={},
                    best_code="", videos={}, feedback_history=[], rollouts=str(tmp_path / "ep.npz"))
    person = SimulatedPerson(hidden, accept_success=0.9)
    assert person.rates(cp)["max_height_success"] == pytest.approx(0.4)
    fb = person.feedback(cp)
    assert not fb.accept and "below 10 cm" in fb.text
    assert "Still not right" in person.feedback(cp).text          # insists the second time
    st["max_cube_height"][:] = 0.05
    write_npz_atomic(tmp_path / "ep.npz", st)
    assert person.feedback(cp).accept
    no_rollouts = Checkpoint(cycle=1, iteration=1, instruction="", metrics=[], reward_curves={}, best_code="",
                             videos={}, feedback_history=[])
    assert "marked spot" in SimulatedPerson(hidden).feedback(no_rollouts).text


def test_a_deadline_missed_by_a_cube_that_never_got_there_is_the_goals_failure(tmp_path):
    # 10 episodes: 3 placed in time, 1 placed late, 6 off the pad until the horizon. The deadline's
    # predicate fails 7 of them, but a person (and the failure modes a reward revision reads) blames
    # the clock only for the late one; the goal's 6 misses are what they complain about
    from prism.intent.task import intent_failure_modes
    from prism.io import write_npz_atomic
    hidden = Intent(goal={"kind": "place_on_pad", "tolerance_m": 0.03},
                    constraints=[{"kind": "deadline", "deadline_s": 5}])
    st = base_state(10)
    st["step"][3] = 110                               # placed, after 5.5 s
    st["cube_to_target"][4:, 0] = 0.06                # 6 cm off the pad ...
    st["step"][4:] = 120                              # ... until the horizon
    write_npz_atomic(tmp_path / "ep.npz", st)
    cp = Checkpoint(cycle=1, iteration=5, instruction="place it on the mark within 5 s", metrics=[],
                    reward_curves={}, best_code="", videos={}, feedback_history=[],
                    rollouts=str(tmp_path / "ep.npz"))
    person = SimulatedPerson(hidden, accept_success=0.9)
    assert person.rates(cp)["deadline_success"] == pytest.approx(0.3)      # the predicate is unchanged
    assert person.rates(cp)["place_success"] == pytest.approx(0.4)
    assert "marked spot" in person.feedback(cp).text
    modes = intent_failure_modes(hidden, st, {})
    assert modes["violated_deadline"].tolist() == [False] * 3 + [True] + [False] * 6
    assert modes["off_target"].sum() == 6
    st["cube_to_target"][4:, 0] = 0.0                 # every cube placed, 7 of them late
    write_npz_atomic(tmp_path / "ep.npz", st)
    assert "Finish within 5 seconds" in person.feedback(cp).text


def test_the_person_finds_the_rollouts_of_a_run_started_with_a_relative_out(tmp_path, monkeypatch):
    # the loop's episode paths are as the command gave them (relative to where it started); the
    # checkpoint names them relative to the run folder, which the person joins with run_dir
    from prism.io import write_npz_atomic
    from prism.personalize.loop import relative_to_run
    monkeypatch.chdir(tmp_path)
    run = Path("bench") / "case" / "hybrid"
    (run / "iter_003").mkdir(parents=True)
    write_npz_atomic(run / "iter_003" / "ep.npz", base_state(10))
    rollouts = relative_to_run(str(run / "iter_003" / "ep.npz"), run)
    assert rollouts == str(Path("iter_003") / "ep.npz")
    cp = Checkpoint(cycle=1, iteration=5, instruction="place it on the mark", metrics=[], reward_curves={},
                    best_code="", videos={}, feedback_history=[], run_dir=str(run), rollouts=rollouts)
    assert SimulatedPerson(Intent(goal={"kind": "place_on_pad"})).feedback(cp).accept
    outside = tmp_path.parent / "elsewhere.npz"
    assert relative_to_run(str(outside), run) == str(outside.resolve()) and relative_to_run("", run) == ""


# ------------------------------------------------------------------------------- tasks and rewards
def test_task_from_intent_metrics_failure_modes_and_termination():
    from prism.sim.vec_env import BatchedEnv
    toss = task_from_intent(compile_instruction("toss it into the cupboard but move slowly"))
    assert toss.terminate_on == "toss_success" and toss.horizon == 400      # 100 steps, stretched 4x at 0.25 m/s
    assert toss.metrics == ("success", "toss_success", "speed_limit_success")
    env = BatchedEnv(toss, 4, seed=0, threads=1, autoreset=False)
    env.reset(seed=0)
    for _ in range(toss.horizon):
        _, _, _, _, info = env.step(np.zeros((4, 7)))
        if "episode" in info:
            fm = info["episode"]["failure_modes"]
            assert "tossed" not in fm and "violated_speed_limit" in fm and "off_target" not in fm
            assert set(info["episode"]) >= {"success", "toss_success", "speed_limit_success"}
            break
    else:
        pytest.fail("no episode ended")


SUITE_INSTRUCTIONS = [
    PAPER, "toss it into the cupboard but move slowly, at most 0.6 m/s",
    "put the cube down on the left half of the table, keeping the gripper pointing down",
    "place it on the marked spot, stay away from the cupboard and finish within 5 seconds",
    "place the cube on the marked spot and keep it below 10 cm",
]


@pytest.mark.parametrize("text", SUITE_INSTRUCTIONS)
def test_offline_reward_serves_the_intent_and_passes_the_sandbox(text):
    from prism.personalize.offline_author import OfflineAuthor, spec_from_code
    from prism.personalize.sandbox import trial_run, validate_source
    from prism.personalize.types import AuthorRequest
    intent = compile_instruction(text)
    reply = OfflineAuthor().propose(AuthorRequest(instruction=text, num_candidates=2, iteration=0,
                                                  intent=intent.model_dump()))
    for cand in reply.candidates:
        assert validate_source(cand.code) == [], text
        assert trial_run(cand.code).ok, text
    spec = spec_from_code(reply.candidates[0].code)
    prims = {t.primitive for t in spec.terms}
    assert ("toss" in prims) == (intent.goal.kind == "toss_into_cupboard")
    assert spec.goal["kind"] == intent.goal.kind
    for c in intent.constraints:                    # each constraint has its term, aimed inside the threshold
        name = c.name if c.kind == "keep_out" else {"max_height": "height_max", "min_carry_height": "height_min",
                                                     "deadline": "time"}.get(c.kind, c.kind)
        t = spec.get(name)
        assert t is not None, (text, name)
        if c.kind == "speed_limit":
            assert t.params["max_speed_mps"] < c.max_speed_mps
        if c.kind == "keep_out":
            assert t.params["radius_m"] > c.radius_m


def test_paper_reward_is_unchanged_by_the_intent():
    """The paper's instruction gives the same reward terms with or without its intent."""
    from prism.personalize.offline_author import OfflineAuthor, spec_from_code
    from prism.personalize.types import AuthorRequest
    plain = OfflineAuthor().propose(AuthorRequest(instruction=PAPER, num_candidates=1, iteration=0))
    synced = OfflineAuthor().propose(AuthorRequest(instruction=PAPER, num_candidates=1, iteration=0,
                                                   intent=compile_instruction(PAPER).model_dump()))
    a, b = spec_from_code(plain.candidates[0].code), spec_from_code(synced.candidates[0].code)
    assert [(t.name, t.weight, t.params) for t in a.terms] == [(t.name, t.weight, t.params) for t in b.terms]
    body = lambda code: [ln for ln in code.splitlines() if not ln.startswith("#")]  # noqa: E731
    assert body(plain.candidates[0].code) == body(synced.candidates[0].code)


def test_public_suite_loads_and_bad_suites_are_named(tmp_path):
    from prism.bench.personalize import load_suite
    from prism.errors import ConfigError
    cases = load_suite()
    assert len(cases) >= 6 and any(c["omits"] for c in cases)
    for c in cases:
        stated = compile_instruction(c["instruction"])
        assert stated.goal.kind == c["hidden_intent"].goal.kind, c["name"]
        assert intent_conflicts(c["hidden_intent"]) == [] and intent_conflicts(stated) == [], c["name"]
    bad = tmp_path / "s.yaml"
    bad.write_text("cases:\n  - name: a\n    instruction: x\n    hidden_intent: {goal: {kind: fly}}\n")
    with pytest.raises(ConfigError, match="case 0"):
        load_suite(bad)
    bad.write_text("cases:\n  - name: a\n    instruction: x\n")
    with pytest.raises(ConfigError, match="missing 'hidden_intent'"):
        load_suite(bad)


def test_one_suite_case_end_to_end_hybrid_and_auto(tmp_path):
    """A suite case through `bench personalize` on a tiny budget: the loop sees only the instruction,
    the simulated person's feedback adds the omitted constraint to the intent, and the final policy
    is scored against the hidden intent on the loop's own final episodes."""
    from prism.bench.personalize import bench_personalize, format_table
    from prism.policies.gmm_rnn import GMMRNNConfig, GMMRNNPolicy, save_checkpoint
    from prism.sim.vec_env import OBS_DIM
    policy = tmp_path / "policy.pt"
    save_checkpoint(policy, GMMRNNPolicy(GMMRNNConfig(obs_dim=OBS_DIM, rnn_hidden=32, mlp_hidden=(32,))),
                    {"task": "PickToss"})
    tiny = {"iterations_per_cycle": 1, "cycles": 1, "candidates": 1, "candidate_steps": 256,
            "fitness_episodes": 8, "final_episodes": 8, "video_envs": 0,
            "ppo": {"num_envs": 16, "rollout_len": 16, "bptt_len": 16, "epochs": 1, "minibatches": 1,
                    "critic_warmup_iters": 0}}
    res = bench_personalize(str(policy), cases=["omitted_upright"], out=tmp_path / "bench", preset="quick",
                            progress=False, overrides=tiny)
    row = res["cases"][0]
    hyb, auto = row["hybrid"], row["auto"]
    assert hyb["stated_intent"]["constraints"] == []                    # the instruction omits it
    assert hyb["hidden_intent"]["constraints"][0]["kind"] == "upright"
    # the person watched the rollouts and said what was most wrong; the intent followed the words
    assert hyb["feedback"] and hyb["feedback"][0]["source"] == "simulated"
    assert set(hyb["rates_hidden"]) == {"success", "place_success", "upright_success"}
    assert set(hyb["rates_stated"]) == {"success", "place_success"}
    assert auto["shared_iterations"] == 1 and auto["final_intent"]["constraints"] == []
    assert hyb["episodes"] == 8 and 0.0 <= hyb["success_hidden"] <= hyb["success_stated"] <= 1.0
    assert "omitted_upright" in format_table(res) and "GFLOP/s" in format_table(res)
    again = bench_personalize(str(policy), cases=["omitted_upright"], out=tmp_path / "bench", preset="quick",
                              progress=False, overrides=tiny)     # resumable: finished cases are read back
    assert again["cases"][0]["hybrid"]["wall_s"] == hyb["wall_s"]


def test_gymnasium_personalized_id_takes_the_intent():
    import gymnasium as gym

    import prism  # noqa: F401  (registers the ids)
    env = gym.make("prism/Personalized-v0", intent="place the cube on the mark and keep it below 10 cm")
    env.reset(seed=0)
    assert env.unwrapped.task.metrics == ("success", "place_success", "max_height_success")
    vec = gym.make_vec("prism/Personalized-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       intent={"goal": {"kind": "toss_into_cupboard"}})
    assert vec.task.terminate_on == "toss_success"
    with pytest.raises(ValueError, match="needs intent"):
        gym.make("prism/Personalized-v0")


def test_a_ppo_typo_in_the_personalize_config_fails_before_training():
    from prism.personalize.loop import PersonalizeConfig, PersonalizeError
    with pytest.raises(PersonalizeError, match="num_env"):
        PersonalizeConfig(ppo={"num_env": 64})


def test_a_revised_intent_reselects_the_best_policy_from_every_one_trained(tmp_path, tiny_policy):
    """Feedback that adds a constraint re-scores every policy trained so far on its own episodes:
    the latest best (places, but tilts every cube) loses to an earlier one that kept the cube upright."""
    from prism.personalize.loop import PersonalizationLoop, PersonalizeConfig
    from prism.personalize.offline_author import OfflineAuthor
    loop = PersonalizationLoop(PersonalizeConfig(instruction="Place the cube on the marked spot", video_envs=0,
                                                 goal_input_gain=1.0, gripper_mean_gain=1.0),
                               tmp_path, tiny_policy, OfflineAuthor(), progress=False)
    assert [c.kind for c in loop.intent.constraints] == []
    history = []
    for it, (placed, tilt_deg) in enumerate([(2, 5.0), (3, 40.0), (4, 40.0)]):   # 4 episodes each
        st = base_state(4)
        st["cube_pos"][placed:, 0] += 0.2                  # the rest end off the pad
        st["cube_to_target"][:] = st["target_pos"] - st["cube_pos"]
        st["max_tilt"][:] = math.radians(tilt_deg)
        path = tmp_path / f"ep{it}.npz"
        np.savez(path, **st)
        history.append({"fitness": placed / 4, "policy": f"p{it}.pt", "code": f"# {it}", "iteration": it,
                        "candidate": 0, "metrics": {}, "term_curves": {}, "episodes": str(path)})
    loop.state["history"], loop.state["best"] = history, dict(history[-1])
    edits = loop._edit_intent("Keep the cube upright, within 15 degrees.", iteration=3)
    assert edits and [c.kind for c in loop.intent.constraints] == ["upright"]
    best = loop.state["best"]
    assert best["iteration"] == 0 and best["policy"] == "p0.pt" and best["fitness"] == 0.5
    assert best["code"] == "# 0"       # the next iteration's author revises that policy's reward


def test_a_candidate_that_raises_the_weakest_item_is_built_on_but_not_kept_as_best(tmp_path, tiny_policy):
    """Success needs every item, so it is bounded by the weakest: a candidate that lifts that bound
    (upright 40 -> 80 %) while place slips becomes the base the next iteration fine-tunes and whose
    reward it revises; the best (the result) stays the policy with the higher success."""
    from prism.personalize.loop import PersonalizationLoop, PersonalizeConfig
    from prism.personalize.offline_author import OfflineAuthor
    loop = PersonalizationLoop(PersonalizeConfig(instruction="Place the cube on the marked spot and keep it upright",
                                                 video_envs=0, goal_input_gain=1.0, gripper_mean_gain=1.0),
                               tmp_path, tiny_policy, OfflineAuthor(), progress=False)
    intent = loop.intent
    place, upright = intent.metric_names

    def entry(it, success, p, u):
        return {"fitness": success, "policy": f"p{it}.pt", "code": f"# {it}", "iteration": it, "candidate": 0,
                "metrics": {place: p, upright: u}, "term_curves": {}, "episodes": ""}
    assert loop.state["base"]["policy"] == tiny_policy
    assert loop._advance(entry(0, 0.40, 1.00, 0.40), intent) is False          # the best, and the base
    assert loop.state["best"]["policy"] == loop.state["base"]["policy"] == "p0.pt"
    assert loop._advance(entry(1, 0.35, 0.45, 0.80), intent) is True           # weakest 0.40 -> 0.45
    assert loop.state["best"]["policy"] == "p0.pt" and loop.state["base"]["policy"] == "p1.pt"
    assert loop._advance(entry(2, 0.30, 0.90, 0.42), intent) is False          # weakest 0.42 < 0.45
    assert loop.state["base"]["policy"] == "p1.pt"
    _, jobs = loop._validate([loop.author.propose(_request(loop)).candidates[0].code], tmp_path)
    assert jobs[0][1]["init_policy"] == "p1.pt"
    assert loop._advance(entry(3, 0.60, 0.70, 0.85), intent) is False          # beats the best: both move
    assert loop.state["best"]["policy"] == loop.state["base"]["policy"] == "p3.pt"


def _request(loop):
    from prism.personalize.types import AuthorRequest
    return AuthorRequest(instruction=loop.cfg.instruction, num_candidates=1, iteration=0, intent=loop.state["intent"])


def test_a_speed_limit_is_the_controllers_too():
    """An intent's speed limit caps the TCP target's step in the env, so saturated actions (the
    refined policy's) move the gripper no faster than the limit; without one the env is unchanged."""
    from prism.sim.vec_env import BatchedEnv
    slow = task_from_intent(compile_instruction("Toss the cube into the cupboard, at most 0.4 m/s"))
    assert slow.max_tcp_speed == pytest.approx(0.4)
    assert task_from_intent(compile_instruction("Toss the cube into the cupboard")).max_tcp_speed is None
    speeds = {}
    for name, task in (("limited", slow), ("free", "PickToss")):
        env = BatchedEnv(task, num_envs=16, seed=0)
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        top = 0.0
        for t in range(25):
            a = np.sign(rng.standard_normal((16, env.action_space.shape[-1])))
            env.step(a)
            top = max(top, float(env.state["eef_speed"].max()))
        speeds[name] = top
    assert speeds["limited"] <= 0.4 < speeds["free"]


def test_a_speed_limit_gives_the_task_the_time_it_takes():
    """Under a speed limit a motion takes up to full speed / limit times as long (1 m/s: 0.05 m per
    step at 20 Hz), so the episode is that much longer, at most MAX_SLOWDOWN times; the env ends it
    there, not at the task's own horizon, and the reward code sees the longer one."""
    from prism.intent.task import MAX_SLOWDOWN
    from prism.sim.vec_env import BatchedEnv
    place = task_from_intent(compile_instruction("Place the cube on the marked spot"))
    slow = task_from_intent(compile_instruction("Place the cube on the marked spot without moving faster than 0.3 m/s"))
    toss = task_from_intent(compile_instruction("Toss the cube into the cupboard, at most 0.6 m/s"))
    crawl = task_from_intent(compile_instruction("Place the cube on the marked spot, at most 0.05 m/s"))
    assert place.horizon == 120 and slow.horizon == 400 and toss.horizon == 167
    assert crawl.horizon == int(MAX_SLOWDOWN * 120)
    assert task_from_intent(compile_instruction("Place the cube on the marked spot, at most 3 m/s")).horizon == 120
    env = BatchedEnv(slow, num_envs=2, seed=0)
    env.reset(seed=0)
    steps = 0
    while True:
        _, _, term, trunc, _ = env.step(np.zeros((2, env.action_space.shape[-1])))
        steps += 1
        if steps == 1:
            assert env.state["horizon"][0] == 400
        if (term | trunc).any():
            break
    assert steps == 400 and trunc.all() and not term.any()
    notes = intent_notes(compile_instruction("Place the cube on the marked spot, at most 0.3 m/s, within 10 seconds"))
    assert any("20 s instead of 6 s" in n for n in notes), notes
    assert not any("never binds" in n for n in notes), notes          # 10 s binds in a 20 s episode
    assert any("may not fit" in n for n in intent_notes(crawl.intent))
    # at 0.25 m/s the stretch is exactly the 4x slowdown: the episode fits the slower arm
    at_cap = intent_notes(compile_instruction("Place the cube on the marked spot, at most 0.25 m/s"))
    assert any("20 s instead of 6 s" not in n and "24 s instead of 6 s" in n for n in at_cap)
    assert not any("may not fit" in n for n in at_cap), at_cap


def test_a_complaint_about_the_drop_is_about_the_release_not_the_carry():
    start = compile_instruction("Place the cube on the marked spot and put it down gently")
    new, edits, _ = edit_intent(start, "It drops the cube from too high", 2)
    assert new.get("max_height") is None, new.constraints
    drop = new.get("gentle_release").max_drop_height_m
    assert drop == pytest.approx(0.02 * 0.67)
    assert ("tightened", "gentle_release.max_drop_height_m") in [(e.change, e.item) for e in edits]
    # the carry's height is still the carry's
    new, _, _ = edit_intent(start, "It's lifting the cube too high, keep it under 6 cm", 2)
    assert new.get("max_height").max_height_m == pytest.approx(0.06)
    assert new.get("gentle_release").max_drop_height_m == pytest.approx(0.02)


@pytest.mark.parametrize("sentence,item", [
    ("Don't go so high", "max_height"),
    ("It's almost there, just be a bit more careful when letting go", "gentle_release"),   # not a relaxation
    ("Push it to the mark instead", "max_height"),
])
def test_feedback_that_asks_for_a_constraint_adds_it(sentence, item):
    new, edits, _ = edit_intent(compile_instruction("Place the cube on the marked spot"), sentence, 1)
    assert ("added", item) in [(e.change, e.item) for e in edits], (sentence, new.constraints)


def test_a_negated_too_is_moderation_in_an_instruction_and_a_complaint_in_feedback():
    """"not too fast" in an instruction is the plain limit; "don't go too fast", said after watching
    the robot, still says it went too fast, so an existing limit is tightened."""
    start = compile_instruction("Place the cube on the marked spot slowly, below 10 cm")
    assert start.get("speed_limit").max_speed_mps == pytest.approx(0.25)
    new, edits, _ = edit_intent(start, "Don't go too fast", 1)
    assert new.get("speed_limit").max_speed_mps == pytest.approx(0.25 * 0.67)
    assert ("tightened", "speed_limit") in [(e.change, e.item) for e in edits]
    new, _, _ = edit_intent(start, "Not too high please", 1)
    assert new.get("max_height").max_height_m == pytest.approx(0.10 * 0.67)


@pytest.mark.parametrize("sentence,change,item,after", [
    ("You can go a bit faster", "relaxed", "speed_limit", 0.25 * 1.5 ** 0.5),
    ("Good, but it should be quicker", "relaxed", "speed_limit", 0.25 * 1.5),
    ("Forget about the speed", "removed", "speed_limit", None),
    ("Speed doesn't matter anymore", "removed", "speed_limit", None),
    # "so much" complains about the height; it is not "don't lift it at all"
    ("Don't lift it so much", "tightened", "max_height", 0.10 * 0.67),
    ("It got too close to the cupboard", "added", "keep_out_cupboard", 0.15),
    ("Stay further from the cupboard", "added", "keep_out_cupboard", 0.15),
    # the bound in the clause after the one about letting go is the release's
    ("It drops it from 5 cm, keep it under 1 cm", "added", "gentle_release", None),
    ("It's still a bit fast", "tightened", "speed_limit", None),
    ("Much too slow", "relaxed", "speed_limit", 0.25 * 1.5 ** 2),      # "much": the strong step
    ("Height limit is too strict, 20 cm is fine", "relaxed", "max_height", 0.20),
    ("Doesnt need to be upright honestly", "removed", "upright", None),
    ("Forget the speed limit", "removed", "speed_limit", None),
])
def test_feedback_sentences_people_say_edit_the_constraint_they_name(sentence, change, item, after):
    start = compile_instruction("Place the cube on the marked spot slowly and keep it upright, below 10 cm")
    new, edits, _ = edit_intent(start, sentence, 1)
    assert (change, item) in [(e.change, e.item) for e in edits], (sentence, edits)
    if after is not None:
        assert new.get(item).threshold == pytest.approx(after), (sentence, new.get(item))
    if item == "gentle_release":
        assert new.get("gentle_release").max_drop_height_m == pytest.approx(0.01)
        assert new.get("max_height").max_height_m == pytest.approx(0.10)      # the carry's cap is untouched


@pytest.mark.parametrize("text", [
    "Move the cube to the pad at a speed of at least 0.5 m/s",          # a minimum speed
    "Take at least 10 seconds to place the cube on the pad",            # a minimum time
    "Put the cube in the right half of the table but avoid the pad",
    "Stay close to the cupboard while placing the cube on the pad",
    "Shake the cube a few times and then set it on the pad",
    "Place the cube in the centre of the table",
    "Put the cube on the left edge of the pad",
    "Put the cube next to the pad",
    "Pick up the cube and just hold it",                                 # no destination said
    "Put the cube on the pad, then move it to the left half of the table",   # two destinations
    "Place the cube on the pad with the gripper pointing straight up",
    "Tilt the cube to 45 degrees while carrying it to the pad",
])
def test_requests_nothing_can_reward_are_reported_not_read_as_the_nearest_term(text):
    intent = compile_instruction(text)
    assert intent.unmapped, (text, intent)
    got = {c.name: c.threshold for c in intent.constraints}
    assert "speed_limit" not in got and "deadline" not in got and "upright" not in got and \
        "gripper_down" not in got, (text, got)
    if "left edge" in text:
        assert intent.goal.kind == "place_on_pad"         # a spot of the pad, not the left half


def test_negated_bounds_of_an_or_list_are_still_limits():
    intent = compile_instruction("Don't lift the cube above 10 cm or move it faster than 0.2 m/s when placing it on the pad")
    assert {c.name: c.threshold for c in intent.constraints} == {"max_height": pytest.approx(0.1),
                                                                  "speed_limit": pytest.approx(0.2)}
    assert not intent.unmapped


def test_typos_are_read_as_the_words_they_stand_for_and_said():
    # one edit from one word of the vocabulary, and not English: read as that word, and noted
    intent = compile_instruction("put teh cube on the rihgt side of the tabel, slowley")
    assert intent.goal.kind == "place_in_region" and intent.goal.region == "right"
    assert {c.name: c.threshold for c in intent.constraints} == {"speed_limit": pytest.approx(0.25)}
    assert not intent.unmapped
    assert "read as typos: 'teh' as 'the', 'rihgt' as 'right', 'tabel' as 'table', 'slowley' as 'slowly'" \
        in [f"{n}" for n in intent_notes(intent)]
    assert compile_instruction("Put the cube into the cupbord, and go no faster than 1 m/s").goal.kind == \
        "toss_into_cupboard"
    # English words stay what they are ("closer" is one letter from "closet", a cupboard word); of
    # readings that differ (gentle, gently, gentler) the far more common one is taken, and a word
    # whose readings are as common as each other is left and reported
    from prism.personalize.spelling import correction
    assert correction("closer") is None and correction("last") is None and correction("form") is None
    assert correction("gentley") == "gentle" and correction("carefull") == "careful"
    assert correction("cubbord") == "cupboard"          # two edits from a long word
    assert {c.name for c in compile_instruction("Place the cube on the pad gentley").constraints} == {"gentle_release"}


def test_stay_off_it_names_the_region_said_before():
    start = compile_instruction("Place the cube on the marked spot")
    for sentence, region in [("it went over the right half, stay off it", "right"),
                             ("it swung past the left side; keep off it", "left"),
                             ("the cube hit the cupboard. stay away from it!", "cupboard")]:
        new, edits, _ = edit_intent(start, sentence, 1)
        assert ("added", f"keep_out_{region}") in [(e.change, e.item) for e in edits], sentence
    new, _, _ = edit_intent(start, "don't tip it, avoid it", 1)      # no region said: "it" is the cube
    assert [c.name for c in new.constraints] == ["upright"]


@pytest.mark.parametrize("sentence,expected", [
    ("Gripper orientation doesn't matter", {("removed", "gripper_down")}),
    ("It's fine if the gripper angles a little", {("relaxed", "gripper_down")}),
    ("the grpper is not pointing down enough", {("tightened", "gripper_down")}),
    ("Set it down more gently and keep the gripper straighter", {("added", "gentle_release"),
                                                                   ("tightened", "gripper_down")}),
    ("Placement needs to be within 1 cm", set()),     # a region goal has no tolerance
    ("The gripper keeps twisting sideways, keep it pointing down", {("tightened", "gripper_down")}),
])
def test_feedback_on_the_gripper_of_a_region_placement(sentence, expected):
    start = compile_instruction("Put the cube down on the left half of the table, keeping the gripper pointing down")
    _, edits, _ = edit_intent(start, sentence, 1)
    assert {(e.change, e.item) for e in edits} == expected, sentence


def test_feedback_on_a_toss_with_a_speed_limit():
    start = compile_instruction("Toss the cube into the cupboard, but move slowly, at most 0.6 m/s")
    new, edits, _ = edit_intent(start, "Great toss but it's still a bit fast", 1)     # praise is no complaint
    assert [(e.change, e.item) for e in edits] == [("tightened", "speed_limit")]
    new, edits, _ = edit_intent(start, "It takes too long, be faster", 1)      # one relaxation, not two
    assert [(e.change, e.item) for e in edits] == [("relaxed", "speed_limit")]
    assert new.get("speed_limit").max_speed_mps == pytest.approx(0.6 * 1.5)
    new, edits, _ = edit_intent(start, "Takes forever, finish within 10 seconds", 1)   # the deadline said
    assert [(e.change, e.item) for e in edits] == [("added", "deadline")]
    start = compile_instruction("Place the cube on the marked spot")
    new, edits, _ = edit_intent(start, "Placement needs to be within 1 cm", 1)
    assert new.goal.tolerance_m == pytest.approx(0.01)


def test_tilting_the_gripper_is_about_the_gripper():
    start = compile_instruction("Put the cube on the left half of the table, keeping the gripper pointing down")
    new, edits, _ = edit_intent(start, "It's fine to tilt the gripper", 1)
    assert ("relaxed", "gripper_down") in [(e.change, e.item) for e in edits]
    assert new.get("upright") is None


def test_a_wider_berth_from_the_cupboard_widens_the_keep_out():
    start = compile_instruction("Place the cube on the marked spot and stay away from the cupboard")
    new, edits, _ = edit_intent(start, "Stay further from the cupboard", 1)
    assert new.get("keep_out_cupboard").radius_m == pytest.approx(0.15 * 1.5)
    assert ("tightened", "keep_out_cupboard") in [(e.change, e.item) for e in edits]
