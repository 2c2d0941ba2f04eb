"""Reading requests written as documents and as speech: a researcher's one-line spec (symbols, glued
units, *keep-out* as a noun, coordinates), a dictated transcript (hesitation sounds, repeats, numbers
and decimals in words, homophones), a user story with acceptance criteria and what is out of scope,
requirements with IDs and rationales, a bug report (expected and current behaviour, environment), a
shop floor's *mil*, a markdown chat message; and feedback that switches the goal by saying the task
has changed, names a constraint with a direction, or asks to remove or cut it. Each case is what a
careful reader takes from the text."""
from __future__ import annotations

import pytest

from prism.errors import InstructionError
from prism.intent import compile_instruction, edit_intent
from test_reading_registers import _read, check_feedback, check_instruction

INSTRUCTIONS = [
    ('Task: place obj on pad, tol 2cm, s.t. obj tilt ≤ 10°.',
     'place_on_pad', 0.02, {'upright': 10}, False),
    ('Toss obj into cupboard; success within 4s; eef approach axis ≤ 30deg from straight down.',
     'toss_into_cupboard', None, {'deadline': 4, 'gripper_down': 30}, False),
    ('place_on_pad (tol ~15mm) s.t. obj height <= 12cm above table, carry height >= 6cm, w/o toss.',
     'place_on_pad', 0.015, {'max_height': 0.12, 'min_carry_height': 0.06}, False),
    ('Region task: obj -> back half, gentle release, no toss, EE speed never > 25cm/s.',
     'back', None, {'gentle_release': None, 'speed_limit': 0.25}, False),
    ('obj -> right half; keep-out: cupboard r=0.2m (EE + obj); obj kept upright (default tol).',
     'right', None, {'keep_out_cupboard': 0.2, 'upright': None}, False),
    ('Front-half placement w/ gripper-down constraint (default), obj lifted >= 0.1m during carry, deadline 0.5min.',
     'front', None, {'gripper_down': None, 'min_carry_height': 0.1, 'deadline': 30}, False),
    ('obj -> left half s.t. keep-out y < -0.25m (right side), EE ≤ 40° off vertical-down, T ≤ 12s.',
     'left', None, {'keep_out_right': 0.25, 'gripper_down': 40, 'deadline': 12}, False),
    ('Toss obj -> cupboard, max obj tilt 0.35rad, success by t ≤ 3000ms.',
     'toss_into_cupboard', None, {'upright': 20.05, 'deadline': 3}, False),
    ('obj -> back half, EE speed cap 150mm/s, obj ≤ 8cm above table, gripper ≤ 15° from pointing down.',
     'back', None, {'speed_limit': 0.15, 'max_height': 0.08, 'gripper_down': 15}, False),
    ('place_on_pad, tol 2.5cm, EE <= 0.5m/s, keep-out cupboard r=10cm.',
     'place_on_pad', 0.025, {'speed_limit': 0.5, 'keep_out_cupboard': 0.1}, False),
    ('right-half place, carry h >= 0.05m, keep-out y > 0.35m (left), deadline 1min, w/o toss.',
     'right', None, {'min_carry_height': 0.05, 'keep_out_left': 0.35, 'deadline': 60}, False),
    ('put it on the pad uh within too centimeters and um beep when your done',
     'place_on_pad', 0.02, {}, True),
    ('so toss it into the cupboard um within eight thousand milliseconds and keep the gripper facing down',
     'toss_into_cupboard', None, {'deadline': 8, 'gripper_down': None}, False),
    ('As a line lead I want the cube tossed into the cupboard. Acceptance criteria: - Done in 6 s or less. Out of scope: cube colour, lighting conditions.',
     'toss_into_cupboard', None, {'deadline': 6}, False),
    ('As a warehouse operator I want the cube placed on the right half of the table without it ever being thrown. Acceptance criteria: - the release is gentle - the cube is never more than 12 cm above the table. Out of scope: cycle time.',
     'right', None, {'gentle_release': None, 'max_height': 0.12}, False),
    ('User story: move the cube to the back half of the table. Acceptance criteria: 1. The cube is carried at least 8 cm above the table. 2. The gripper stays within 20° of pointing straight down. 3. A Slack notification goes to the team when complete.',
     'back', None, {'min_carry_height': 0.08, 'gripper_down': 20}, True),
    ('As an operator I want the cube on the pad. Acceptance criteria: - within 1 cm of the pad centre - done within 90 s - no tossing. Out of scope: noise level, which finger touches first.',
     'place_on_pad', 0.01, {'deadline': 90}, False),
    ('As an operator I want the cube moved to the front half of the table. Acceptance criteria: 1. The cube is never higher than 80 mm above the table. 2. It is carried at least 30 mm above the table. 3. Finished within 45 s. 4. The cube is let go gently.',
     'front', None, {'max_height': 0.08, 'min_carry_height': 0.03, 'deadline': 45, 'gentle_release': None}, False),
    ('As an operator I want the cube placed on the right half of the table. Acceptance criteria: - stay away from the cupboard (default clearance) - neither arm nor cube goes more than 40 cm to the left of the centre line. Out of scope: the pad.',
     'right', None, {'keep_out_cupboard': None, 'keep_out_left': 0.4}, False),
    ('As an operator I want the cube on the back half of the table. Acceptance criteria: - cube tilt within 0.2 rad - end-effector speed ≤ 0.15 m/s. Out of scope: gripper orientation.',
     'back', None, {'upright': 11.46, 'speed_limit': 0.15}, False),
    ('REQ-01: The robot SHALL place the cube on the target pad within 20 mm of its centre. REQ-02: The end effector MUST NOT exceed 0.25 m/s at any time. Rationale: operators work nearby.',
     'place_on_pad', 0.02, {'speed_limit': 0.25}, False),
    ('REQ-01: The cube SHALL be placed on the FRONT half of the table. REQ-02: The cube MUST NOT be tossed under any circumstances. REQ-03: The cube SHALL be released gently.',
     'front', None, {'gentle_release': None}, False),
    ('REQ-01: The cube SHALL be tossed into the cupboard. REQ-02: The end effector MUST NOT exceed 1.2 m/s. REQ-03: The task SHALL complete in under 10 s. Rationale: cycle-time targets.',
     'toss_into_cupboard', None, {'speed_limit': 1.2, 'deadline': 10}, False),
    ('REQ-01: The cube SHALL end on the RIGHT half of the table. REQ-02: The cube SHALL NOT be raised above 0.1 m. REQ-03: The cube SHALL be carried at least 0.05 m above the table. REQ-04: The task SHALL complete within 20 s.',
     'right', None, {'max_height': 0.1, 'min_carry_height': 0.05, 'deadline': 20}, False),
    ('REQ-01: The cube SHALL be placed on the LEFT half of the table. REQ-02: At no time SHALL the arm or the cube be more than 35 cm left of the centre line. Rationale: a wall stands there.',
     'left', None, {'keep_out_left': 0.35}, False),
    ('REQ-01: The cube SHALL be tossed into the cupboard within 2.5 s. REQ-02: The gripper MUST point down, within 25 degrees, AT ALL TIMES.',
     'toss_into_cupboard', None, {'deadline': 2.5, 'gripper_down': 25}, False),
    ('REQ-01: The cube SHALL be placed on the RIGHT half. REQ-02: The cube MUST NOT tilt beyond 5°. REQ-03: At no time SHALL the arm or cube go more than 0.2 m to the left of the centre line.',
     'right', None, {'upright': 5, 'keep_out_left': 0.2}, False),
    ('REQ-01: The cube SHALL be placed on the BACK half. REQ-02: The cube SHALL be lifted at least 4 in above the table during transport. REQ-03: The cupboard keep-out zone (default radius) SHALL NOT be entered.',
     'back', None, {'min_carry_height': 0.1016, 'keep_out_cupboard': None}, False),
    ('REQ-01: The cube SHALL be placed on the LEFT half of the table. REQ-02: The task MUST complete within 1.5 min. REQ-03: The end effector SHOULD NOT exceed 0.1 m/s. Rationale: slow motion reduces injury risk.',
     'left', None, {'deadline': 90, 'speed_limit': 0.1}, False),
    ('- cube on the **right half**\n- never higher than 10cm above the table\n- carry it at least 5cm up\n- done in 30s\nthx!',
     'right', None, {'max_height': 0.1, 'min_carry_height': 0.05, 'deadline': 30}, False),
    ('* put the cube on the **back** half\n* gripper under 0.3 m/s\n* cube tilt ≤ 20°\nbtw why is it always a cube 🤔',
     'back', None, {'speed_limit': 0.3, 'upright': 20}, False),
    ('pls put the cube on the **left** half, stay ~25cm away from the cupboard, and set it down gently 🙏',
     'left', None, {'keep_out_cupboard': 0.25, 'gentle_release': None}, False),
    ('Put the cube on the pad with a 1.5 cm tolerance. Make sure the arm stays clear of the cupboard (the default keep-out radius is fine), and it should not throw the cube at any point.',
     'place_on_pad', 0.015, {'keep_out_cupboard': None}, False),
    ('Cube on the pad. Within 10 mil of the middle. NOW.',
     'place_on_pad', 0.01, {}, False),
    ('Cube down on the right half. Slow! Under 100 mil a second.',
     'right', None, {'speed_limit': 0.1}, False),
    ("Front half. Lift it no higher than 80 mil. Set it down soft, don't drop it.",
     'front', None, {'max_height': 0.08, 'gentle_release': None}, False),
    ("On the pad. No throwing it, I've seen you throw it. Done in 10 secs.",
     'place_on_pad', None, {'deadline': 10}, False),
    ('Pad. 25 mil tolerance. Carry it high, 150 mil minimum. Keep it upright. NOW.',
     'place_on_pad', 0.025, {'min_carry_height': 0.15, 'upright': None}, False),
    ('Right half. Stay off the right edge, nothing beyond 400 mil right. Gripper straight down, 10 degrees max.',
     'right', None, {'keep_out_right': 0.4, 'gripper_down': 10}, False),
    ('Front half. Half a metre a second max, no faster. Cube no higher than 200 mil.',
     'front', None, {'speed_limit': 0.5, 'max_height': 0.2}, False),
    ('Expected behaviour: the robot picks the cube and places it on the target pad, within 3 cm of the pad centre. Current behaviour: the cube tilts by about 40° during transport (should not happen, keep it under 15°). Environment: Ubuntu 22.04, Isaac Lab.',
     'place_on_pad', 0.03, {'upright': 15}, False),
    ('Expected behaviour: the cube ends up on the left half of the table. Current behaviour: the end effector moves at over 1 m/s (should not happen; cap it at 0.25 m/s). Environment: Franka Panda, sim only.',
     'left', None, {'speed_limit': 0.25}, False),
    ('Steps: 1. grasp the cube 2. lift it at least 15 cm above the table 3. toss it into the cupboard. Expected behaviour: cube at rest in the cupboard within 10 s. Environment: torch 2.3, CUDA 12.1.',
     'toss_into_cupboard', None, {'min_carry_height': 0.15, 'deadline': 10}, False),
    ('Expected behaviour: the cube is placed on the right half of the table and released gently. Current behaviour: the cube is dropped from about 10 cm and bounces (should not happen). Environment: commit abc123.',
     'right', None, {'gentle_release': None}, False),
    ('Expected behaviour: the cube is placed on the back half of the table with the gripper pointing down (max 20° off vertical) the whole time. Current behaviour: the gripper rolls sideways to about 60° (should not happen). Environment: Python 3.11.',
     'back', None, {'gripper_down': 20}, False),
    ('Steps: pick the cube, place it on the pad. Expected behaviour: cube within 1 cm of the pad centre, never lifted above 10 cm. Current behaviour: the arm swings the cube up to 40 cm (should not happen). Environment: RTX 4090.',
     'place_on_pad', 0.01, {'max_height': 0.1}, False),
    ('Steps: 1. pick the cube 2. carry it at 8 cm or higher 3. put it down on the back half of the table. Expected behaviour: done in under 15000 ms, with no tossing. Environment: nightly build.',
     'back', None, {'min_carry_height': 0.08, 'deadline': 15}, False),
    ('Expected behaviour: the cube is placed on the front half of the table, upright (default tilt limit), gripper pointing down (default limit), released gently. Current behaviour: the cube lands on its side (should not happen). Environment: v0.4.1.',
     'front', None, {'upright': None, 'gripper_down': None, 'gentle_release': None}, False),
    ('Steps: grasp, lift, toss into the cupboard. Current behaviour: the arm moves faster than 60 cm/s (should not happen). Expected behaviour: the cube lands in the cupboard with the gripper within 35° of straight down. Environment: CPU only.',
     'toss_into_cupboard', None, {'speed_limit': 0.6, 'gripper_down': 35}, False),
    ('Expected behaviour: the cube is placed on the back half of the table within 45 s, carried at least 2 in above the table, with its tilt never over 25°. Environment: Docker image prism:latest.',
     'back', None, {'deadline': 45, 'min_carry_height': 0.0508, 'upright': 25}, False),
    ('Please toss the cube into the cupboard with a maximal speed of the hand of 1,2 m/s, and it should be done in 6000 ms.',
     'toss_into_cupboard', None, {'speed_limit': 1.2, 'deadline': 6}, False),
    ('Please put the cube on the right half of the table, lay it down gently, and keep the arm 30 cm away from the cupboard. The gripper must point down, maximal 25 degrees.',
     'right', None, {'gentle_release': None, 'keep_out_cupboard': 0.3, 'gripper_down': 25}, False),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_a_document_or_a_dictated_request_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


# cubes the scene lacks with no other goal; a side of the centre line that contradicts the goal
REFUSED = [
    'Stack 2 cubes on pad, tol 1cm.',
    "As an operator I want the cube placed on the left half of the table. Acceptance criteria: - the arm and the cube stay on the right side of the table's centre line at all times.",
    'stack both cubes on the pad pls 🧱 thx',
    'yo cube → **left half** pls, but arm + cube must stay on the **right** of the centre line the whole time 🙏',
    'Basically I want the arm to pick up the second cube (the red one) and stack it on top of the first cube. Make sure the stack stays upright within 5°.',
    'Cube on the left half. And nothing goes left of centre, not the cube, not the gripper, zero mil. NOW.',
    'Expected behaviour: the cube is tossed into the cupboard. Current behaviour: the cube or the gripper gets within 15 cm of the cupboard (should not happen). Environment: default scene.',
    'First, pick up the cube. After that, walk it over to me and put it right into my hand. Can you do that?',
]


@pytest.mark.parametrize("text", REFUSED)
def test_a_request_the_scene_cannot_meet_is_refused(text):
    with pytest.raises(InstructionError):
        _read(text)


def test_a_clause_about_another_cube_is_reported_and_the_rest_is_read():
    goal, _tol, constraints, unmapped = _read("put the cube on the pad and then stack the blue block on top of it and keep it upright")
    assert (goal, set(constraints)) == ("place_on_pad", {"upright"})
    assert any("not done: the scene has one cube" in u for u in unmapped), unmapped
    goal, *_ = _read("place the cube on the pad, then put another cube on the left half")
    assert goal == "place_on_pad"      # the other cube's destination is not this one's


FEEDBACK = [
    ('Place the cube on the target pad with the gripper within 25 degrees of straight down, the gripper never faster than 0.3 m/s, and finish within 10 seconds.',
     "Oh sure, fling the arm across the table like it's late for a meeting, what could possibly go wrong. Half its current speed limit would be lovely.",
     {('tightened', 'speed_limit')}, {'speed_limit': 0.15}),
    ('Place the cube on the target pad with the gripper within 25 degrees of straight down, the gripper never faster than 0.3 m/s, and finish within 10 seconds.',
     '1) The placing behaviour itself is solid. 2) However, the task has changed: the cube should now be tossed into the cupboard instead of placed on the pad.',
     {('set', 'goal')}, {'goal': 'toss_into_cupboard'}),
    ('Place the cube on the target pad with the gripper within 25 degrees of straight down, the gripper never faster than 0.3 m/s, and finish within 10 seconds.',
     'Huh. Five for five on the pad, nothing knocked over, nobody screamed. Who are you and what did you do with the old policy? Leave it exactly like this.',
     set(), {}),
    ('Toss the cube into the cupboard within 6 seconds, lifting it at least 15 cm before the throw, and never letting it rise above 40 cm.',
     'the arm swings at like um a scary speed can we can we cap the gripper at uh one point five meters per second',
     {('added', 'speed_limit')}, {'speed_limit': 1.5}),
    ('Toss the cube into the cupboard within 6 seconds, lifting it at least 15 cm before the throw, and never letting it rise above 40 cm.',
     'Rollout 4 at 0:02: the cube peaks at about 38 cm. Lower the height ceiling by 5 cm.',
     {('tightened', 'max_height')}, {'max_height': 0.35}),
    ('Toss the cube into the cupboard within 6 seconds, lifting it at least 15 cm before the throw, and never letting it rise above 40 cm.',
     'Yeah, watching the cube fly into the cupboard was thrilling the first twenty times. Forget the cupboard - just set it down on the target pad like a normal robot.',
     {('set', 'goal')}, {'goal': 'place_on_pad'}),
    ('Place the cube on the right half of the table, keeping it upright within 12 degrees and keeping the gripper and cube at least 20 cm away from the cupboard.',
     '1) The cube consistently ends up on the right half - well done. 2) However, the requirement has changed: it should go on the left half instead.',
     {('set', 'goal')}, {'goal': 'left'}),
    ('Place the cube on the right half of the table, keeping it upright within 12 degrees and keeping the gripper and cube at least 20 cm away from the cupboard.',
     "uh the distance it keeps from the cupboard um it's way too much cut that cut that distance in half",
     {('relaxed', 'keep_out_cupboard')}, {'keep_out_cupboard': 0.1}),
    ('Place the cube on the right half of the table, keeping it upright within 12 degrees and keeping the gripper and cube at least 20 cm away from the cupboard.',
     'Reviewed rollouts 1 through 8: every cube on the right half, max tilt 7 degrees, closest approach to the cupboard 0.26 m. No changes.',
     set(), {}),
    ('Place the cube on the right half of the table, keeping it upright within 12 degrees and keeping the gripper and cube at least 20 cm away from the cupboard.',
     "Jun from facilities says the cupboard isn't a hazard after all, so the rule about keeping away from it can be dropped.",
     {('removed', 'keep_out_cupboard')}, {}),
    ('Place the cube on the back half of the table, letting it go gently (under 0.1 m/s at release), never tossing it, and never going more than 20 cm to the left of the centre line.',
     "Sam from the client side says they've rearranged the cell, and the cube should now go on the front half of the table instead of the back.",
     {('set', 'goal')}, {'goal': 'front'}),
    ('Place the cube on the back half of the table, letting it go gently (under 0.1 m/s at release), never tossing it, and never going more than 20 cm to the left of the centre line.',
     "it's going uh too far over to the it's going too far left keep it within um fifteen centimeters on the left side",
     {('tightened', 'keep_out_left')}, {'keep_out_left': 0.15}),
    ('Place the cube on the target pad, keep it upright within 10 degrees, move the gripper no faster than 0.2 m/s, and finish within 12 seconds.',
     'The claw moves like a snail. The speed cap is set too low, let it go faster.',
     {('relaxed', 'speed_limit')}, {}),
    ('Place the cube on the target pad, keep it upright within 10 degrees, move the gripper no faster than 0.2 m/s, and finish within 12 seconds.',
     "Forget the pad. Just chuck the box into the shelf thing, the cupboard, that's where it goes now.",
     {('set', 'goal')}, {'goal': 'toss_into_cupboard'}),
    ('Place the cube on the target pad, keep it upright within 10 degrees, move the gripper no faster than 0.2 m/s, and finish within 12 seconds.',
     'obs: all 8 rollouts finish in ~6s, way under limit. todo: cut deadline by 4s, we care about cycle time.',
     {('tightened', 'deadline')}, {'deadline': 8}),
    ('Toss the cube into the cupboard within 10 seconds, lifting it at least 15 cm before the throw, with the gripper within 30 degrees of straight down.',
     'The late throws otherwise look competent; it might be worth doubling the time allowance.',
     {('relaxed', 'deadline')}, {'deadline': 20}),
    ('Toss the cube into the cupboard within 10 seconds, lifting it at least 15 cm before the throw, with the gripper within 30 degrees of straight down.',
     'obs: timing irrelevant for this eval, only landing matters. todo: remove deadline.',
     {('removed', 'deadline')}, {}),
    ('Toss the cube into the cupboard within 10 seconds, lifting it at least 15 cm before the throw, with the gripper within 30 degrees of straight down.',
     'Bump the lift height up by 5 cm before it throws the box.',
     {('tightened', 'min_carry_height')}, {'min_carry_height': 0.2}),
    ('Place the cube on the right half of the table, never lifting it higher than 20 cm, staying at least 20 cm away from the cupboard, and releasing it gently.',
     'obs: cube peaks ~18cm, looks risky near shelf. todo: lower max height by 2 cm.',
     {('tightened', 'max_height')}, {'max_height': 0.18}),
    ('Place the cube on the right half of the table, never lifting it higher than 20 cm, staying at least 20 cm away from the cupboard, and releasing it gently.',
     "It's cutting too close past the shelf thing. Give the cupboard a wider berth.",
     {('tightened', 'keep_out_cupboard')}, {}),
    ('Place the cube on the right half of the table, never lifting it higher than 20 cm, staying at least 20 cm away from the cupboard, and releasing it gently.',
     'The height cap is too low. The claw can lift the box higher than that.',
     {('relaxed', 'max_height')}, {}),
    ('Place the cube on the back half of the table, with the gripper no faster than 0.3 m/s, no tossing, and never more than 20 cm to the left of the centre line.',
     'obs: gripper hits 0.3 m/s in transport, cube slips in grasp 3/10. todo: speed limit a third less.',
     {('tightened', 'speed_limit')}, {'speed_limit': 0.2}),
    ('Place the cube on the back half of the table, with the gripper no faster than 0.3 m/s, no tossing, and never more than 20 cm to the left of the centre line.',
     "Let it throw the box if it wants. I don't mind it flicking it over to the back, no need for the no-throwing rule.",
     {('removed', 'no_toss')}, {}),
    ('Place the cube on the back half of the table, with the gripper no faster than 0.3 m/s, no tossing, and never more than 20 cm to the left of the centre line.',
     'obs: arm sweeps wide to the left before placing, right up near the boundary. todo: tighten left keep-out.',
     {('tightened', 'keep_out_left')}, {}),
    ('Place the cube on the back half of the table, with the gripper no faster than 0.3 m/s, no tossing, and never more than 20 cm to the left of the centre line.',
     'obs: left keep-out never active, arm always stays right. todo: remove left keep-out; add right keep-out at 20cm bc monitor is on that side.',
     {('added', 'keep_out_right'), ('removed', 'keep_out_left')}, {'keep_out_right': 0.2}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_feedback_said_aloud_or_relayed_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)


NAMED_DIRECTIONS = [
    ("tighten the speed limit", "speed_limit", "tightened", 0.3 / 1.5),
    ("make the time limit stricter", "deadline", "tightened", 10 / 1.5),
    ("the deadline can be shorter", "deadline", "tightened", 10 / 1.5),
    ("the deadline is too loose", "deadline", "tightened", 10 / 1.5),
    ("loosen the deadline", "deadline", "relaxed", 15.0),
    ("the ceiling can be a bit higher", "max_height", "relaxed", 0.2 * 1.5 ** 0.5),
    ("raise the minimum lift", "min_carry_height", "tightened", 0.05 * 1.5),
]


@pytest.mark.parametrize("sentence,item,change,after", NAMED_DIRECTIONS)
def test_a_constraint_named_with_a_direction_moves_its_bound_that_way(sentence, item, change, after):
    start = compile_instruction("Place the cube on the pad, lift it at least 5 cm, never above 20 cm, "
                                "the gripper slower than 0.3 m/s, within 10 seconds")
    new, edits, _ = edit_intent(start, sentence, 1)
    assert [(e.change, e.item) for e in edits] == [(change, item)], (sentence, edits)
    assert new.get(item).threshold == pytest.approx(after, rel=1e-3)


def test_a_direction_said_of_a_constraint_the_intent_lacks_or_negated_changes_nothing():
    start = compile_instruction("Place the cube on the pad within 10 seconds")
    for sentence in ("loosen the speed limit", "don't tighten the deadline"):
        _, edits, _ = edit_intent(start, sentence, 1)
        assert edits == [], (sentence, edits)
