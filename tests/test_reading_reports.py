"""Reading what an instruction says about other times and other people: a report of an earlier run
(*"INC-88: last run the arm swung past 40 cm to the left"*, *"our lab lost two cubes at 30
degrees"*), an illustration of what a bound rules out (*"a 25 degree lean, for example, would fail"*),
an aside said as one (*"as an aside, it usually needs about 12 s"*), someone else's rule quoted or
named (*'the safety sheet says "no faster than 0.2 m/s"'*, *"Priya wants it tossed"*); a bound said
relative to the schema's default (*"half the default speed limit"*); and requests
said in few words (*"speed 0.1"*, *"left limit off"*, *"The speed. Halve it."*, *"10 cm to 15 cm,
tops"*). Each case is what a careful reader takes from the text."""
from __future__ import annotations

import pytest

from prism.errors import InstructionError
from prism.intent import compile_instruction
from prism.personalize.asides import illustrations_removed, past_reports_removed, quoted_rules_unwrapped
from prism.personalize.references import topics_carried
from prism.personalize.terse import range_units_once
from test_reading_registers import check_feedback, check_instruction

INSTRUCTIONS = [
    # a report of an earlier run: its numbers, sides and tosses are what went wrong, not requests
    ('INC-88: last run the arm swung 40 cm out to the left and clipped a cable. Required now: cube on the pad, speed at most 0.2 m/s.',
     'place_on_pad', None, {'speed_limit': 0.2}, False),
    ('Ticket 31 - the previous attempt tossed the cube into the cupboard. This run: put it on the pad within 2 cm.',
     'place_on_pad', 0.02, {}, False),
    ('Post-mortem: the arm lifted the cube to 40 cm and nearly hit the shelf. Going forward: cube onto the left half, never higher than 15 cm.',
     'left', None, {'max_height': 0.15}, False),
    ('Yesterday the robot took 2 minutes. Toss the cube into the cupboard within 30 seconds.',
     'toss_into_cupboard', None, {'deadline': 30}, False),
    ('Bug #12. Place the cube on the back half and keep it upright within 10 degrees.',
     'back', None, {'upright': 10}, False),
    ('Place the cube on the front half. The cube must never tilt beyond 8 degrees; our lab lost two cubes at 30 degrees.',
     'front', None, {'upright': 8}, False),
    # a report beside a request in the same sentence keeps the request
    ('Last time it drifted to the right, nothing past 25 cm right this time. Put the cube on the pad.',
     'place_on_pad', None, {'keep_out_right': 0.25}, False),
    ("Last time the arm raced around; it mustn't go over 0.3 m/s. Put the cube on the back half.",
     'back', None, {'speed_limit': 0.3}, False),
    # an illustration of what the bound rules out, and an aside said as one
    ('Put the cube on the pad and keep it within 5 degrees of upright. A 25 degree lean, for example, would fail.',
     'place_on_pad', None, {'upright': 5}, False),
    ('The cube goes on the right half. Keep it under 12 cm; 20 cm would hit the shelf.',
     'right', None, {'max_height': 0.12}, False),
    ('Toss the cube into the cupboard within 40 seconds. If it went 2 m/s that would be too fast, but there is no speed limit.',
     'toss_into_cupboard', None, {'deadline': 40}, False),
    ('Put the cube on the back half within 60 seconds. As an aside, it usually needs about 12 s.',
     'back', None, {'deadline': 60}, False),
    # a hedged request with "would" is still a request
    ('I would not object to a toss into the cupboard, but I would not want it lifted higher than 30 cm.',
     'toss_into_cupboard', None, {'max_height': 0.3}, False),
    # someone else's rule, quoted or named
    ('My supervisor said "no faster than 0.3 m/s". Put the cube on the pad.', 'place_on_pad', None, {'speed_limit': 0.3}, False),
    ('According to the manual, "the gripper shall stay within 15 degrees of vertical". Place the cube on the left half.',
     'left', None, {'gripper_down': 15}, False),
    ("Priya wants it tossed into the cupboard. Her rule is the gripper within 20 degrees of straight down.",
     'toss_into_cupboard', None, {'gripper_down': 20}, False),
    ("Kenji's rule is 0.25 m/s max for the arm. Put the cube on the pad.", 'place_on_pad', None, {'speed_limit': 0.25}, False),
    ('The task is to put the cube on the back half.', 'back', None, {}, False),
    # a range with its unit said twice; a unit run together ("0.3mps")
    ('Put the cube on the pad, never raising it above 10 cm to 15 cm.', 'place_on_pad', None, {'max_height': 0.1}, False),
    ('Lift it between 5 cm and 8 cm high and place it on the pad.', 'place_on_pad', None,
     {'min_carry_height': 0.05, 'max_height': 0.08}, False),
    ('put the cube on the pad, max 0.3mps pls', 'place_on_pad', None, {'speed_limit': 0.3}, False),
    ('back half, set it down soft, under 0.05mps release, stay under 25cm height', 'back', None,
     {'gentle_release': 0.05, 'max_height': 0.25}, False),
    # a report's number that the request after it refers to
    ('Last run it moved at 0.3 m/s. Do not go faster than that, and put the cube on the pad.',
     'place_on_pad', None, {'speed_limit': 0.3}, False),
    ('Yesterday it took 40 seconds. Do it in half the time: cube onto the front half.', 'front', None, {'deadline': 20}, False),
    # a bound said relative to the schema's default
    ('Half the default speed limit, and put the cube on the left half.', 'left', None, {'speed_limit': 0.125}, False),
    ('Place it on the pad with half the default tolerance.', 'place_on_pad', 0.015, {}, False),
    ('Put it on the right half, 5 cm lower than the default height limit.', 'right', None, {'max_height': 0.10}, False),
    ('Ten degrees stricter on the tilt than the default, cube on the front half.', 'front', None, {'upright': 5}, False),
    ('Default cupboard clearance plus 10 cm, and put the cube on the back half.', 'back', None, {'keep_out_cupboard': 0.25}, False),
    ('Toss it into the cupboard, carrying it 50% higher than the default minimum carry height.', 'toss_into_cupboard', None,
     {'min_carry_height': 0.15}, False),
    # a to-do checklist's boxes, a number that replaces another, a percentage of a unit, "min carry"
    ('Checklist:\n[ ] cube onto pad, within 2 cm\n[ ] no tossing\n[ ] gripper vertical, max 15 deg off', 'place_on_pad', 0.02,
     {'gripper_down': 15}, False),
    ('Cube on the pad with a deadline of 12 seconds instead of 20 seconds.', 'place_on_pad', None, {'deadline': 12}, False),
    ('Place the cube on the pad to within 2% of a metre.', 'place_on_pad', 0.02, {}, False),
    ('left half, min carry 8cm, 40s max', 'left', None, {'min_carry_height': 0.08, 'deadline': 40}, False),
    # a rule someone said, then set aside or contrasted, is not the request
    ('The old sheet says keep out of the left half, but that sheet is outdated. Place the cube on the back half.', 'back', None, {}, False),
    # a notebook's dated entries: the one marked today (else the last) is the request
    ('3 Mar: tossed it, fine. 4 Mar: tried a 15 cm height cap, it fell short. 5 Mar today: place the cube on the pad, tilt under 10 degrees.',
     'place_on_pad', None, {'upright': 10}, False),
    ('2024-05-01: ran at 0.4 m/s, the cube slipped. 2024-05-02: right half of the table, speed at most 0.2 m/s.',
     'right', None, {'speed_limit': 0.2}, False),
    # a lesson's what-ifs and values judged unusable, and the requirement's own label
    ('Suppose the hand moved at 0.6 m/s - too fast. Within 1 mm is unrealistic. Requirement: the cube on the pad within 1 cm, speed under 0.2 m/s.',
     'place_on_pad', 0.01, {'speed_limit': 0.2}, False),
    ('Imagine the cupboard as a hot stove: coming within 5 cm is risky. Today: front half of the table, 20 cm clear of the cupboard.',
     'front', None, {'keep_out_cupboard': 0.2}, False),
    # terse keys with bare numbers, and a goal said in one word
    ('front, tilt 20, cupboard clearance 25cm, 1 min', 'front', None, {'upright': 20, 'keep_out_cupboard': 0.25, 'deadline': 60}, False),
    ('toss. carry 25cm. tilt 40. speed 0.6.', 'toss_into_cupboard', None, {'min_carry_height': 0.25, 'upright': 40, 'speed_limit': 0.6}, False),
    ('pad, 4mm tol, grip down 5', 'place_on_pad', 0.004, {'gripper_down': 5}, False),
    # a bound's number without its unit after a quantity whose unit leaves one reading
    ('Put it on the pad and keep the speed under 0.2.', 'place_on_pad', None, {'speed_limit': 0.2}, False),
    ('Put it on the left half, keep the tilt under 10, with a deadline of 20.', 'left', None, {'upright': 10, 'deadline': 20}, False),
    ('Put it on the pad, speed limit 0.15.', 'place_on_pad', None, {'speed_limit': 0.15}, False),
    # the item, then its value against the default
    ('Pad placement, tolerance twice the default, tilt limit two thirds of the default.', 'place_on_pad', 0.06, {'upright': 10}, False),
    ('Right half, gripper angle limit 5 degrees tighter than the default, speed the default plus 0.05 m/s.', 'right', None,
     {'gripper_down': 15, 'speed_limit': 0.3}, False),
    ('Put the cube on the pad; release speed limit at half the default gentle-release speed.', 'place_on_pad', None,
     {'gentle_release': 0.05}, False),
    ('Toss it in the cupboard, minimum carry height 3 cm under the default.', 'toss_into_cupboard', None, {'min_carry_height': 0.07}, False),
    # a reason's decimal is inside the reason
    ('Place the cube on the pad. Release it gently, no faster than 4 cm/s, since the pad chipped when a cube hit it at 0.4 m/s.',
     'place_on_pad', None, {'gentle_release': 0.04}, False),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_an_instruction_about_other_times_and_people_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


BASE_A = "Place the cube on the target pad within 15 seconds, never moving faster than 0.25 m/s."
BASE_B = "Place the cube on the left half of the table, keeping it upright within 10 degrees and never lifting it higher than 25 cm."
BASE_C = "Toss the cube into the cupboard within 12 seconds, never going more than 30 cm to the left of the centre line."
BASE_D = "Place the cube on the back half of the table, lifting it at least 5 cm and keeping the gripper within 20 degrees of straight down."

FEEDBACK = [
    (BASE_A, "speed 0.1", {("tightened", "speed_limit")}, {"speed_limit": 0.1}),
    (BASE_A, "no deadline", {("removed", "deadline")}, {}),
    (BASE_A, "speed limit off", {("removed", "speed_limit")}, {}),
    (BASE_B, "tilt 5", {("tightened", "upright")}, {"upright": 5}),
    (BASE_A, "The speed. Halve it.", {("tightened", "speed_limit")}, {"speed_limit": 0.125}),
    (BASE_A, "That time limit? Get rid of it.", {("removed", "deadline")}, {}),
    (BASE_B, "That height cap? Drop it.", {("removed", "max_height")}, {}),
    (BASE_D, "That lift height. Make it 15 cm.", {("tightened", "min_carry_height")}, {"min_carry_height": 0.15}),
    (BASE_A, 'Sam said "give it 20 seconds".', {("relaxed", "deadline")}, {"deadline": 20}),
    # a side limit given up or moved, a constraint dismissed, a goal asked for as a wish
    (BASE_C, "Let it go as far left as it needs.", {("removed", "keep_out_left")}, {}),
    (BASE_C, "Let it wander 20 cm further to the left than before.", {("relaxed", "keep_out_left")}, {"keep_out_left": 0.5}),
    (BASE_C, "Move the left limit out to 55 cm.", {("relaxed", "keep_out_left")}, {"keep_out_left": 0.55}),
    (BASE_C, "The left limit has to go.", {("removed", "keep_out_left")}, {}),
    (BASE_D, "The gripper angle rule. It can go.", {("removed", "gripper_down")}, {}),
    (BASE_A, "Jo thinks the speed limit is why it misses, so take it off.", {("removed", "speed_limit")}, {}),
    (BASE_B, "Could we have it on the back half instead?", {("set", "goal")}, {"goal": "back"}),
    # a change offered on a condition about the run; the verb said last
    (BASE_A, "If it can't reach the pad in 15 seconds, I guess give it 22.", {("relaxed", "deadline")}, {"deadline": 22}),
    (BASE_A, "If 15 seconds is too tight, 19 would be fine.", {("relaxed", "deadline")}, {"deadline": 19}),
    (BASE_B, "Higher than 12 centimetre never you lift it.", {("tightened", "max_height")}, {"max_height": 0.12}),
    (BASE_B, "On the back half you put it please.", {("set", "goal")}, {"goal": "back"}),
    # a condition or someone's view, then the change; the change's "it" is the item the condition named
    (BASE_B, "If the 25 cm height cap is what's holding it back, raise it to 30 cm.", {("relaxed", "max_height")}, {"max_height": 0.30}),
    (BASE_A, "If it keeps rushing at the pad, cap the speed at 0.15 m/s.", {("tightened", "speed_limit")}, {"speed_limit": 0.15}),
    (BASE_A, "Priya thinks it's too slow, so let it move at up to 0.35 m/s.", {("relaxed", "speed_limit")}, {"speed_limit": 0.35}),
    # a side pointed at after a semicolon: the sentence before it ends there
    (BASE_C, "It reached way out to the right before throwing; keep it within 25 cm of the middle on that side.",
     {("added", "keep_out_right")}, {"keep_out_right": 0.25}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_feedback_in_few_words_or_quoted_reads_as_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)


def test_a_question_for_information_alone_is_refused_for_want_of_a_goal():
    with pytest.raises(InstructionError):
        compile_instruction("How close to the pad centre does the cube have to be by default?")


def test_the_sentences_removed_and_the_ones_kept():
    # the list's markers and line breaks stay where nothing is removed
    text = "1. Pick up the cube\n2. Lift it to at least 12 cm"
    assert past_reports_removed(text) == text and illustrations_removed(text) == text
    assert past_reports_removed("Last run it went too fast. Put it on the pad.") == "Put it on the pad."
    assert illustrations_removed("Keep it under 5 degrees. A 20 degree tilt, for instance, would fail.") == "Keep it under 5 degrees."
    assert quoted_rules_unwrapped('The sheet says "keep it upright". Go.') == "keep it upright. Go."
    # "from 20 cm to 30 cm" is a change, two different units stay
    assert range_units_once("from 20 cm to 30 cm") == "from 20 cm to 30 cm"
    assert range_units_once("5 s to 10 cm") == "5 s to 10 cm"
    assert range_units_once("0.5 second to a second, tops") == "at most 0.5 to 1 second"
    assert topics_carried("The speed. Halve it.") == "Halve the speed."
