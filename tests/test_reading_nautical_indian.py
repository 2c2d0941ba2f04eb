"""Reading a ship's officer's orders ("make for the pad", "dead slow", "heel no more than 10 degrees",
"keep her on an even keel", "port half", "nothing to go more than 20 centimetres to starboard of the
centreline", "sea room to port", "belay the tilt order", "strike the hoist order", "ease the hoist order",
"belay that last order —", "give her another five seconds", "bring her round to the front half", "aye")
and Indian English office idiom ("kindly do the needful", "prepone the deadline", "in the left side half
itself", "0.2 only", "it may get damaged only", "please revert if any issues", "remove the same",
"the left side restriction you may kindly remove", "too less", "maintain 25 cm distance from it").

(An officer's digits said one by one, "two-zero", are the number reader's; these cases write them.)
"""
from __future__ import annotations

import pytest

from test_reading_registers import check_feedback, check_instruction

INSTRUCTIONS = [
    # nautical: "make for" is the goal, "dead slow" the speed, "heel"/"list" the tilt, "she"/"her" the cube
    ("Make for the starboard half with the cube, dead slow, and keep her on an even keel.", 'right', None,
     {'speed_limit': None, 'upright': None}, False),
    ("Make for the pad with the cube, dead slow, no more than two-five centimetres per second.", 'place_on_pad', None, {'speed_limit': 0.25}, False),
    ("Lay the cube on the pad. Heel no more than one-two degrees and don't hoist her above two-zero centimetres.",
     'place_on_pad', None, {'upright': 12, 'max_height': 0.2}, False),
    ("Cube to the far half of the table. List no more than eight degrees. Aye, aye.", 'back', None, {'upright': 8}, False),
    ("Take the cube ahead to the near half of the table, and don't let her heel more than one-five degrees.", 'front', None, {'upright': 15}, False),
    # nautical: a stowing and a heave are the toss; "no heaving her through the air" forbids it
    ("Stow the cube in the cupboard, heave her in any way she'll go. Three-zero seconds.", 'toss_into_cupboard', None, {'deadline': 30}, False),
    ("Port half of the table with the cube, smartly, two-zero seconds, and no heaving her through the air; she goes by hand the whole way.",
     'left', None, {'deadline': 20}, False),
    # nautical: port and starboard of the centreline, "the robot's port hand", "nothing to go"
    ("Carry the cube to the port half, the robot's port hand. Nothing to go more than three-zero centimetres to starboard of the centreline.",
     'left', None, {'keep_out_right': 0.3}, False),
    # nautical: "belay that last order —" corrects the order before
    ("Make for the pad with the cube at three-zero centimetres a second. Belay that last order — one-five centimetres a second.",
     'place_on_pad', None, {'speed_limit': 0.15}, False),
    ("Make for the cupboard with the cube, one minute.", 'toss_into_cupboard', None, {'deadline': 60}, False),
    # Indian English: "do the needful", "itself", "only", a reason and a courtesy that ask nothing
    ("Kindly do the needful and place the cube in the right side half itself.", 'right', None, {}, False),
    ("Kindly place the cube on the pad itself, and do not toss it, it may get damaged only.", 'place_on_pad', None, {}, False),
    ("Cube to be placed on pad. Speed should be 0.1 m/s only, please revert in case of any queries.", 'place_on_pad', None, {'speed_limit': 0.1}, False),
    ("Cube should be placed on the pad. Tilt should not be more than 12 degrees, please revert if any issues.", 'place_on_pad', None, {'upright': 12}, False),
    ("Please keep the cube in the back side half. Height should not cross 12 cm, and tilt also should be within 15 degrees.",
     'back', None, {'max_height': 0.12, 'upright': 15}, False),
    # Indian English: "prepone" moves the deadline earlier; a distance "maintained" from the cupboard
    ("Kindly toss the cube into the cupboard. Deadline was 40 seconds, please prepone it to 25 seconds.", 'toss_into_cupboard', None, {'deadline': 25}, False),
    ("Please place the cube in the left side half itself. Do not go near to the cupboard, maintain 20 cm distance from it.",
     'left', None, {'keep_out_cupboard': 0.2}, False),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_a_ships_order_or_an_indian_english_instruction_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


PAD = "Place the cube on the target pad within 15 seconds, never moving faster than 0.25 m/s."
LEFT = "Place the cube on the left half of the table, keeping it upright within 10 degrees and never lifting it higher than 25 cm."
CUPBOARD = "Toss the cube into the cupboard within 12 seconds, never going more than 30 cm to the left of the centre line."
BACK = "Place the cube on the back half of the table, lifting it at least 5 cm and keeping the gripper within 20 degrees of straight down."

FEEDBACK = [
    # nautical: an order belayed, struck or eased; more time given her; her brought round to another place
    (PAD, "belay the speed order", {('removed', 'speed_limit')}, {}),
    (LEFT, "belay the heel order", {('removed', 'upright')}, {}),
    (LEFT, "strike the hoist order, and no tossing the cargo over the side", {('removed', 'max_height'), ('added', 'no_toss')}, {}),
    (BACK, "ease the hoist order, lift her no less than two centimetres", {('relaxed', 'min_carry_height')}, {'min_carry_height': 0.02}),
    (CUPBOARD, "give her another one-zero seconds", {('relaxed', 'deadline')}, {'deadline': 22}),
    (CUPBOARD, "bring her round to the pad", {('set', 'goal')}, {'goal': 'place_on_pad'}),
    (CUPBOARD, "give her more sea room to port: five-zero centimetres off the centre line", {('relaxed', 'keep_out_left')}, {'keep_out_left': 0.5}),
    (LEFT, "heel under five degrees", {('tightened', 'upright')}, {'upright': 5}),
    (PAD, "make it one-zero seconds... belay that, stand by the one-five", set(), {}),
    # Indian English: "prepone ... by", "the same", a rule named before its verb, "too less", "no issues"
    (PAD, "please prepone the deadline by 3 seconds", {('tightened', 'deadline')}, {'deadline': 12}),
    (PAD, "please prepone the deadline to 10 seconds", {('tightened', 'deadline')}, {'deadline': 10}),
    (LEFT, "height restriction is not necessary, kindly remove the same", {('removed', 'max_height')}, {}),
    (LEFT, "the tilt condition is not required, please remove the same", {('removed', 'upright')}, {}),
    (BACK, "the gripper angle condition you can kindly remove", {('removed', 'gripper_down')}, {}),
    (CUPBOARD, "the left side restriction you may kindly remove", {('removed', 'keep_out_left')}, {}),
    (BACK, "kindly lift the cube minimum 8 cm only, 5 cm is too less", {('tightened', 'min_carry_height')}, {'min_carry_height': 0.08}),
    (BACK, "gripper can be tilted up to 25 degrees from straight down, no issues", {('relaxed', 'gripper_down')}, {'gripper_down': 25}),
    (BACK, "kindly shift the placing to the right side of the table instead of the back side", {('set', 'goal')}, {'goal': 'right'}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_a_ships_order_or_an_indian_english_feedback_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)
