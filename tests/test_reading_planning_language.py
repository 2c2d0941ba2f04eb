"""Reading AI-planning notation (PDDL / PDDL3): ``(:goal ...)`` as the goal, ``(:constraints ...)`` as its rules,
``always`` / ``sometime`` / ``within T`` / ``at end`` / ``forall`` / ``imply`` / ``at-release`` / ``not`` / ``or``,
predicates and functions by the words in their names (on / in / at a place, tilt / angle, speed / velocity,
height / z / carry-height, y / left-of-centre, the distance to the cupboard or the pad, tossed / thrown),
bare numbers in SI units unless a unit is attached or glossed; and feedback that edits the problem file:
*change / replace X to / with Y*, *Y instead of X*, *remove X from :constraints*, *add X to :constraints*."""
from __future__ import annotations

import pytest

from prism.errors import InstructionError
from prism.intent import compile_instruction
from prism.intent.check import check_intent
from prism.personalize.planning_language import pddl_as_words
from test_reading_registers import check_feedback, check_instruction

INSTRUCTIONS = [
    # the goal's conjuncts, a forall over time, a bound at the end as the pad's tolerance
    ("(:goal (and (on cube pad) (forall (?t) (< (tilt cube ?t) 12))))", 'place_on_pad', None, {'upright': 12}, False),
    ("(:goal (and (on cube pad) (at end (<= (xy-distance cube pad-centre) 0.02)))) (:constraints (always (< (height cube) 0.15)))",
     'place_on_pad', 0.02, {'max_height': 0.15}, False),
    # within T as a deadline; the cupboard is reached by a toss
    ("(:goal (inside cube cupboard)) (:constraints (and (always (< (velocity end-effector) 0.15)) (within 25 (in cube cupboard))))",
     'toss_into_cupboard', None, {'speed_limit': 0.15, 'deadline': 25}, False),
    ("(:goal (at end (on cube right-half))) (:constraints (within 1.5 min (on cube right-half)))", 'right', None, {'deadline': 90}, False),
    ("(:goal (thrown-into cube cupboard)) (:constraints (within 8s (in cube cupboard)))", 'toss_into_cupboard', None, {'deadline': 8}, False),
    # a whole problem file: its frame (:domain, :objects, :init) is no request
    ("(define (problem p2) (:domain table) (:objects cube - block) (:init (on cube table)) (:goal (on cube front-half)) "
     "(:constraints (and (always (< (speed gripper) 0.3)) (always (>= (distance gripper cupboard) 0.12)))))",
     'front', None, {'speed_limit': 0.3, 'keep_out_cupboard': 0.12}, False),
    # a gripper's angle from straight down, the cube's tilt, a unit glued on, in the name, or in the gloss
    ("(:goal (on cube back-half)) (:constraints (and (always (< (angle-from-down gripper) 25)) (always (<= (incline cube) 15deg))))",
     'back', None, {'gripper_down': 25, 'upright': 15}, False),
    ("(:goal (on cube pad)) (:constraints (always (< (height-cm cube) 20)))", 'place_on_pad', None, {'max_height': 0.2}, False),
    ("(:goal (in cube cupboard)) (:constraints (always (< (speed gripper) 20)))  ; cm", 'toss_into_cupboard', None, {'speed_limit': 0.2}, False),
    ("(:goal (on cube pad)) (:constraints (always (< (tilt cube) 0.2 rad)))", 'place_on_pad', None, {'upright': 11.46}, False),
    # sides of the centre line (left is +y), a carry height after the grasp, a release's speed
    ("(:goal (on cube left-half)) (:constraints (always (< (right-of-centre gripper) 0.25)))", 'left', None, {'keep_out_right': 0.25}, False),
    ("(:goal (on cube pad)) (:constraints (always (< (abs (y gripper)) 0.35)))", 'place_on_pad', None,
     {'keep_out_left': 0.35, 'keep_out_right': 0.35}, False),
    ("(:goal (on cube pad)) (:constraints (always (imply (holding gripper cube) (>= (height cube) 0.06))))", 'place_on_pad', None,
     {'min_carry_height': 0.06}, False),
    ("(:goal (on cube front-half)) (:constraints (and (sometime-after (grasped cube) (> (z cube) 0.05)) (at-release (< (speed cube) 0.04))))",
     'front', None, {'min_carry_height': 0.05, 'gentle_release': 0.04}, False),
    # a time bound, a preference, an infix comparison, states named by a predicate
    ("(:goal (on cube pad)) (:constraints (and (always (< (total-time) 25)) (preference slow (always ((speed gripper) < 0.2)))))",
     'place_on_pad', None, {'deadline': 25, 'speed_limit': 0.2}, False),
    ("(:goal (on cube back-half)) (:constraints (and (always (upright cube)) (always (pointing-down gripper))))", 'back', None,
     {'upright': None, 'gripper_down': None}, False),
    # what the reader has no word for is reported: a choice, a count
    ("(:goal (on cube pad)) (:constraints (always (or (< (speed gripper) 0.1) (< (height cube) 0.05))))", 'place_on_pad', None, {}, True),
    ("(:goal (and (on cube right-half) (= (times-completed) 2)))", 'right', None, {}, True),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_a_pddl_problem_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


@pytest.mark.parametrize("text", [
    "(:goal (tossed-into cube cupboard)) (:constraints (always (not (airborne cube))))",          # into the cupboard only by a toss
    "(:goal (on cube pad)) (:constraints (and (always (< (height cube) 0.2)) (sometime (> (carry-height cube) 0.3))))",
    "(:constraints (always (< (speed gripper) 0.2)))",                                              # no goal
])
def test_an_impossible_problem_is_refused(text):
    with pytest.raises(InstructionError):
        check_intent(compile_instruction(text))


def test_s_expressions_become_sentences_and_prose_in_parentheses_is_left_alone():
    assert pddl_as_words("(:goal (on cube pad)) (:constraints (always (not (tossed cube))))") == (
        "put the cube on the target pad; never toss it")
    assert pddl_as_words("remove (always (< (tilt cube) 10)) from :constraints") == "drop the upright constraint"
    for text in ("Put it on the pad (about 20 cm from the edge), see (Fig. 2).", "Keep it low (not too low (5 cm)).",
                 "Place it on the left half (left side), no tossing (no toss).", "Keep the speed low (< 0.2 m/s).",
                 "f(x) = (x + 1) (x - 1)", "Put it (on the pad) carefully"):
        assert pddl_as_words(text) == text


A = "Place the cube on the target pad within 20 seconds, never moving faster than 0.3 m/s."
B = "Place the cube on the right half of the table, keeping it upright within 12 degrees and never lifting it higher than 20 cm."
C = "Toss the cube into the cupboard within 10 seconds, never going more than 25 cm to the left of the centre line."
D = "Place the cube on the front half of the table, lifting it at least 4 cm and keeping the gripper within 25 degrees of straight down."

FEEDBACK = [
    (A, "tighten (within 20 (on cube pad)) to (within 8 (on cube pad))", {('tightened', 'deadline')}, {'deadline': 8}),
    (A, "(always (< (speed gripper) 0.3)) should become (always (< (speed gripper) 0.4))", {('relaxed', 'speed_limit')}, {'speed_limit': 0.4}),
    (A, "drop (within 20 (on cube pad)) from :constraints", {('removed', 'deadline')}, {}),
    (B, "delete (always (< (tilt cube) 12))", {('removed', 'upright')}, {}),
    (B, "swap :goal (on cube right-half) for (on cube back-half), keep :constraints", {('set', 'goal')}, {'goal': 'back'}),
    (B, "in :constraints, replace (< (height cube) 0.2) with (< (height cube) 0.3)", {('relaxed', 'max_height')}, {'max_height': 0.3}),
    (C, "update (< (left-of-centre gripper) 0.25) to (< (left-of-centre gripper) 0.15)", {('tightened', 'keep_out_left')},
     {'keep_out_left': 0.15}),
    (C, "remove (within 10 (in cube cupboard)) and (always (< (left-of-centre gripper) 0.25))",
     {('removed', 'deadline'), ('removed', 'keep_out_left')}, {}),
    (C, "I thought about changing (within 10 (in cube cupboard)) to (within 20 (in cube cupboard)), but it is fine as it is", set(), {}),
    (D, "append (always (< (height cube) 0.3)) to the :constraints section", {('added', 'max_height')}, {'max_height': 0.3}),
    (D, "use (always (< (angle-from-down gripper) 35)) instead of (always (< (angle-from-down gripper) 25))",
     {('relaxed', 'gripper_down')}, {'gripper_down': 35}),
    (D, "relax (sometime (>= (carry-height cube) 0.04)) to (sometime (>= (carry-height cube) 0.02)) and add (always (not (thrown cube)))",
     {('relaxed', 'min_carry_height'), ('added', 'no_toss')}, {'min_carry_height': 0.02}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_feedback_on_a_problem_file_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)
