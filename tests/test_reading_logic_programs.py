"""Reading logic-programming and specification-language notation: Prolog / Datalog facts (``max_tilt(10).``,
``goal(on(cube, pad)).``, a bare atom a flag), denials and ASP constraints (``:- height(cube, H), H > 0.1.``: what
must never hold), rules whose head names a violation, units wrapping numbers (``cm(1)``, ``minutes(2)``); OCL
invariants and pre/post conditions; Alloy facts, predicates and assertions (``sig`` declarations skipped); and
feedback that edits the program: *retract(X).*, *assert(X).*, *replace X with Y*, *inv: ... (was ...)*."""
from __future__ import annotations

import pytest

from prism.errors import InstructionError
from prism.intent import compile_instruction
from prism.intent.check import check_intent
from prism.personalize.logic_programs import logic_as_words
from test_reading_registers import check_feedback, check_instruction

INSTRUCTIONS = [
    # Prolog facts: the goal, bounds by their names, units wrapping numbers, a bare atom a flag
    ("target(on(cube, pad)). limit(speed, 0.3). within(seconds(20)).", 'place_on_pad', None, {'speed_limit': 0.3, 'deadline': 20}, False),
    ("goal(in_region(cube, right)). max_height(0.3). min_lift(0.1). gentle_release.", 'right', None,
     {'max_height': 0.3, 'min_carry_height': 0.1, 'gentle_release': None}, False),
    ("goal(on(cube, pad)). tolerance(cm(2)). max_gripper_angle(deg(15)). deadline(minutes(1.5)).", 'place_on_pad', 0.02,
     {'gripper_down': 15, 'deadline': 90}, False),
    ("goal(on(cube, pad)). max_tilt(rad(0.2)). no_toss.", 'place_on_pad', None, {'upright': 11.46}, False),
    ("goal(region(back)). keep_out(cupboard, radius_m(0.2)). max_speed(cm_per_s(12)).", 'back', None,
     {'keep_out_cupboard': 0.2, 'speed_limit': 0.12}, False),
    # denials: the body must never hold; its bindings name the quantity, a condition the phase
    (":- not on(cube, pad). :- tossed(cube).", 'place_on_pad', None, {}, False),
    ("goal(in(cube, cupboard)). :- time(T), T > 15.", 'toss_into_cupboard', None, {'deadline': 15}, False),
    ("goal(region(front)). :- carrying(cube), height(cube, H), H < 0.05.", 'front', None, {'min_carry_height': 0.05}, False),
    ("goal(in_region(cube, left)). :- pos_y(cube, Y), Y < -0.3.", 'left', None, {'keep_out_right': 0.3}, False),
    ("goal(on(cube,pad)).\nviolation :- speed(gripper, V), V > 0.25.", 'place_on_pad', None, {'speed_limit': 0.25}, False),
    # OCL invariants and post conditions: paths and camelCase names by their words
    ("context Task inv: self.speed <= 0.2 and self.goal = #right", 'right', None, {'speed_limit': 0.2}, False),
    ("context PickPlace::run() post: self.cube.location = #pad and self.duration <= 40", 'place_on_pad', None, {'deadline': 40}, False),
    ("context Task inv SafeSpeed: self.maxSpeed <= 0.1\ncontext Task inv: self.target = Region::back", 'back', None, {'speed_limit': 0.1}, False),
    ("context T inv: self.goal = #front and self.gripper.angleFromDownDeg <= 20 and self.maxCarryHeight >= 0.07", 'front', None,
     {'gripper_down': 20, 'min_carry_height': 0.07}, False),
    # Alloy: facts, predicates, assertions, quantifiers over time; a signature is a declaration
    ("one sig Run { goal: Region } fact { Run.goal = Back } fact { all t: Time | tilt[t] < 15 }", 'back', None, {'upright': 15}, False),
    ("pred done { cubeOn[Pad] } fact { always gripperSpeed < 0.2 } assert noToss { no t: Time | thrown[t] }", 'place_on_pad', None,
     {'speed_limit': 0.2}, False),
    ("fact { finalRegion = Front } fact { all t: Time | gripperOffVerticalDeg[t] <= 30 }", 'front', None, {'gripper_down': 30}, False),
    # what the reader has no word for is reported
    ("goal(on(cube, pad)). max_speed(0.2). led(green).", 'place_on_pad', None, {'speed_limit': 0.2}, True),
    ("goal(region(front)). max_grip_force(newton(5)).", 'front', None, {}, True),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_a_logic_program_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


@pytest.mark.parametrize("text", [
    "goal(region(left)). :- pos_y(cube, Y), Y > 0.0.",          # the whole left side kept out of
    "goal(inside(cube, cupboard)). :- tossed(cube).",            # the cupboard only by a toss
    "goal(on(cube, pad)). deadline(0.5).",
])
def test_an_impossible_program_is_refused(text):
    with pytest.raises(InstructionError):
        check_intent(compile_instruction(text))


def test_clauses_become_sentences_and_prose_and_code_are_left_alone():
    assert logic_as_words("goal(on(cube, pad)). :- tossed(cube).") == "put the cube on the target pad. never toss it."
    assert logic_as_words("retract(max_tilt(10)).") == "drop the upright constraint."
    for text in ('robot.run(goal="pad", max_speed=0.2)', "arm.setMaxTiltDeg(10); arm.place()", "place_cube(pad, speed=0.2)",
                 "Put the cube(s) on the pad (slowly).", "Require: tilt(t) < 10 deg for all t.", "def plan(goal): return goal(pad)",
                 "Keep it low (not too low (5 cm)).", "goal: pad. speed: 0.2.", "Let h(t) be the height; require h(t) <= 0.18 m."):
        assert logic_as_words(text) == text


A = "Place the cube on the target pad within 15 seconds, never moving faster than 0.25 m/s."
B = "Place the cube on the left half of the table, keeping it upright within 10 degrees and never lifting it higher than 25 cm."
D = "Place the cube on the back half of the table, lifting it at least 5 cm and keeping the gripper within 20 degrees of straight down."

FEEDBACK = [
    (A, "retract(deadline(15)).", {('removed', 'deadline')}, {}),
    (A, "assertz(max_tilt(12)).", {('added', 'upright')}, {'upright': 12}),
    (A, "change speed_limit(0.25) to speed_limit(0.1).", {('tightened', 'speed_limit')}, {'speed_limit': 0.1}),
    (A, "retract(deadline(15)). assert(deadline(30)).", {('relaxed', 'deadline')}, {'deadline': 30}),
    (A, "post: self.duration <= 30 (was 15)", {('relaxed', 'deadline')}, {'deadline': 30}),
    (B, "replace max_tilt(10) with max_tilt(5)", {('tightened', 'upright')}, {'upright': 5}),
    (B, "inv: self.goal.region = #right (was #left)", {('set', 'goal')}, {'goal': 'right'}),
    (B, "retract(max_height(25)), replace max_tilt(10) with max_tilt(15).", {('removed', 'max_height'), ('relaxed', 'upright')}, {'upright': 15}),
    (D, "assert(max_height_cm(20)).", {('added', 'max_height')}, {'max_height': 0.2}),
    (D, "inv: self.gripperDownAngle <= 10 (was 20)", {('tightened', 'gripper_down')}, {'gripper_down': 10}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_feedback_on_a_logic_program_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)
