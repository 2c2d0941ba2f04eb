"""Reading what people say in words the vocabulary's plain forms miss: number forms, idioms for each
constraint, and feedback that changes the goal, corrects a number or describes without asking."""
from __future__ import annotations

import pytest

from prism.errors import InstructionError
from prism.intent import compile_instruction, edit_intent


def read(text: str) -> tuple[str, dict]:
    intent = compile_instruction(text)
    goal = intent.goal.region if intent.goal.kind == "place_in_region" else intent.goal.kind
    return goal, {c.name: c.threshold for c in intent.constraints if c.kind != "no_toss"}


def assert_reads(text: str, goal: str, constraints) -> None:
    """``text`` compiles to ``goal`` and exactly ``constraints`` (names, or names and thresholds),
    with nothing reported as not understood but typos."""
    got_goal, got = read(text)
    assert got_goal == goal, (text, got_goal)
    assert set(got) == set(constraints), (text, got)
    if isinstance(constraints, dict):
        for name, value in constraints.items():
            assert got[name] == pytest.approx(value, rel=1e-3), (text, name, got)
    assert not [u for u in compile_instruction(text).unmapped if "read as typos" not in u], text


def assert_edits(base: str, sentence: str, expected: set, item: str | None = None, after: float | None = None):
    """``sentence`` said of ``base`` makes exactly the ``expected`` (change, item) edits."""
    new, edits, _ = edit_intent(compile_instruction(base), sentence, 1)
    assert {(e.change, e.item) for e in edits} == expected, (sentence, edits)
    if after is not None:
        assert new.get(item).threshold == pytest.approx(after), (sentence, new.get(item))
    return new


@pytest.mark.parametrize("text,name,value", [
    ("Place the cube on the pad and don't exceed half a metre a second", "speed_limit", 0.5),
    ("You've got two and a half seconds to put the cube on the marked spot", "deadline", 2.5),
    ("Put it on the pad in Two and a half seconds", "deadline", 2.5),
    ("Place it on the pad in a minute and a half", "deadline", 90.0),
    ("Cap the gripper's speed at 1.5e-1 m/s while you put the cube on the marked spot", "speed_limit", 0.15),
    ("Get the cube into the cupboard - approx. 20 secs max", "deadline", 20.0),
    ("Keep the cube under a tenth of a metre off the table while you put it on the marked spot", "max_height", 0.1),
])
def test_number_forms_are_read_as_the_number_they_say(text, name, value):
    _, got = read(text)
    assert got.get(name) == pytest.approx(value), (text, got)
    assert not compile_instruction(text).unmapped, text


def test_a_number_outside_the_schema_is_a_clear_error_not_a_validation_traceback():
    with pytest.raises(InstructionError, match="out of range") as err:
        compile_instruction("Put the cube on the pad, within half a metre of the mark")
    assert "tolerance_m" in str(err.value)


