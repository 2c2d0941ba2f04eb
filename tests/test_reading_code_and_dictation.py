"""Reading client code pasted as the request, in any curly-brace language (named fields, setter and
builder chains, enum members, a constraint's constructor, durations as calls, feedback as member
assignments and deletes), and a dictated request whose words speech-to-text heard as their
sound-alikes."""
from __future__ import annotations

import pytest

from prism.errors import InstructionError
from prism.intent import compile_instruction
from prism.intent.check import check_intent
from prism.personalize.homophones import homophones_undone
from prism.personalize.source_code import program_code_as_words
from test_reading_registers import check_feedback, check_instruction

INSTRUCTIONS = [
    # client code
    ("await arm.place({ target: 'back', maxTiltDeg: 12, timeoutSec: 50 });", 'back', None, {'upright': 12, 'deadline': 50}, False),
    ("Job job = Job.builder().goal(Goal.RIGHT_HALF).maxHeightCm(20).noToss(true).build();",
     'right', None, {'max_height': 0.2}, False),
    ("var spec = new PickSpec { Destination = Destination.Pad, ToleranceMm = 15, SpeedLimitMps = 0.25 };",
     'place_on_pad', 0.015, {'speed_limit': 0.25}, False),
    ("val job = placeJob { goal = Goal.FRONT_HALF; upright = Upright(maxTiltDeg = 8.0) }", 'front', None, {'upright': 8}, False),
    ("client.run(Goal.LeftHalf, limits = listOf(KeepOut.Right(boundaryCm = 30)))", 'left', None, {'keep_out_right': 0.3}, False),
    ("await robot.Submit(new Order { Goal = Goal.Back, Deadline = TimeSpan.FromSeconds(35) });", 'back', None, {'deadline': 35}, False),
    ("robot.goal('front').minLift('6cm').maxSpeed(0.3).go();", 'front', None, {'min_carry_height': 0.06, 'speed_limit': 0.3}, False),
    # a dictated request, its sound-alikes undone
    ("put the cube on the pad with a tolerance of three sent a meters", 'place_on_pad', 0.03, {}, False),
    ("place it in the left have of the table and keep the tilt less then twelve degrease", 'left', None, {'upright': 12}, False),
    ("toss it into the cup bored with in twenty seconds", 'toss_into_cupboard', None, {'deadline': 20}, False),
    ("put it on the back half and left it at least ate centimeters", 'back', None, {'min_carry_height': 0.08}, False),
    ("put it on the pat and keep the speed under point to meters per second", 'place_on_pad', None, {'speed_limit': 0.2}, False),
    ("put it on the front half and keep the grip her pointing down", 'front', None, {'gripper_down': None}, False),
    ("put it on the rite half and get it done in for tea five seconds", 'right', None, {'deadline': 45}, False),
    ("put it on the back half, don't let it go hire than twenty sent a meters", 'back', None, {'max_height': 0.2}, False),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_client_code_or_a_dictated_request_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


@pytest.mark.parametrize("text", [
    "await robot.run({ goal: 'cupboard', noToss: true });",
    "lift it at least twenty sent a meters but don't let it go hire than ten sent a meters, then put it on the pad",
])
def test_impossible_code_or_dictation_is_refused(text):
    with pytest.raises(InstructionError):
        check_intent(compile_instruction(text))


def test_code_is_said_as_its_fields_and_prose_is_left_alone():
    assert program_code_as_words("task.setDeadlineSec(12); intent.speedLimit = 0.2;") == "deadline_sec: 12\nspeed_limit = 0.2"
    # the last assignment of a field is the one that holds
    assert program_code_as_words("cfg.maxHeight = 0.1; cfg.maxHeight = 0.3;") == "max_height = 0.3"
    for prose in ("Put it on the pad. Then stop.", "keep it upright (within 10 degrees)", "goal: pad; max speed: 0.2 m/s"):
        assert program_code_as_words(prose) == prose
    # a sound-alike is undone only where it cannot be meant
    assert homophones_undone("ten sent a meters") == "ten centimetres"
    assert homophones_undone("I sent a message to the team") == "I sent a message to the team"
    assert homophones_undone("he left it on the desk") == "he left it on the desk"


A = "Place the cube on the target pad within 15 seconds, never moving faster than 0.25 m/s."
B = "Place the cube on the left half of the table, keeping it upright within 10 degrees and never lifting it higher than 25 cm."
D = "Place the cube on the back half of the table, lifting it at least 5 cm and keeping the gripper within 20 degrees of straight down."

FEEDBACK = [
    (A, "intent.maxSpeedMps = 0.1;", {('tightened', 'speed_limit')}, {'speed_limit': 0.1}),
    (B, "delete intent.upright;", {('removed', 'upright')}, {}),
    (A, "job.setTimeoutSec(25)", {('relaxed', 'deadline')}, {'deadline': 25}),
    (D, "limits.minCarryHeight = 0.09; limits.minCarryHeight = 0.05; // undo", set(), {}),
    (B, "constraints.push({ kind: 'no_toss' })", {('added', 'no_toss')}, {}),
    (A, "slow down two point one two meters per second", {('tightened', 'speed_limit')}, {'speed_limit': 0.12}),
    (B, "make it lower, under twenty sent a meters", {('tightened', 'max_height')}, {'max_height': 0.2}),
    (D, "lift it at lease eight sent a meters", {('tightened', 'min_carry_height')}, {'min_carry_height': 0.08}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_feedback_as_code_or_dictation_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)
