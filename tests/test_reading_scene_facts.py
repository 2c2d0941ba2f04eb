"""Reading what plain instructions say beside their requests: facts of the room (*"the cupboard door
sticks"*, *"the grading camera sits on the right"*, *"it's a 5 cm cube"*) and asides in brackets
that ask for nothing; sides said from where the speaker stands (*"facing the robot, the half to my
left"*); a range after its bound's word (*"never above 10-15 cm"*); a message restarted or corrected
on the way (*"actually scratch all that"*, *"in under a minute, scratch that, 40 seconds"*); and
plain feedback (*"Done in 9 s."*, *"Deadline: twice as long."*, *"Lift 3 more cm."*). Each case is
what a careful reader takes from the text."""
from __future__ import annotations

import pytest

from prism.personalize.asides import bracketed_context_removed, fact_of_other
from prism.personalize.viewpoint import speaker_sides_as_robot_sides
from test_reading_registers import check_feedback, check_instruction

INSTRUCTIONS = [
    # a fact of the room beside the request: its side, its number and its cupboard ask for nothing
    ('Toss the cube into the cupboard. The cupboard door sticks a bit and only opens about 20 cm. Get it done within 6 seconds.',
     'toss_into_cupboard', None, {'deadline': 6}, False),
    ('Move the cube over to the left half of the table. The grading camera sits on the right, about 1.5 m away. Keep the cube upright, no more than 10 degrees of tilt.',
     'left', None, {'upright': 10}, False),
    ("Put the cube on the back half of the table. There's a fragile sensor mounted inside the cupboard. Stay at least 30 cm away from the cupboard.",
     'back', None, {'keep_out_cupboard': 0.3}, False),
    ("Set the cube down on the pad. The foam on the pad is only 2 mm thick, so it can't absorb much. Release it at under 2 cm/s.",
     'place_on_pad', None, {'gentle_release': 0.02}, False),
    ('Move the cube to the left half of the table. The cable tray runs along the right edge, about 35 cm from the middle. Keep everything within 30 cm of the centre on the right side.',
     'left', None, {'keep_out_right': 0.3}, False),
    ("Toss the cube into the cupboard. It's a 5 cm cube and weighs about 60 grams. Keep it below 35 cm the whole time and finish within 10 seconds.",
     'toss_into_cupboard', None, {'max_height': 0.35, 'deadline': 10}, False),
    ('Place the cube on the front half of the table. The wrist camera only sees straight down. Keep the gripper within 10 degrees of vertical, and finish in 20 seconds.',
     'front', None, {'gripper_down': 10, 'deadline': 20}, False),
    ("Toss the cube into the cupboard. We're testing how throws cope with a cluttered shelf. Keep the gripper no more than 15 degrees from pointing straight down.",
     'toss_into_cupboard', None, {'gripper_down': 15}, False),
    ('Put the cube on the pad. We ran this 50 times yesterday and several cubes went flying. No tossing, and stay under 0.2 m/s.',
     'place_on_pad', None, {'speed_limit': 0.2}, False),
    # asides in brackets that state a fact, say what happened or give a reason; one with a number stays
    ('Toss the cube into the cupboard. Requirements:\n1. done within 25 s\n2. gripper facing down, max 20° off (we had a wrist collision last week)',
     'toss_into_cupboard', None, {'gripper_down': 20, 'deadline': 25}, False),
    ('Put the cube on the left half of the table.\n- keep it upright (within 10 degrees)\n- no throwing\n[the cube has a sensor glued on top]',
     'left', None, {'upright': 10}, False),
    ('Place the cube on the target pad within 1 inch of the centre:\n- upright within 12 degrees\n- carry it at least 5 cm high (so it clears the pad edge)',
     'place_on_pad', 0.0254, {'upright': 12, 'min_carry_height': 0.05}, False),
    # a rule whose subject is the scene's is still a rule
    ('Put the cube on the back half. The cupboard is off limits.', 'back', None, {'keep_out_cupboard': None}, False),
    ('Place the cube on the pad; tilting is fine, but finish within 8 seconds.', 'place_on_pad', None, {'deadline': 8}, False),
    # sides from where the speaker stands
    ("I'm standing opposite the robot, facing it. Put the block on the half of the table to my left.", 'right', None, {}, False),
    ("Move the block over to the far side of the table, away from the robot, and don't let it get above 20 cm. Also, standing here facing the robot, "
     "I don't want the arm more than 25 cm over to my right.", 'back', None, {'max_height': 0.2, 'keep_out_left': 0.25}, False),
    ("From the robot's own point of view: place the block on its left-hand side of the table, and keep the arm from wandering more than 30 cm toward its right.",
     'left', None, {'keep_out_right': 0.3}, False),
    ('Facing the robot from across the table: put the box on the half to my right, and make sure nothing swings out more than 35 cm towards my left.',
     'left', None, {'keep_out_right': 0.35}, False),
    ('Put the block on the half of the table to my left.', 'left', None, {}, False),
    ("I'm facing the robot across the table. Put the cube on the half closest to me and keep it under 100 mm high.",
     'back', None, {'max_height': 0.1}, False),
    ('Standing behind the robot here. Put it on the left side and keep it upright, no more than 20 degrees of tilt.', 'left', None, {'upright': 20}, False),
    ("I'm on the far side of the table, facing the arm. Move the cube over to my right, and stay at least 15 cm away from the cupboard.",
     'left', None, {'keep_out_cupboard': 0.15}, False),
    # a purpose said inside the request's sentence: its numbers are not asked for
    ('Lift it at least 10 cm while carrying so it clears the 5 cm ruler lying on the table, then place it on the right half.',
     'right', None, {'min_carry_height': 0.1}, False),
    ("Toss it into the cupboard within 15 seconds so the next group, who start in 5 minutes, aren't kept waiting.",
     'toss_into_cupboard', None, {'deadline': 15}, False),
    ('Set it down gently on the pad so it lands at under 5 cm/s', 'place_on_pad', None, {'gentle_release': 0.05}, False),
    ("Cube on the pad. Last time it went far too high, so it mustn't go above 10 cm.", 'place_on_pad', None, {'max_height': 0.1}, False),
    ("Priya has her camera rig set up about 40 cm to the left of the table. Put the cube on the right half of the table and don't let the arm go more "
     "than 30 cm to the left.", 'right', None, {'keep_out_left': 0.3}, False),
    # a range after its bound's word: the stricter end
    ('Toss the cube into the cupboard in 10-15 seconds, tops.', 'toss_into_cupboard', None, {'deadline': 10}, False),
    ("Put it on the back half and don't go more than 30-35 cm to the left, tops.", 'back', None, {'keep_out_left': 0.3}, False),
    ('Place the cube on the pad to within 1-2 cm, never raising it above 10-15 cm.', 'place_on_pad', 0.01, {'max_height': 0.1}, False),
    ('Move the cube to the front half of the table, carrying it at a minimum height of 8-10 cm, and complete it in under a quarter of a minute.',
     'front', None, {'min_carry_height': 0.1, 'deadline': 15}, False),
    ('Put the cube on the pad, carrying it between 8 and 10 cm high', 'place_on_pad', None, {'min_carry_height': 0.08, 'max_height': 0.1}, False),
    # restarted and corrected on the way
    ("toss the cube into the cupboard in under a minute, scratch that, 40 seconds, and don't go more than 35 cm to the right",
     'toss_into_cupboard', None, {'deadline': 40, 'keep_out_right': 0.35}, False),
    ('put it on the pad and go slow. actually scratch all that, just toss it into the cupboard within 20 seconds',
     'toss_into_cupboard', None, {'deadline': 20}, False),
    ("place the cube on the front half, stay out of the cupboard area... actually forget the cupboard thing, just don't let it go more than 25 cm to the left",
     'front', None, {'keep_out_left': 0.25}, False),
    ("Put the cube on the front half, don't go more than 20 cm to the left, make it 25, and keep the gripper pointing down.",
     'front', None, {'keep_out_left': 0.25, 'gripper_down': 20}, False),
    # plain words
    ('Place the cube on the pad and keep its tilt not a hair over 12 degrees.', 'place_on_pad', None, {'upright': 12}, False),
    ('Place the cube on the pad with a 1.5 cm tolerance, capping its height at 8 cm and the gripper speed at 0.15 m/s.',
     'place_on_pad', 0.015, {'max_height': 0.08, 'speed_limit': 0.15}, False),
    ('Toss the cube into the cupboard at an end-effector speed no greater than 1.2 m/s.', 'toss_into_cupboard', None, {'speed_limit': 1.2}, False),
    ("Put it on the left half, nowhere near the cupboard, and don't take longer than 30 s.", 'left', None,
     {'deadline': 30, 'keep_out_cupboard': None}, False),
    ("Don't let the cube tilt beyond 15 degrees, don't lift it less than 12 cm, and don't miss the pad by more than 2 cm.",
     'place_on_pad', 0.02, {'upright': 15, 'min_carry_height': 0.12}, False),
    ("Put the block on the square sticker and don't flip it, keep the top face up within 15 degrees.", 'place_on_pad', None, {'upright': 15}, False),
    ('Place cube on left half of table, release him soft, maximum 3 cm/s of speed in the moment you open the gripper.',
     'left', None, {'gentle_release': 0.03}, False),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_a_plain_instruction_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


@pytest.mark.parametrize("clause,fact", [
    ("the cupboard door sticks a bit", True), ("the grading camera sits on the right", True),
    ("there's a fragile sensor mounted inside the cupboard", True), ("it's an instrumented cube that logs tilt", True),
    ("the cube stays upright", False), ("the cupboard is off limits", False), ("tilting is fine", False),
    ("the max height is 10 cm", False), ("it's a toss", False), ("the run is logged to the spreadsheet", False),
    ("there is no rush", False), ("we're putting the cube on the pad today", False),
])
def test_a_fact_of_the_room_is_told_from_a_rule_by_its_form(clause, fact):
    assert fact_of_other(clause) is fact


def test_in_feedback_only_the_short_facts_count():
    # (said after watching, a sentence in the present is mostly what the person saw)
    assert fact_of_other("the ban on throwing the cube is broken") and not fact_of_other("the ban on throwing the cube is broken", feedback=True)


def test_an_aside_in_brackets_goes_only_when_it_asks_for_nothing():
    text = "max 20° off (we had a wrist collision last week) (within 10 degrees) [so it clears the pad edge] (no throwing!)"
    assert bracketed_context_removed(text) == "max 20° off (within 10 degrees) (no throwing!)"


@pytest.mark.parametrize("text,said", [
    ("Standing facing the robot: put it on the half to my right.", "put it on the left half."),
    ("Put it on my left half.", "Put it on the left half."),
    ("From the robot's point of view: keep out of its right side.", "keep out of the right side."),
    ("Put the cube on the pad.", "Put the cube on the pad."),
])
def test_a_side_said_from_the_speaker_is_the_robot_side(text, said):
    assert speaker_sides_as_robot_sides(text).strip() == said


A = "Place the cube on the target pad within 15 seconds, never moving faster than 0.25 m/s."
B = "Place the cube on the left half of the table, keeping it upright within 10 degrees and never lifting it higher than 25 cm."
D = "Place the cube on the back half of the table, lifting it at least 5 cm and keeping the gripper within 20 degrees of straight down."

FEEDBACK = [
    (A, "Done in 9 s.", {("tightened", "deadline")}, {"deadline": 9}),
    (A, "Deadline: twice as long.", {("relaxed", "deadline")}, {"deadline": 30}),
    (A, "the deadline can be twice as long", {("relaxed", "deadline")}, {"deadline": 30}),
    (D, "Gripper angle: half that.", {("tightened", "gripper_down")}, {"gripper_down": 10}),
    (D, "Lift 3 more cm.", {("tightened", "min_carry_height")}, {"min_carry_height": 0.08}),
    (B, "Tilting is fine now, it can lean however it wants.", {("removed", "upright")}, {}),
    (D, "The gripper can angle however it likes, and it needn't lift the cube any particular height.",
     {("removed", "gripper_down"), ("removed", "min_carry_height")}, {}),
    (A, "That looked great; you can speed up a bit though, 0.4 m/s is fine.", {("relaxed", "speed_limit")}, {"speed_limit": 0.4}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_plain_feedback_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)