@pytest.mark.parametrize("text,goal,constraints", [
    ("Skim low over the table as you bring the cube to the pad", "place_on_pad", {"max_height"}),
    ("Place the cube on the right-hand half with a ceiling of 150 millimetres on its height", "right",
     {"max_height": 0.15}),
    ("Don't ever let the cube climb past 0.12 metres; place it on the pad", "place_on_pad", {"max_height": 0.12}),
    ("Put the cube onto the near half of the table, hoisting it at least 0.15 m during the carry", "front",
     {"min_carry_height": 0.15}),
    ("Raise the cube well up off the table while carrying it, then leave it on the pad", "place_on_pad",
     {"min_carry_height"}),
    ("Give the cupboard a wide berth while you place the cube on the pad", "place_on_pad", {"keep_out_cupboard"}),
    ("Put the cube on the pad; everything beyond 30 cm to the right is a no-go zone", "place_on_pad",
     {"keep_out_right": 0.3}),
    ("Set the cube on the pad and keep a 12 cm buffer between everything and the cupboard", "place_on_pad",
     {"keep_out_cupboard": 0.12}),
    ("Set it down on the pad like it's made of glass", "place_on_pad", {"gentle_release"}),
    ("Stuff the cube into the cupboard with the jaws pointing at the floor the entire time", "toss_into_cupboard",
     {"gripper_down"}),
    ("Leave the cube on the far half, moving at a crawl and skimming low over the table", "back",
     {"speed_limit", "max_height"}),
    ("Set the cube down on the half of the table nearest the robot", "front", set()),
    ("Move the block over to the far half of the table, away from the robot", "back", set()),
    # "at no point" is never; its "point" is not the gripper pointing
    ("Put the cube on the front half. At no point should the gripper or the cube come within 10 cm of the "
     "cupboard", "front", {"keep_out_cupboard": 0.1}),
    # "drop it off" delivers; it asks nothing of the release
    ("Don't stray more than 20 cm to the left while you drop the cube off on the front half", "front",
     {"keep_out_left": 0.2}),
    # a bound with nothing of its own to bound belongs to the clause before it
    ("Set the cube down on the marked spot; release it no more than 1 cm above the table and slower than 5 cm/s",
     "place_on_pad", {"gentle_release": 0.05}),
    # "don't let it go over 40 cm" is about height, not letting go
    ("i need the cube in the cupboard asap but at most 10 secs and dont let it go over 40cm", "toss_into_cupboard",
     {"deadline": 10.0, "max_height": 0.4}),
    ("Take it nice and slow as you set the cube on the pad", "place_on_pad", {"speed_limit"}),
])
def test_idioms_read_as_the_constraint_they_name(text, goal, constraints):
    assert_reads(text, goal, constraints)


def test_holding_on_is_reported_not_read_as_a_placement():
    intent = compile_instruction("Move the cube over the pad and keep holding it there - don't let go of it.")
    assert any("holding on to the cube" in u for u in intent.unmapped), intent.unmapped
    # a release bounded, not refused, is no request to hold on
    assert not compile_instruction("Place it on the pad and don't let go of it from above 2 cm").unmapped


PLACE = "Place the cube on the marked spot, keep it upright, move slowly and keep it below 10 cm"
TOSS = "Toss the cube into the cupboard, but move slowly, at most 0.6 m/s"
REGION = "Put the cube down on the left half of the table, keeping the gripper pointing down"


@pytest.mark.parametrize("base,sentence,expected,goal", [
    (PLACE, "Actually, just toss it into the cupboard instead", {("set", "goal")}, "toss_into_cupboard"),
    (TOSS, "Actually, just put it down on the left half of the table instead", {("set", "goal")}, "left"),
    (REGION, "Oops, I meant the right half, not the left", {("set", "goal")}, "right"),
    # what happened is no new goal, whatever its words
    (PLACE, "It ended up on the right half instead", set(), "place_on_pad"),
    (REGION, "It went over the right half, stay off it", {("added", "keep_out_right")}, "left"),
])
def test_feedback_that_changes_the_goal_says_so(base, sentence, expected, goal):
    new = assert_edits(base, sentence, expected)
    assert (new.goal.region if new.goal.kind == "place_in_region" else new.goal.kind) == goal


def test_a_switch_to_a_toss_drops_what_forbade_tossing():
    start = compile_instruction("Place the cube gently on the pad")
    new, edits, _ = edit_intent(start, "Actually, throw it into the cupboard instead", 1)
    assert new.goal.kind == "toss_into_cupboard"
    assert new.get("gentle_release") is None and ("removed", "gentle_release") in [(e.change, e.item) for e in edits]


