"""Reading a pilot's radio phraseology ("cleared to the pad", "cleared for the toss into the cupboard",
"negative toss, I say again, negative toss", "hold short of the cupboard by 20 centimetres", "wings
level", "degrees of bank", "soft touchdown", "touchdown within 1 centimetre of pad centre", "climb and
maintain at least 10 centimetres", "roger", "wilco", "approved") and literal, word-for-word
Chinese-English ("put cube to pad on top", "speed not can exceed 0.2 metre each second", "30 seconds
inside finish", "cube must keep straight", "left side half table put", "light light put", "the incline
rule not need", "time give more 5 second", "left side can go more far, 50 centimetre also ok").

(A controller's digits said one by one, "two-five", are the number reader's; these cases write them.)
"""
from __future__ import annotations

import pytest

from prism.errors import InstructionError
from test_reading_registers import _read, check_feedback, check_instruction

INSTRUCTIONS = [
    # radio: a clearance is the goal, a hold short keeps away, the wings level and a bank are the tilt
    ("Cleared to land on the pad, maintain below 25 centimetres, negative toss.", 'place_on_pad', None, {'max_height': 0.25}, False),
    ("Cleared for the toss into the cupboard, climb and maintain at least 10 centimetres, complete within 20 seconds, wilco.",
     'toss_into_cupboard', None, {'min_carry_height': 0.1, 'deadline': 20}, False),
    ("Proceed direct to the pad, hold short of the cupboard by 15 centimetres, soft touchdown.",
     'place_on_pad', None, {'keep_out_cupboard': 0.15, 'gentle_release': None}, False),
    ("Cleared to the left half, wings level, bank angle not above 8 degrees.", 'left', None, {'upright': 8}, False),
    ("Roger, cleared to the far half of the table, no more than 5 degrees of bank.", 'back', None, {'upright': 5}, False),
    # radio: a touchdown is the release (within a distance of the centre: the tolerance), a final approach asks nothing
    ("Descend and land on the pad, final approach, touchdown within 2 centimetres of the pad centre.", 'place_on_pad', 0.02, {}, False),
    ("Cleared to the pad, on touchdown release speed below 4 centimetres per second.", 'place_on_pad', None, {'gentle_release': 0.04}, False),
    ("Cleared to the front half, gripper heading straight down plus or minus 10 degrees.", 'front', None, {'gripper_down': 10}, False),
    ("Cleared for the cupboard toss, maximum bank 30 degrees, approved.", 'toss_into_cupboard', None, {'upright': 30}, False),
    # radio: a call's call signs and procedure words ask nothing; a cube's attitude is its tilt, an airspeed a speed
    ("Arm, Base. Requesting straight-in approach to the pad, cube attitude level within 12 degrees, airspeed limit 0.2 metres per second. Over.",
     'place_on_pad', None, {'upright': 12, 'speed_limit': 0.2}, False),
    # Chinese-English: a postposition ("pad on top"), "not can", "each second", "N seconds inside finish"
    ("cube put to pad on top, speed not can more fast than 0.3 metre each second, 20 seconds inside finish",
     'place_on_pad', None, {'speed_limit': 0.3, 'deadline': 20}, False),
    # Chinese-English: the topic before its verb, "keep straight" (upright), a side not gone past
    ("right side half table put, cube must keep straight, incline not more than 8 degree", 'right', None, {'upright': 8}, False),
    ("cube put front side half (near robot), not can go left side more than 20 centimetre", 'front', None, {'keep_out_left': 0.2}, False),
    ("please help me put cube to left side half table on, left side not can exceed 25 centimetre", 'left', None, {'keep_out_left': 0.25}, False),
    # Chinese-English: the pad's centre "distance", a word said twice ("slow slow put"), the speed "every second"
    ("put cube to pad, from pad center distance not more than 2 centimetre, put down must slow slow put",
     'place_on_pad', 0.02, {'gentle_release': None}, False),
    ("cube to back side half put, every second speed not exceed 10 centimetre, put down time light light put",
     'back', None, {'speed_limit': 0.1, 'gentle_release': None}, False),
    # Chinese-English: the gripper's angle said after it, "whole process", a distance "kept" from the cupboard
    ("put cube on front side half, hand claw keep toward down, angle error not over 10 degree, whole process cube keep straight",
     'front', None, {'gripper_down': 10, 'upright': None}, False),
    ("put cube to back side half, with cupboard keep 20 centimetre distance", 'back', None, {'keep_out_cupboard': 0.2}, False),
    # Chinese-English: a keep-out said as the place, then that it is forbidden or not entered
    ("put cube to front side half, near cupboard 20 centimetre is forbidden area, lift up at least 5 centimetre",
     'front', None, {'keep_out_cupboard': 0.2, 'min_carry_height': 0.05}, False),
    ("Please place cube to right side. Left side more than 10 cm from center line, hand and cube do not enter.",
     'right', None, {'keep_out_left': 0.1}, False),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_a_pilots_or_a_literal_chinese_english_instruction_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


REFUSED = [
    # a clearance to toss, then a "negative toss" said twice; a cupboard toss that "cannot throw"
    "Cleared to toss the cube into the cupboard. Negative toss, I say again, negative toss.",
    "cube throw into cupboard inside, but cube not can throw",
]


@pytest.mark.parametrize("text", REFUSED)
def test_a_toss_forbidden_in_the_same_breath_is_refused(text):
    with pytest.raises(InstructionError):
        _read(text)


PAD = "Place the cube on the target pad within 15 seconds, never moving faster than 0.25 m/s."
LEFT = "Place the cube on the left half of the table, keeping it upright within 10 degrees and never lifting it higher than 25 cm."
CUPBOARD = "Toss the cube into the cupboard within 12 seconds, never going more than 30 cm to the left of the centre line."
BACK = "Place the cube on the back half of the table, lifting it at least 5 cm and keeping the gripper within 20 degrees of straight down."

FEEDBACK = [
    # radio: a climb is the lift, a negative forbids, a hold short and a soft touchdown are added, a clearance moves the goal
    (BACK, "climb and maintain at least 12 centimetres", {('tightened', 'min_carry_height')}, {'min_carry_height': 0.12}),
    (PAD, "negative toss, I say again, negative toss", {('added', 'no_toss')}, {}),
    (PAD, "hold short of the cupboard by 25 centimetres", {('added', 'keep_out_cupboard')}, {'keep_out_cupboard': 0.25}),
    (PAD, "soft touchdown", {('added', 'gentle_release')}, {}),
    (BACK, "new clearance, cleared to the right half", {('set', 'goal')}, {'goal': 'right'}),
    (LEFT, "maintain wings level, no more than 5 degrees of bank", {('tightened', 'upright')}, {'upright': 5}),
    # radio: a "negative" on a rule takes it off; "say again ...?" asks to hear it, and changes nothing
    (LEFT, "negative on the tilt limit", {('removed', 'upright')}, {}),
    (PAD, "say again current deadline?", set(), {}),
    # Chinese-English: the value said after a complaint ("0.15 is ok"), time given more or less
    (PAD, "too fast, slow a little, 0.15 is ok", {('tightened', 'speed_limit')}, {'speed_limit': 0.15}),
    (CUPBOARD, "time give more 6 second", {('relaxed', 'deadline')}, {'deadline': 18}),
    (CUPBOARD, "time reduce 4 second", {('tightened', 'deadline')}, {'deadline': 8}),
    # Chinese-English: a rule "not need", a height "not can higher" added beside a lift's minimum
    (LEFT, "the height rule not need", {('removed', 'max_height')}, {}),
    (BACK, "not can higher than 15 centimetre", {('added', 'max_height')}, {'max_height': 0.15}),
    # Chinese-English: a side allowed further ("50 centimetre also ok"), a side "also" bounded, an angle "also ok"
    (CUPBOARD, "left side can go more far, 45 centimetre no problem", {('relaxed', 'keep_out_left')}, {'keep_out_left': 0.45}),
    (CUPBOARD, "right side also not can go more than 25 centimetre", {('added', 'keep_out_right')}, {'keep_out_right': 0.25}),
    (BACK, "hand claw angle can more big, 35 degree also ok", {('relaxed', 'gripper_down')}, {'gripper_down': 35}),
    (PAD, "the cube not can throw, 12 second must finish", {('added', 'no_toss'), ('tightened', 'deadline')}, {'deadline': 12}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_a_pilots_or_a_literal_chinese_english_feedback_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)
