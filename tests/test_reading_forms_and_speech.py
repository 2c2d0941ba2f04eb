"""Reading an HTML form's filled-in state, a request sent to the robot's web API (its query string,
a curl command's body, a POST's JSON) or written as the call itself (GraphQL, protobuf text, a
Python call, environment variables), a form's unticked boxes and removals; what a speaker takes
back as they talk (a number, a place, a verb or a whole clause corrected or withdrawn) and what a
chat's writer edits (struck out, *s/a/b/*, a starred word, *edit: ...*); numbers said digit by digit; a
bare value said right after the comparative it sets."""
from __future__ import annotations

import pytest

from prism.errors import InstructionError
from prism.intent import compile_instruction
from prism.intent.check import check_intent
from prism.personalize.corrections import clauses_taken_back, numbers_taken_back
from prism.personalize.structured import structured_as_lines
from test_reading_registers import check_feedback, check_instruction

INSTRUCTIONS = [
    # an HTML form as the browser would submit it
    ('<select name="target"><option>cupboard</option><option selected value="back">Back half</option></select> '
     '<label>Top speed</label><input name="speed_limit" value="15"> cm/s',
     'back', None, {'speed_limit': 0.15}, False),
    ('<input type="radio" name="goal" value="pad"> Pad <input type="radio" name="goal" value="right" checked> Right half '
     '<input type="checkbox" name="upright" checked> Keep upright <input type="checkbox" name="no_toss"> No throwing',
     'right', None, {'upright': None}, False),
    ('<form><input type="hidden" name="goal" value="pad"><label>Deadline (s)</label><input type="number" name="deadline" value="50"><label>Tilt (&deg;)</label>'
     '<input name="max_tilt" value="12"><button type="submit">Go</button></form>',
     'place_on_pad', None, {'deadline': 50, 'upright': 12}, False),
    ('<input type="hidden" name="goal" value="front"><textarea name="notes">and set it down gently please</textarea>',
     'front', None, {'gentle_release': None}, False),
    ('<input name="goal" value="pad"><input name="tilt_max_rad" value="0.1745">', 'place_on_pad', None, {'upright': 10}, False),
    ('<input name="goal" value="left"><input type="checkbox" name="keep_out_cupboard" checked> '
     '<label>Radius</label><input name="keep_out_radius_m" value="0.3">', 'left', None, {'keep_out_cupboard': 0.3}, False),
    # a request to the robot's web API
    ("http://10.0.0.7:8080/api/task?goal=front&speed_mps=0.2&deadline_s=45", 'front', None, {'speed_limit': 0.2, 'deadline': 45}, False),
    ("curl -s -X POST http://robot/api/run --data 'goal=pad&max_height_cm=18'", 'place_on_pad', None, {'max_height': 0.18}, False),
    ('PUT /v2/jobs {"goal": "right", "deadline": {"value": 1, "unit": "min"}}', 'right', None, {'deadline': 60}, False),
    ("Keep it slow. GET /run?goal=back&speed=120mm%2Fs", 'back', None, {'speed_limit': 0.12}, False),
    # the call itself
    ('mutation { startJob(target: REGION_BACK, limits: {maxTiltDeg: 8, timeLimitS: 40}) { jobId } }',
     'back', None, {'upright': 8, 'deadline': 40}, False),
    ('{"jsonrpc": "2.0", "method": "task.start", "params": {"goal": "right", "maxSpeedCmS": 15}, "id": 3}',
     'right', None, {'speed_limit': 0.15}, False),
    ('goal: PLACE_ON_PAD  max_height { value: 18 unit: CENTIMETERS }  deadline { seconds: 25 }',
     'place_on_pad', None, {'max_height': 0.18, 'deadline': 25}, False),
    ('httpx.post("http://arm.local/jobs", json={"goal": "front", "gripperDown": {"maxAngleDeg": 15}, "noToss": True})',
     'front', None, {'gripper_down': 15}, False),
    ('arm.execute(goal="left", avoid={"region": "cupboard", "radius_m": 0.25})', 'left', None, {'keep_out_cupboard': 0.25}, False),
    ("GOAL=front MAX_SPEED_MPS=0.3 DEADLINE_MIN=1 python run_task.py", 'front', None, {'speed_limit': 0.3, 'deadline': 60}, False),
    # a chat's self-edits
    ("put it on the back half, keep it under ~~25 cm~~ 18 cm", 'back', None, {'max_height': 0.18}, False),
    ("put it on the pad within 3 cm of the middle, tilt under 15 degrees\n~~tilt under 15 degrees~~", 'place_on_pad', 0.03, {}, False),
    ("put it on the front half within 20 s\ns/20/35/", 'front', None, {'deadline': 35}, False),
    ("put it on the lfet half\n*left", 'left', None, {}, False),
    ("put it on the front half of the table\n*back half", 'back', None, {}, False),
    ("put it on the pad in 40 seconds\nedit: make that 25 s", 'place_on_pad', None, {'deadline': 25}, False),
    ("put it on the right half, never above 150 cm\ntypo: 15 cm not 150", 'right', None, {'max_height': 0.15}, False),
    ("put it on the left half, lift it at least 8 cm, keep it upright\n(ignore the lift part)", 'left', None, {'upright': None}, False),
    ("put it on the front half\nwait I meant the back half not the front", 'back', None, {}, False),
    # numbers said digit by digit
    ("Place it on the pad, time limit four five seconds, tilt at most one five degrees", 'place_on_pad', None,
     {'deadline': 45, 'upright': 15}, False),
    ("Place it on the back half, speed not above zero decimal two metres per second", 'back', None, {'speed_limit': 0.2}, False),
    # a form's boolean said false is no rule
    ("goal: back; tossing allowed; deadline: 30", 'back', None, {'deadline': 30}, False),
    # what a speaker takes back
    ("Put it on the right half, no wait, the left half.", 'left', None, {}, False),
    ("Place it on the pad, or rather the back half, within 20 seconds.", 'back', None, {'deadline': 20}, False),
    ("Carry it to the front half and don't go past 25 cm to the left, sorry, I mean to the right.",
     'front', None, {'keep_out_right': 0.25}, False),
    ("Put it on the pad within 2 cm of the middle, I mean 1.", 'place_on_pad', 0.01, {}, False),
    ("Place it on the back half within twenty seconds, no, thirty.", 'back', None, {'deadline': 30}, False),
    ("Place it on the back half within twenty, no, 35 seconds.", 'back', None, {'deadline': 35}, False),
    ("Put it on the pad in 20 seconds. Sorry, I meant 40 seconds.", 'place_on_pad', None, {'deadline': 40}, False),
    ("Throw it, I mean place it, on the back half.", 'back', None, {}, False),
    ("Put it on the pad and keep it below 15 cm high, scratch that, and finish in 30 seconds.",
     'place_on_pad', None, {'deadline': 30}, False),
    ("Toss it in the cupboard. Don't throw it too hard... actually throwing hard is fine.", 'toss_into_cupboard', None, {}, False),
    ("Put it on the pad, and tilt, max 15 degrees.", 'place_on_pad', None, {'upright': 15}, False),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_a_form_a_web_request_or_a_self_correcting_speaker_reads_as_a_careful_reader_would(text, goal, tolerance, constraints,
                                                                                           reported):
    check_instruction(text, goal, tolerance, constraints, reported)


@pytest.mark.parametrize("text,no_toss", [
    ("goal: pad\nupright: false\nno_toss: true", True),
    ("goal: pad\nno_toss: false", False),
    ("Put it on the pad, no tossing, no, actually, keep that no tossing rule.", True),
    ("Put it on the pad. Don't throw it. Scratch that.", False),
])
def test_a_flag_said_false_or_withdrawn_is_no_rule(text, no_toss):
    kinds = {c.kind for c in compile_instruction(text).constraints}
    assert ("no_toss" in kinds) == no_toss and "upright" not in kinds, (text, kinds)


@pytest.mark.parametrize("text", [
    # a placeholder left selected chooses no goal
    '<select name="goal"><option selected disabled>Pick one</option><option>pad</option></select>'
    '<input name="max_speed" value="0.2"> m/s',
    # a ticked box that forbids the goal it is sent with
    '<input type="hidden" name="goal" value="toss_into_cupboard"><input type="checkbox" name="no_toss" checked>',
    # a toss kept after a false start, with flying forbidden
    "Don't throw it... actually no, throw it into the cupboard, but it must never fly free.",
])
def test_an_impossible_form_or_spoken_request_is_refused(text):
    with pytest.raises(InstructionError):
        check_intent(compile_instruction(text))


def test_a_form_is_read_as_submitted_and_a_request_as_its_fields():
    lines = structured_as_lines('<input type="checkbox" name="upright"> <input type="radio" name="goal" value="left">'
                                '<input type="radio" name="goal" value="back" checked><input name="v" value="3" data-unit="cm/s">')
    assert lines.split("\n") == ["upright: false", "goal: back", "v: 3 cm/s"]
    assert structured_as_lines("see https://robot.local/run?goal=pad&deadline=9 now") == "see\ngoal: pad\ndeadline: 9\nnow"
    # prose with angle brackets and no form control is left to the other readers
    assert structured_as_lines("keep it < 10 cm and > 2 cm") == "keep it < 10 cm and > 2 cm"


def test_what_is_taken_back_is_gone_and_what_replaced_it_stands_where_it_was_said():
    assert numbers_taken_back("within 3 cm of the centre, actually 2 cm, please") == "within 2 cm of the centre, please"
    assert numbers_taken_back("in forty seconds, I mean 50") == "in forty seconds, I mean 50"   # (words: read later)
    assert numbers_taken_back("in 40 seconds, I mean fifty") == "in 50 seconds"
    assert clauses_taken_back("put it on the left, no wait, the right half") == "put it on the right half"
    assert clauses_taken_back("keep it under 20 cm, scratch that, and go") == "and go"
    # feedback keeps the withdrawn clause for the intent editor, its marker said as one clause
    assert clauses_taken_back("drop the tilt rule. Actually, no, leave it", feedback=True) == \
        "drop the tilt rule, actually no, leave it"
    # a correction of a number changes no place, and an "actually" about another thing takes nothing back
    assert clauses_taken_back("put it on the pad within a minute. Actually make it two.") == \
        "put it on the pad within a minute. Actually make it two."


A = "Place the cube on the target pad within 15 seconds, never moving faster than 0.25 m/s."
B = "Place the cube on the left half of the table, keeping it upright within 10 degrees and never lifting it higher than 25 cm."

FEEDBACK = [
    # a form's and a web request's edits
    (A, '<input name="max_speed" value="0.1">', {('tightened', 'speed_limit')}, {'speed_limit': 0.1}),
    (B, '<input type="checkbox" name="upright"> Upright <input type="checkbox" name="max_height" checked> Height cap',
     {('removed', 'upright')}, {}),
    (A, '<select name="goal"><option>pad</option><option selected>front half</option></select>', {('set', 'goal')},
     {'goal': 'front'}),
    (B, 'PATCH /intent {"remove": ["upright"], "set": {"max_height_cm": 20}}', {('removed', 'upright'), ('tightened', 'max_height')},
     {'max_height': 0.2}),
    (A, "https://robot.local/feedback?deadline_s=20", {('relaxed', 'deadline')}, {'deadline': 20}),
    (B, "max_height: remove", {('removed', 'max_height')}, {}),
    (B, "remove: upright, max_height", {('removed', 'upright'), ('removed', 'max_height')}, {}),
    (B, "upright: off", {('removed', 'upright')}, {}),
    (A, 'mutation { updateIntent(set: {deadlineS: 25}) { ok } }', {('relaxed', 'deadline')}, {'deadline': 25}),
    (A, "DEADLINE_S=10 ./rerun.sh", {('tightened', 'deadline')}, {'deadline': 10}),
    (B, 'PUT /intent/constraints/max_height {"max_height_m": 0.2}', {('tightened', 'max_height')}, {'max_height': 0.2}),
    # a chat's self-edits
    (A, "never faster than ~~0.2~~ 0.1 m/s", {('tightened', 'speed_limit')}, {'speed_limit': 0.1}),
    (A, "s/15 seconds/20 seconds/", {('relaxed', 'deadline')}, {'deadline': 20}),
    (B, "s/25 cm/30 cm/ for the height cap", {('relaxed', 'max_height')}, {'max_height': 0.3}),
    (A, "make it 10 s. edit: no, 12 s", {('tightened', 'deadline')}, {'deadline': 12}),
    (B, "drop the tilt rule ~~and the height cap~~", {('removed', 'upright')}, {}),
    (A, "give it 30 seconds -- actually ignore that, 15 is fine", set(), {}),
    # a height's cap set by its noun, and a side's distance let out after a comparative
    (B, "bring the height down to 18 cm", {('tightened', 'max_height')}, {'max_height': 0.18}),
    (B, "raise the height limit to 30 cm", {('relaxed', 'max_height')}, {'max_height': 0.3}),
    ("Place the cube on the front half of the table, never going more than 25 cm to the right of the centre line.",
     "it can go a bit further to the right, up to 40 cm", {('relaxed', 'keep_out_right')}, {'keep_out_right': 0.4}),
    # a value said right after the comparative it sets
    (A, "slower, like 0.2", {('tightened', 'speed_limit')}, {'speed_limit': 0.2}),
    (A, "it's too quick, put it at 0.15", {('tightened', 'speed_limit')}, {'speed_limit': 0.15}),
    (B, "it can go higher, like 35 centimetres", {('relaxed', 'max_height')}, {'max_height': 0.35}),
    (A, "less time, 12 seconds, and slower, 0.2", {('tightened', 'deadline'), ('tightened', 'speed_limit')},
     {'deadline': 12, 'speed_limit': 0.2}),
    # what is taken back
    (B, "lose the tilt rule. Actually, no, keep it as it is.", set(), {}),
    (B, "lower the height to 20 cm. Never mind, it's fine.", set(), {}),
    (A, "um, slower, like 0.2, no, 0.1", {('tightened', 'speed_limit')}, {'speed_limit': 0.1}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_feedback_from_a_form_or_a_self_correcting_speaker_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)