@pytest.mark.parametrize("base,sentence,expected,item,after", [
    (PLACE, "No, I said 8 cm, not 10", {("tightened", "max_height")}, "max_height", 0.08),
    (TOSS, "I said 0.4, not 0.6", {("tightened", "speed_limit")}, "speed_limit", 0.4),
    (REGION, "I said pointing down; 20 degrees off is too much, 10 at most", {("tightened", "gripper_down")},
     "gripper_down", 10.0),
    (PLACE, "Hmm, the cube went up above my 10 cm line again", {("tightened", "max_height")}, "max_height", None),
    (PLACE, "Tilting a little is okay, it doesn't have to be perfectly vertical", {("relaxed", "upright")},
     "upright", None),
    (REGION, "It doesn't need to point perfectly straight down, 30 degrees off is fine",
     {("relaxed", "gripper_down")}, "gripper_down", 30.0),
    (PLACE, "Forget the height thing, lift it as high as you need", {("removed", "max_height")}, None, None),
    (TOSS, "Go as fast as you want, but don't lift it higher than 30 cm",
     {("removed", "speed_limit"), ("added", "max_height")}, None, None),
    (TOSS, "A speed limit is pointless for a throw, drop it", {("removed", "speed_limit")}, None, None),
    (REGION, "Don't bother with the gripper orientation anymore", {("removed", "gripper_down")}, None, None),
    (TOSS, "It keeps falling short of the cupboard, let it swing harder", {("relaxed", "speed_limit")},
     "speed_limit", 0.9),
    (TOSS, "It clipped the left edge of the table while winding up, keep it off the left side",
     {("added", "keep_out_left")}, None, None),
    (TOSS, "The gripper flips sideways mid-swing, keep it pointing down", {("added", "gripper_down")}, None, None),
    # what it did, said and accepted: nothing to change
    (TOSS, "Same speed as before is fine, it looked good", set(), None, None),
    (REGION, "It went a bit slowly, but that's fine by me", set(), None, None),
])
def test_feedback_corrections_permissions_and_descriptions(base, sentence, expected, item, after):
    assert_edits(base, sentence, expected, item, after)


@pytest.mark.parametrize("text,goal,constraints", [
    ("pad, tol 2cm, v<0.3 m/s, tilt<10deg", "place_on_pad",
     {"speed_limit": 0.3, "upright": 10.0}),
    ("goal: left half; max height: 12 cm; deadline: 6 s", "left", {"max_height": 0.12, "deadline": 6.0}),
    ("toss -> cupboard, dl 4 s", "toss_into_cupboard", {"deadline": 4.0}),
    ("back half; lift ≥ 8 cm; ht ≤ 20 cm", "back", {"min_carry_height": 0.08, "max_height": 0.2}),
    ("front half | EE down ≤10° | ht ≤ 15 cm | dl 20 s", "front",
     {"gripper_down": 10.0, "max_height": 0.15, "deadline": 20.0}),
    ("near half; carry ht min 3 in; no cupboard", "front", {"min_carry_height": 0.0762, "keep_out_cupboard": 0.15}),
    ("place L half, vel ≤ 0.5 mph", "left", {"speed_limit": 0.5 * 0.44704}),
    ("1) pick cube\n2) place on far half\n3) keep under 10 cm", "back", {"max_height": 0.1}),
    ("goal=place_in_region region=front; max_height_m=0.08", "front", {"max_height": 0.08}),
    ("pad; release from ≤ 5 mm, release vel ≤ 0.03 m/s", "place_on_pad", {"gentle_release": 0.03}),
    ("toss into cupboard; carry ≥ 15 cm before release", "toss_into_cupboard", {"min_carry_height": 0.15}),
])
def test_a_terse_spec_reads_like_the_sentence_it_stands_for(text, goal, constraints):
    assert_reads(text, goal, constraints)


def test_spec_shorthand_keeps_its_units_apart():
    assert read("pad ±1 in, EE down")[1] == {"gripper_down": 20.0}
    assert compile_instruction("pad ±1 in, EE down").goal.tolerance_m == pytest.approx(0.0254)
    # an acceleration is no speed, nor a height: reported
    intent = compile_instruction("toss into cupboard, accel < 2 m/s^2")
    assert not [c for c in intent.constraints if c.kind != "no_toss"] and intent.unmapped
    # "for 3 s" is how long, not a deadline; holding above the pad is no placement
    intent = compile_instruction("hold cube 20 cm above pad for 3 s")
    assert intent.get("deadline") is None and intent.unmapped


