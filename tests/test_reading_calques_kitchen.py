"""Reading literal French calques in English ("the half of left", "in less of 1 minute 30", "do not
approach yourself of the cupboard at less of 20 cm", "pointed towards the bottom", "with softness",
"make a photo", "5 seconds of more", "serves to nothing, suppress it", "finally no, leave it like
that") and a chef's kitchen talk ("the counter", "plate it on the pad", "have it out in under half a
minute", "quick as a flambé", similes that only set the tone, "a good hard toss")."""
from __future__ import annotations

import pytest

from test_reading_registers import check_feedback, check_instruction

INSTRUCTIONS = [
    # French: the half of a side, a time in minutes and seconds, a side of the centre said "at left"
    ("Pose the cube on the half of right of the table in less of 45 seconds.", 'right', None, {'deadline': 45}, False),
    ("Put it on the part of before of the table, without to exceed 10 cm of height.", 'front', None, {'max_height': 0.1}, False),
    ("Deposit it on the part of behind, the side opposite to the robot, in less of 1 minute.", 'back', None, {'deadline': 60}, False),
    ("Throw it in the cupboard in less of 2 minutes 15.", 'toss_into_cupboard', None, {'deadline': 135}, False),
    ("Put it on the pad, but do not go more far than 25 cm at right of the centre.", 'place_on_pad', None, {'keep_out_right': 0.25}, False),
    # French: a reflexive verb, the cupboard approached "at less of", kept "at more of"
    ("Deposit the cube on the pad, and do not approach itself of the cupboard at less of 15 cm.",
     'place_on_pad', None, {'keep_out_cupboard': 0.15}, False),
    ("Put the cube on the half of the left and stay at more of 25 cm of the cupboard.", 'left', None, {'keep_out_cupboard': 0.25}, False),
    ("Put it on the half of the front and it must not incline itself more than 15 degrees.", 'front', None, {'upright': 15}, False),
    # French: the gripper towards the bottom with degrees "of deviation", a release "with softness"
    ("The pince must stay turned towards the bottom, with maximum 10 degrees of deviation, and put the cube on the half of the back.",
     'back', None, {'gripper_down': 10}, False),
    ("Put the cube on the half of left and release it with a lot of gentleness.", 'left', None, {'gentle_release': None}, False),
    # French: an extra request ("make a video", "make a bip") is reported, not dropped
    ("Put the cube on the pad and after make a video of it.", 'place_on_pad', None, {}, True),
    ("Put the cube on the half of right, and make a bip at the end.", 'right', None, {}, True),
    # a chef: the counter is the table, plating is placing, a time to have it out, similes of tone
    ("Plate it on the front half of the counter within forty seconds, like you're carrying a hot pan.", 'front', None, {'deadline': 40}, False),
    ("Plate the cube on the pad, smooth as butter, and have it done in under a minute.", 'place_on_pad', None, {'deadline': 60}, False),
    ("Slide it onto the right half of the worktop, like piping icing, never above fifteen centimetres.",
     'right', None, {'max_height': 0.15}, False),
    ("Toss it into the cupboard, give it a good flick, quick as a flambé, within ten seconds.",
     'toss_into_cupboard', None, {'deadline': 10}, False),
    ("Keep twenty centimetres clear of the cupboard, like you'd keep clear of a hot grill, and plate it on the left half.",
     'left', None, {'keep_out_cupboard': 0.2}, False),
    ("Low and steady, like carrying a pot of stock: no higher than eight centimetres off the counter, onto the back half.",
     'back', None, {'max_height': 0.08}, False),
    ("Have it out on the pad in under half a minute, chef.", 'place_on_pad', None, {'deadline': 30}, False),
    ("Fling it into the cupboard, one big hard toss, but no higher than half a metre.", 'toss_into_cupboard', None, {'max_height': 0.5}, False),
    # (a kitchen simile with a task word or a number in it is no tone, and a request beside the dish is reported)
    ("Plate it on the pad and ring the bell in my kitchen when it's down.", 'place_on_pad', None, {}, True),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_a_french_calque_or_a_chefs_instruction_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


PAD = "Place the cube on the target pad within 15 seconds, never moving faster than 0.25 m/s."
LEFT = "Place the cube on the left half of the table, keeping it upright within 10 degrees and never lifting it higher than 25 cm."
CUPBOARD = "Toss the cube into the cupboard within 12 seconds, never going more than 30 cm to the left of the centre line."
BACK = "Place the cube on the back half of the table, lifting it at least 5 cm and keeping the gripper within 20 degrees of straight down."

FEEDBACK = [
    # French: a speed set after "too much fast" (not scaled), an amount "of more" / "of less"
    (PAD, "it goes too much fast, put it at 0.15", {('tightened', 'speed_limit')}, {'speed_limit': 0.15}),
    (CUPBOARD, "give it 3 seconds of more", {('relaxed', 'deadline')}, {'deadline': 15}),
    (PAD, "give it 5 seconds of less", {('tightened', 'deadline')}, {'deadline': 10}),
    # French: a rule that "serves to nothing" is removed; the goal posed elsewhere after "finally"
    (LEFT, "the rule of height serves to nothing, suppress it", {('removed', 'max_height')}, {}),
    (CUPBOARD, "finally pose it on the half of right", {('set', 'goal')}, {'goal': 'right'}),
    # French: the old value said to be too much is no request; a side allowed "until" a distance
    (BACK, "it suffices to lift it of 2 cm, 5 cm it is too much", {('relaxed', 'min_carry_height')}, {'min_carry_height': 0.02}),
    (CUPBOARD, "it can go more far to the left, until 40 cm", {('relaxed', 'keep_out_left')}, {'keep_out_left': 0.4}),
    # French: a request taken back ("but finally no, leave it like that") changes nothing
    (PAD, "I wanted to say to go more fast, but finally no, leave it like that", set(), {}),
    # a chef: plating on a half is the goal, flipping it through the air is a toss, not a tilt
    (LEFT, "we're plating on the front half today", {('set', 'goal')}, {'goal': 'front'}),
    (BACK, "stop flipping it through the air, no tossing", {('added', 'no_toss')}, {}),
    (CUPBOARD, "too slow on the pass, have it out in 8 seconds", {('tightened', 'deadline')}, {'deadline': 8}),
    (PAD, "lovely, plate it exactly like that again", set(), {}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_french_or_kitchen_feedback_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)