D = "Place the cube on the pad within 2 cm, lifting it at least 12 cm on the way"
E = "Put the cube on the right half of the table within 8 seconds, staying out of the cupboard"
F = "Place the cube on the marked spot gently, never faster than 0.3 m/s"


@pytest.mark.parametrize("base,sentence,expected,item,after", [
    (D, "Still not lifting it high enough", {("tightened", "min_carry_height")}, None, None),
    (D, "Forget about how high it lifts it", {("removed", "min_carry_height")}, None, None),
    (D, "It should land within half an inch of the pad centre", {("tightened", "goal")}, None, None),
    (D, "Within three centimetres is close enough for me", {("relaxed", "goal")}, None, None),
    (D, "You don't need to worry about the cupboard", set(), None, None),
    (D, "it shouldn't be so sloppy about where it lands, ten millimetres at most", {("tightened", "goal")},
     None, None),
    (E, "Maybe it can get a bit closer to the cupboard, ten centimetres is fine",
     {("relaxed", "keep_out_cupboard")}, "keep_out_cupboard", 0.10),
    (E, "Don't worry about the cupboard any more", {("removed", "keep_out_cupboard")}, None, None),
    (E, "Give it a couple more seconds, it's rushing", {("relaxed", "deadline")}, "deadline", 10.0),
    (E, "It's hurrying way too much; a full minute would be fine", {("relaxed", "deadline")}, "deadline", 60.0),
    (E, "It shouldn't be so slow, finish a couple of seconds sooner", {("tightened", "deadline")}, "deadline", 6.0),
    (E, "Actually, I'd rather have it on the left half", {("set", "goal")}, None, None),
    (E, "Put it in the cupboard instead, so forget the stay-out rule",
     {("set", "goal"), ("removed", "keep_out_cupboard")}, None, None),
    (E, "Don't worry about the time limit, but keep it below twenty centimetres",
     {("removed", "deadline"), ("added", "max_height")}, None, None),
    (F, "It's still dropping the cube onto the spot", {("tightened", "gentle_release")}, None, None),
    (F, "You can just drop it, I don't care how it lands", {("removed", "gentle_release")}, None, None),
    (F, "Forget the gentle release and the speed limit, I just want it on the spot",
     {("removed", "gentle_release"), ("removed", "speed_limit")}, None, None),
])
def test_feedback_in_the_words_people_use_while_watching(base, sentence, expected, item, after):
    assert_edits(base, sentence, expected, item, after)


@pytest.mark.parametrize("text,goal,constraints", [
    # a number before the quantity it bounds, hyphenated or not
    ("Put the cube on the left half of the table with a 10 cm height cap, a 0.3 m/s speed limit and a 5-second "
     "deadline", "left", {"max_height": 0.1, "speed_limit": 0.3, "deadline": 5.0}),
    ("With a 3-cm tolerance, a 12-cm height cap and a 12-second deadline, place the cube on the pad", "place_on_pad",
     {"max_height": 0.12, "deadline": 12.0}),
    ("Put the cube on the pad, 2 cm tolerance, 10 cm max height, 0.2 m/s max speed, 10 degree max tilt",
     "place_on_pad", {"max_height": 0.1, "speed_limit": 0.2, "upright": 10.0}),
    ("Place the cube on the pad: lift it to at least 10 cm, cap its height at 15 cm, keep its tilt under 5 degrees",
     "place_on_pad", {"min_carry_height": 0.1, "max_height": 0.15, "upright": 5.0}),
    ("Place the cube within 4 cm of the pad in under 7 s, staying out of a 12 cm zone around the cupboard",
     "place_on_pad", {"deadline": 7.0, "keep_out_cupboard": 0.12}),
    # every mention of a side is read: the goal's half and the bound on the same side
    ("Put the cube on the right half of the table without ever going more than 35 cm to the right", "right",
     {"keep_out_right": 0.35}),
    ("Put the cube on the pad within 8 s and within 2 cm; speed no more than 0.6 m/s; height no more than 25 cm",
     "place_on_pad", {"deadline": 8.0, "speed_limit": 0.6, "max_height": 0.25}),
    # the scene's things by other names
    ("Put the block on the green square.", "place_on_pad", {}),
    ("Place the die on the sticker, within 1 cm of its centre.", "place_on_pad", {}),
    ("Flick the wooden cube into the crate, but keep the arm slower than 1 m/s.", "toss_into_cupboard",
     {"speed_limit": 1.0}),
    ("Put the block on the landing spot, keep the robot slower than 0.3 m/s, and keep the block below 8 cm.",
     "place_on_pad", {"speed_limit": 0.3, "max_height": 0.08}),
    ("Move the brick to the half by the robot.", "front", {}),
    ("Using the claw, set the block on the X without tipping it over.", "place_on_pad", {"upright": 15.0}),
])
def test_dense_numbers_and_other_names_for_the_scene(text, goal, constraints):
    assert_reads(text, goal, constraints)


def test_things_not_in_the_scene_and_the_persons_own_left_are_reported():
    for text in ("Move the red block into the cupboard", "Set the die down on the side of the table nearest me",
                 "Put the brick on the green square and turn it 45 degrees about the vertical axis"):
        intent = compile_instruction(text)
        assert intent.unmapped, text
        assert intent.get("upright") is None, text


@pytest.mark.parametrize("text,goal,constraints", [
    ("Not the left half but the right half: that's where the cube should end up.", "right", {}),
    ("Put the cube on the back half, not the front half.", "back", {}),
    ("Don't place the cube; toss it into the cupboard.", "toss_into_cupboard", {}),
    ("Anywhere on the table except the right half is fine for the cube.", "left", {}),
    ("Apart from keeping the gripper under 0.15 m/s, there are no rules: put the cube on the left half.", "left",
     {"speed_limit": 0.15}),
    ("Place the cube on the pad; I don't mind if it tilts, but I do mind if it goes above 12 cm.", "place_on_pad",
     {"max_height": 0.12}),
    ("Fast or slow, either is fine; just toss the cube into the cupboard.", "toss_into_cupboard", {}),
    ("No need for the gripper to point down; just don't let the cube tilt past 30 degrees on its way to the right "
     "half.", "right", {"upright": 30.0}),
    ("Never let the cube tilt more than 10 degrees, and keep the gripper and the cube at least 10 cm from the "
     "cupboard, while you put it on the right half.", "right", {"upright": 10.0, "keep_out_cupboard": 0.1}),
    ("Put the cube within 2 cm of the pad's centre, not just roughly on it.", "place_on_pad", {}),
])
def test_scope_and_contrast(text, goal, constraints):
    assert_reads(text, goal, constraints)


@pytest.mark.parametrize("text", [
    "Put the cube on the pad below 15 cm, and if you drop it, pick it up again.",
    "Toss the cube into the cupboard; if you miss, put it on the pad instead.",
    "Place the cube on the pad, either below 10 cm or slower than 0.1 m/s, whichever you prefer.",
])
def test_conditions_and_choices_are_reported_and_bind_nothing(text):
    intent = compile_instruction(text)
    assert intent.unmapped, text
    assert intent.get("speed_limit") is None and intent.get("gentle_release") is None, text


@pytest.mark.parametrize("base,sentence,expected", [
    (PLACE, "The cube ended up tilted on the pad", {("tightened", "upright")}),
    (PLACE, "Could it go twice as fast?", {("relaxed", "speed_limit")}),
    (PLACE, "It can carry it up to twice as high if that helps", {("relaxed", "max_height")}),
    (TOSS, "Instead of throwing it, could it just set it down on the marked spot?", {("set", "goal")}),
    (TOSS, "Could it be done within 5 seconds?", {("added", "deadline")}),
    (REGION, "It's a bit slow", set()),
    (REGION, "Could it avoid reaching out over the right side of the table?", {("added", "keep_out_right")}),
    (REGION, "The gripper can point any way it likes", {("removed", "gripper_down")}),
    (D, "It barely clears the table on the way over", {("tightened", "min_carry_height")}),
    (D, "Could it lift it 5 cm higher than now?", {("tightened", "min_carry_height")}),
    (D, "Within 4 cm of the centre would be fine", {("relaxed", "goal")}),
    (D, "It doesn't need to lift it that high, 8 cm is plenty", {("relaxed", "min_carry_height")}),
    (E, "Why does it take so long?", {("tightened", "deadline")}),
    (E, "It can take twice as long, there's no hurry", {("relaxed", "deadline")}),
    (E, "It brushed the cupboard and took ages to finish", {("tightened", "deadline"), ("tightened", "keep_out_cupboard")}),
    (F, "Half that speed would make me more comfortable", {("tightened", "speed_limit")}),
    (F, "I'm not bothered about the speed anymore", {("removed", "speed_limit")}),
    (PLACE, "It dips too low and scrapes the table, carry it at least 3 cm up", {("added", "min_carry_height")}),
])
def test_questions_comparisons_and_what_was_seen(base, sentence, expected):
    assert_edits(base, sentence, expected)


@pytest.mark.parametrize("text,goal,constraints", [
    ("it should placed on the pad w/o going higher than 10cm", "place_on_pad", {"max_height": 0.1}),
    ("can u move cube 2 left half pls", "left", {}),
    ("cupboard pls", "toss_into_cupboard", {}),
    ("cube 2 cupboard w/ gripper facing down max 30 deg", "toss_into_cupboard", {"gripper_down": 30.0}),
    ("cube to pad, not higher 5 cm, not faster 0.1 m/s", "place_on_pad", {"max_height": 0.05, "speed_limit": 0.1}),
    ("put cube on pad, tilt not more 10 degree", "place_on_pad", {"upright": 10.0}),
    ("put cube at pad and keep under 100 mm high", "place_on_pad", {"max_height": 0.1}),
    ("put cube on pad, stay max 12cm high, finish in 20s", "place_on_pad", {"max_height": 0.12, "deadline": 20.0}),
    ("the cube in the cupboard you throw", "toss_into_cupboard", {}),
    ("put cube on the side of tabel near to robot pls", "front", {}),
    ("put on pad and dont let it fall from more 1 cm", "place_on_pad", {"gentle_release": 0.1}),
])
def test_hurried_and_non_native_english(text, goal, constraints):
    assert_reads(text, goal, constraints)
    if "fall from" in text:
        assert compile_instruction(text).get("gentle_release").max_drop_height_m == pytest.approx(0.01)


def test_feedback_with_a_number_out_of_range_is_reported_not_raised():
    start = compile_instruction("Place the cube on the marked spot")
    for sentence, field in (("keep it under 3 metres", "max_height_m"), ("stay 2 m from the cupboard", "radius_m"),
                            ("finish within 2000 seconds", "deadline_s")):
        new, edits, unused = edit_intent(start, sentence, 1)
        assert edits == [] and new.constraints == start.constraints, sentence
        assert len(unused) == 1 and f"{field}=" in unused[0] and "out of range" in unused[0], unused


@pytest.mark.parametrize("text,goal,constraints", [
    ("The cube should be thrown into the cupboard.", "toss_into_cupboard", {}),
    ("Final position: the back half. Max height for this task: 12 cm.", "back", {"max_height": 0.12}),
    ("It belongs on the right half. Tilting beyond 15 degrees is not allowed.", "right", {"upright": 15.0}),
    ("The cube's destination is the cupboard; it is to be tossed in.", "toss_into_cupboard", {}),
    ("The half nearest the robot is where the cube must be left.", "front", {}),
    ("Its destination is the back half. The cube must not tip over at any point.", "back", {"upright": 15.0}),
    ("Success means the cube is in the cupboard. There's a 10-second time limit.", "toss_into_cupboard",
     {"deadline": 10.0}),
    ("The cube should end up in the cupboard. The gripper must stay pointed down, no more than 25 degrees off "
     "vertical.", "toss_into_cupboard", {"gripper_down": 25.0}),
])
def test_the_goal_as_a_state_and_rules_as_facts(text, goal, constraints):
    assert_reads(text, goal, constraints)


@pytest.mark.parametrize("base,sentence,expected", [
    (PLACE, "Nice work overall. The speed is fine now; what bothers me is the height. In the third video it went "
            "way up, well over the 10 cm I asked for, so keep it lower.", {("tightened", "max_height")}),
    (PLACE, "The placement is a bit sloppy; I'd like the cube within 1 cm of the centre of the spot. Maybe it could "
            "also move faster... actually no, keep the speed where it is.", {("tightened", "goal")}),
    (TOSS, "Could you go a bit slower, say 0.4 m/s? Hmm, scratch that, 0.6 is fine as it is. What I really want is "
           "the cube lifted at least 15 cm before it's thrown.", {("added", "min_carry_height")}),
    (TOSS, "But in the second video the arm whipped around much faster than 0.6 m/s, which is exactly what I asked it "
           "not to do. Please stick to the limit.", {("tightened", "speed_limit")}),
    (TOSS, "Honestly, the speed rule is hurting the throws. Drop the speed limit altogether.", {("removed", "speed_limit")}),
    (TOSS, "The throws look great. I've changed my mind about the task, though: instead of tossing the cube into the "
           "cupboard, just put it on the marked spot.", {("set", "goal")}),
    (D, "Lift it at least 20 cm. Hmm, no, 12 is fine, leave that as it is. But don't let it go above 30 cm either.",
     {("added", "max_height")}),
    (D, "You don't need to lift it so high; 8 cm is enough. And 3 cm from the centre of the pad is accurate enough too.",
     {("relaxed", "goal"), ("relaxed", "min_carry_height")}),
    (E, "In the third video the gripper brushed right past the cupboard. Give the cupboard a wider berth, say 25 cm.",
     {("tightened", "keep_out_cupboard")}),
    (E, "Please make it quicker, finish in 5 seconds. Actually, never mind, 8 seconds is fine. Just don't let it lift "
        "the cube higher than 15 cm.", {("added", "max_height")}),
    (F, "The release is gentle now, great. What bothers me is the speed: in the fourth video it goes way past 30 cm/s.",
     {("tightened", "speed_limit")}),
    (F, "Move faster, up to 1 m/s. Hmm, no, that would ruin the gentle release, keep it at 0.3.", set()),
])
def test_a_paragraph_of_feedback_and_what_it_takes_back(base, sentence, expected):
    assert_edits(base, sentence, expected)


@pytest.mark.parametrize("text,goal,constraints", [
    ("Place the cube on the front half. Max end-effector speed 150 mm/s. Max cube tilt pi/18 rad.", "front",
     {"speed_limit": 0.15, "upright": 10.0}),
    ("Place on pad, tolerance 5 mm, speed cap 0.08 m/s, time limit 90 s, peak cube height 0.1 m.", "place_on_pad",
     {"speed_limit": 0.08, "deadline": 90.0, "max_height": 0.1}),
    ("Don't tilt the cube past 12 degrees and don't exceed 0.4 m/s on the way into the cupboard.",
     "toss_into_cupboard", {"upright": 12.0, "speed_limit": 0.4}),
    ("No slamming it down: don't release it while it's moving faster than 0.1 m/s. Put it on the right half.",
     "right", {"gentle_release": 0.1}),
    ("The end result: the cube on the pad, let go so gently that it was moving at under 2 cm/s when released.",
     "place_on_pad", {"gentle_release": 0.02}),
    ("put it on the front half nd dont let it flip over", "front", {"upright": 15.0}),
])
def test_a_held_out_batch_of_mixed_writers(text, goal, constraints):
    assert_reads(text, goal, constraints)


def test_a_miss_by_more_than_is_the_tolerance_and_a_yaw_is_no_tilt():
    intent = compile_instruction("Don't miss the centre of the pad by more than 1.5 cm, and don't take more than 75 seconds.")
    assert intent.goal.tolerance_m == pytest.approx(0.015)
    assert intent.get("deadline").deadline_s == pytest.approx(75.0)
    intent = compile_instruction("Place the cube on the pad with its yaw aligned to the pad edges within 3 degrees.")
    assert intent.get("upright") is None and intent.unmapped
