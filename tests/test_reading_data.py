"""Reading requests pasted as data (a nested YAML block, a JSON object, a TOML or INI file, a SQL
query or a spreadsheet condition), a quest log and a briefing, a safety inspector's hedged
affirmatives and doubled negatives, a theatre director's blocking, literal Italian and Russian;
feedback as SQL or config edits, a doctor's orders, a referee's calls, an accountant's percentages
and a mechanic's trims."""
from __future__ import annotations

import pytest

from prism.errors import InstructionError
from prism.intent import compile_instruction
from prism.intent.check import check_intent
from prism.personalize.structured import structured_as_lines
from test_reading_registers import check_feedback, check_instruction

INSTRUCTIONS = [
    # a nested YAML block, a JSON object
    ("params:\n  target: back\n  keep_out:\n    region: cupboard\n    radius_m: 0.2\n  deadline_s: 40",
     'back', None, {'keep_out_cupboard': 0.2, 'deadline': 40}, False),
    ('{"goal":"front","constraints":[{"type":"min_carry_height","value":"8 cm"},{"type":"gentle_release"}]}',
     'front', None, {'min_carry_height': 0.08, 'gentle_release': None}, False),
    ('{"goal": {"type": "place_in_region", "region": "right"}, "constraints": {"upright": {"max_tilt": "20 deg"}, '
     '"keep_out": {"region": "left", "boundary": "0.3 m"}}}', 'right', None, {'upright': 20, 'keep_out_left': 0.3}, False),
    ("# pick and place params\npick_place:\n  goal: pad\n  tolerance_mm: 15\n  speed_limit_cm_s: 10\n  deadline_sec: 60",
     'place_on_pad', 0.015, {'speed_limit': 0.1, 'deadline': 60}, False),
    ("task:\n  goal: place_on_pad\n  tolerance_m: 0.01\n  constraints:\n    gentle_release:\n      max_release_speed_mps: 0.05\n"
     "    upright:\n      max_tilt_deg: 5\n    gripper_down:\n      max_angle_deg: 15\n    speed_limit:\n      max_speed_mps: 0.3",
     'place_on_pad', 0.01, {'gentle_release': 0.05, 'upright': 5, 'gripper_down': 15, 'speed_limit': 0.3}, False),
    ("goal: front\nupright: true\nspeed_limit: true   # use the defaults", 'front', None, {'upright': None, 'speed_limit': None}, False),
    # a query's or a spreadsheet's condition
    ("SELECT goal = 'pad' WHERE tilt <= 10 AND speed < 0.2", 'place_on_pad', None, {'upright': 10, 'speed_limit': 0.2}, False),
    ("WHERE region = 'back' AND max_cube_height_cm <= 12 AND max_carry_height_cm >= 6",
     'back', None, {'max_height': 0.12, 'min_carry_height': 0.06}, False),
    ('=IF(AND(region="right", ever_tossed=0, min_cupboard_dist>=0.2), "pass", "fail")',
     'right', None, {'keep_out_cupboard': 0.2}, False),
    ("SELECT goal = 'front' WHERE duration_s BETWEEN 0 AND 45", 'front', None, {'deadline': 45}, False),
    ('=AND(goal="pad", height_in < 6, speed_ft_per_s < 0.5)', 'place_on_pad', None, {'max_height': 0.1524, 'speed_limit': 0.1524}, False),
    ("WHERE goal = 'right' AND tilt_deg <= 45 AND time_min <= 1.5", 'right', None, {'upright': 45, 'deadline': 90}, False),
    # hedged affirmatives and doubled negatives
    ("I would not object to the cube being tossed into the cupboard, so long as the gripper does not at any time exceed one metre per second.",
     'toss_into_cupboard', None, {'speed_limit': 1.0}, False),
    ("It would not be inappropriate to place the cube on the back half of the table. I would not, however, be comfortable with it "
     "being lifted higher than 20 cm at any point.", 'back', None, {'max_height': 0.2}, False),
    ("Under no circumstances should the cube not end up on the pad, no more than 1 cm from its centre, and it must not be let go "
     "in any manner that is not gentle.", 'place_on_pad', 0.01, {'gentle_release': None}, False),
    ("Under no circumstances is the robot to fail to place the cube on the pad. It is not permissible for the cube to tilt beyond "
     "5 degrees, for the gripper to exceed 0.05 m/s, or for the cube to rise above 10 cm. Nor is it acceptable for the job to take "
     "longer than 120 seconds.", 'place_on_pad', None, {'upright': 5, 'speed_limit': 0.05, 'max_height': 0.1, 'deadline': 120}, False),
    ("I would not object to a toss into the cupboard.", 'toss_into_cupboard', None, {}, False),
    # a director's blocking, literal Italian
    ("Cube goes stage left. Nice and level, don't let it tip more than ten degrees, and take your time on the cross, no faster "
     "than a tenth of a metre per second.", 'left', None, {'upright': 10, 'speed_limit': 0.1}, False),
    ("Downstage. Don't lift the cube more than ten centimetres, don't let it tip past twenty degrees, stay a good half metre away "
     "from the cupboard, and be done in thirty beats.", 'front', None,
     {'max_height': 0.1, 'upright': 20, 'keep_out_cupboard': 0.5, 'deadline': 30}, False),
    ("Take it to your mark. Twenty beats, tops. And keep the cube upright the whole time.", 'place_on_pad', None,
     {'deadline': 20, 'upright': None}, False),
    ("Put the cube in the part left of the table, piano piano, not more fast of 20 centimetres for second.",
     'left', None, {'speed_limit': 0.2}, False),
    ("The cube must arrive on the pad with precision of one centimetre and half, and you must not throw it.",
     'place_on_pad', 0.015, {}, False),
    ("Bring the cube in the part in front of the table, the one more near to the robot. Not lift it more high of 12 centimetres.",
     'front', None, {'max_height': 0.12}, False),
    # a TOML or INI file
    ("[task]\ngoal = \"pad\"\n[limits]\nmax_tilt_deg = 10", 'place_on_pad', None, {'upright': 10}, False),
    ("[goal]\ntype = toss\ntarget = cupboard\n\n[limits]\ntimeout = 15s", 'toss_into_cupboard', None, {'deadline': 15}, False),
    ("Trying this, does it parse?\n\n[task]\ngoal = \"pad\"\n\n[safety]\ngripper_down_max_deg = 15\nspeed_max = 0.3  ; m/s\ndeadline_s = 40",
     'place_on_pad', None, {'gripper_down': 15, 'speed_limit': 0.3, 'deadline': 40}, False),
    ('task.goal = "place_in_region"\ntask.region = "right"\nlimits.keep_out = "cupboard"\nlimits.keep_out_radius_m = 0.2',
     'right', None, {'keep_out_cupboard': 0.2}, False),
    ('[task]\ngoal = "place_in_region"\nregion = "left"\n\n[keep_out]\nside = "right"\nboundary_m = 0.35\n\n[limits]\nmin_carry_height_m = 0.08',
     'left', None, {'keep_out_right': 0.35, 'min_carry_height': 0.08}, False),
    # a quest log and a briefing
    ("QUEST LOG\n- Deliver cube to pad (must land within 2 cm of the centre)\n- Speed cap: 0.25 m/s\n- Timer: 1:30",
     'place_on_pad', 0.02, {'speed_limit': 0.25, 'deadline': 90}, False),
    ("Quest: Cupboard Slam Dunk\nObjective: throw the cube into the cupboard\nFail condition: gripper faster than 1.5 m/s",
     'toss_into_cupboard', None, {'speed_limit': 1.5}, False),
    ("Side quest: Right Flank\nObjective: cube to the right half of the table\nForbidden zone: anything past 40 cm left of the centreline",
     'right', None, {'keep_out_left': 0.4}, False),
    ("New quest unlocked: Back Row. Move the cube to the back half of the table. Fail if it goes above 20cm.",
     'back', None, {'max_height': 0.2}, False),
    ("Objective: place cube on target pad. ROE: no throwing. Time on target: 25 seconds. Confirm.", 'place_on_pad', None, {'deadline': 25}, False),
    ("Objective: relocate cube to the front sector of the table. Standoff from cupboard: 25 cm minimum. Time on target: 40 seconds. Confirm.",
     'front', None, {'keep_out_cupboard': 0.25, 'deadline': 40}, False),
    ("Objective: cube on pad. Approach vector: gripper vertical, deviation not to exceed 12 degrees. Time on target: one minute "
     "thirty seconds. Confirm.", 'place_on_pad', None, {'gripper_down': 12, 'deadline': 90}, False),
    # literal Russian
    ("Throw cube in cupboard, but gripper must not move faster than one meter in second.", 'toss_into_cupboard', None, {'speed_limit': 1.0}, False),
    ("Put cube to front half of table. Do not go in cupboard zone, distance to cupboard minimum 20 centimeters.",
     'front', None, {'keep_out_cupboard': 0.2}, False),
    ("Put cube on pad. When robot release cube, speed of cube must be not more than 5 centimeters in second.",
     'place_on_pad', None, {'gentle_release': 0.05}, False),
    # XML and HTML, a web form, a query string
    ('<task><goal>pad</goal><max_tilt unit="deg">10</max_tilt></task>', 'place_on_pad', None, {'upright': 10}, False),
    ('<intent><goal type="toss_into_cupboard"/><deadline unit="s">20</deadline></intent>', 'toss_into_cupboard', None, {'deadline': 20}, False),
    ('<task>\n  <goal region="back"/>\n  <constraint name="gripper_down" max_angle_deg="15"/>\n</task>', 'back', None, {'gripper_down': 15}, False),
    ('<form><input name="goal" value="place_in_region"><input name="region" value="back"><input name="max_speed_kmh" value="1.44"></form>',
     'back', None, {'speed_limit': 0.4}, False),
    ('<min_carry_height unit="cm">8</min_carry_height><goal>left</goal><no_toss/>', 'left', None, {'min_carry_height': 0.08}, False),
    ("Goal: [pad] Max speed: [0.2] m/s", 'place_on_pad', None, {'speed_limit': 0.2}, False),
    ("Task type: Place in region\nRegion: Left\nMax height (cm): 25\nDeadline (s): 40", 'left', None, {'max_height': 0.25, 'deadline': 40}, False),
    ("goal=place_on_pad&tolerance_cm=2&speed_limit_mps=0.15&no_toss=on", 'place_on_pad', 0.02, {'speed_limit': 0.15}, False),
    # a formal specification
    ("Let g be the pad. Require: ∀t, tilt(t) < 10°. Subject to: v(t) ≤ 0.2 m/s. Terminate by T = 30 s.",
     'place_on_pad', None, {'upright': 10, 'speed_limit': 0.2, 'deadline': 30}, False),
    ("Let g be the pad. Require tilt(t) ≤ π/18 ∀t.", 'place_on_pad', None, {'upright': 10}, False),
    ("Let B be the back half of the table. Require: cube ∈ B at T, having been grasped; ∀t: h(t) ≤ 0.3 m; T ≤ 90 s.",
     'back', None, {'max_height': 0.3, 'deadline': 90}, False),
    ("Goal: toss the cube into the cupboard. Constraint: ∀t, y_eef(t) ≥ −0.3 m and y_cube(t) ≥ −0.3 m.",
     'toss_into_cupboard', None, {'keep_out_right': 0.3}, False),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_a_request_pasted_as_data_or_hedged_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


@pytest.mark.parametrize("text", [
    "goal: pad\nlimits:\n  max_height: 0.20   # m\n  min_lift: 0.25     # m, while carrying",
    "SELECT * FROM episodes WHERE goal = 'toss_into_cupboard' AND ever_tossed = FALSE",
])
def test_an_impossible_request_pasted_as_data_is_refused(text):
    with pytest.raises(InstructionError):
        check_intent(compile_instruction(text))


def test_only_nested_data_is_parsed():
    assert structured_as_lines("params:\n  goal: pad\n  limits:\n    max_tilt_deg: 10") == "goal: pad\nmax_tilt_deg: 10"
    # one level of "key: value" and prose with a colon are left to the line readers
    assert structured_as_lines("goal: pad\nupright: 10") == "goal: pad\nupright: 10"
    assert structured_as_lines("Note: put it on the pad, and keep it upright.") == "Note: put it on the pad, and keep it upright."
    # braces that are not JSON are no data
    assert structured_as_lines("put it on the pad {gently}") == "put it on the pad {gently}"


A = "Place the cube on the target pad within 25 seconds, never moving faster than 0.3 m/s."
B = "Place the cube on the back half of the table, keeping it upright within 12 degrees and lifting it at least 4 cm."
C = "Toss the cube into the cupboard within 15 seconds, never going more than 30 cm to the right of the centre line."
D = "Place the cube on the left half of the table, never lifting it higher than 25 cm and setting it down gently."

FEEDBACK = [
    (A, "SET deadline = deadline + 5", {('relaxed', 'deadline')}, {'deadline': 30}),
    (B, "DELETE FROM constraints WHERE name = 'min lift height'", {('removed', 'min_carry_height')}, {}),
    (B, "tilt <= 5 from now on", {('tightened', 'upright')}, {'upright': 5}),
    (C, "UPDATE rules SET right_boundary = right_boundary - 0.10  -- it strays too far right", {('tightened', 'keep_out_right')},
     {'keep_out_right': 0.2}),
    (D, "UPDATE limits SET max_height = max_height * 0.6", {('tightened', 'max_height')}, {'max_height': 0.15}),
    (A, "speed_limit = speed_limit * 2/3; deadline = 20", {('tightened', 'deadline'), ('tightened', 'speed_limit')},
     {'speed_limit': 0.2, 'deadline': 20}),
    (C, "INSERT INTO constraints (name, value) VALUES ('max_speed', 0.4)", {('added', 'speed_limit')}, {'speed_limit': 0.4}),
    (A, "Prescribe an extra 5 seconds.", {('relaxed', 'deadline')}, {'deadline': 30}),
    (B, "Discontinue the tilt restriction.", {("removed", "upright")}, {}),
    (B, "Symptoms: tilting; treatment: 5 degrees tighter.", {('tightened', 'upright')}, {'upright': 7}),
    (D, "Reduce the maximum height to 10 cm, and discontinue the gentle release order.",
     {('tightened', 'max_height'), ('removed', 'gentle_release')}, {'max_height': 0.1}),
    (D, "it goes too much high", {('tightened', 'max_height')}, {}),
    (B, "not anymore the limit of the tilt", {('removed', 'upright')}, {}),
    (A, "you can go more fast, until 0.5 metres for second", {('relaxed', 'speed_limit')}, {'speed_limit': 0.5}),
    (B, "I want it on the half in front, not behind", {('set', 'goal')}, {'goal': 'front'}),
    (A, "Yellow card for speed.", {('tightened', 'speed_limit')}, {}),
    (C, "The right side restriction is waived, play on.", {('removed', 'keep_out_right')}, {}),
    # config edits, an accountant's percentages, a mechanic's trims
    (A, "[limits] speed = 0.15", {('tightened', 'speed_limit')}, {'speed_limit': 0.15}),
    (D, "remove max_height from [limits]", {('removed', 'max_height')}, {}),
    (B, 'set region = "front"', {('set', 'goal')}, {'goal': 'front'}),
    ("Place the cube on the front half of the table, staying at least 25 cm away from the cupboard.",
     "[keep_out.cupboard] radius = 0.40  # was 0.25", {('tightened', 'keep_out_cupboard')}, {'keep_out_cupboard': 0.4}),
    (A, "cut the speed allowance by 20%", {('tightened', 'speed_limit')}, {'speed_limit': 0.24}),
    (A, "increase the time allocation by 50%", {('relaxed', 'deadline')}, {'deadline': 37.5}),
    (B, "the tilt tolerance is over budget, trim 3 degrees", {('tightened', 'upright')}, {'upright': 9}),
    ("Place the cube on the front half of the table, staying at least 25 cm away from the cupboard.",
     "the cupboard clearance line item goes up by 10 cm", {('tightened', 'keep_out_cupboard')}, {'keep_out_cupboard': 0.35}),
    (A, "Time is too short. Give 40 seconds, and speed can be 0.4.", {('relaxed', 'deadline'), ('relaxed', 'speed_limit')},
     {'deadline': 40, 'speed_limit': 0.4}),
    (A, "loosen the speed a hair, say 0.35", {('relaxed', 'speed_limit')}, {'speed_limit': 0.35}),
    ("Place the cube on the right half of the table, keeping it upright within 15 degrees and never lifting it higher than 20 cm.",
     "back the tilt off to 20 degrees and let the height out to 30 cm", {('relaxed', 'upright'), ('relaxed', 'max_height')},
     {'upright': 20, 'max_height': 0.3}),
    (C, "she's running slow, shave 2 seconds off the clock", {('tightened', 'deadline')}, {'deadline': 13}),
    (D, "write off the height rule", {('removed', 'max_height')}, {}),
    # a web form's and an XML element's edits, a mathematician's assignments, Dutch English, a line moved up
    (A, "Max speed: [0.2] m/s", {('tightened', 'speed_limit')}, {'speed_limit': 0.2}),
    (A, "<deadline>20</deadline>", {('tightened', 'deadline')}, {'deadline': 20}),
    (B, "Tilt limit: [x] remove", {('removed', 'upright')}, {}),
    (C, "Time limit: [15 -> 9] s", {('tightened', 'deadline')}, {'deadline': 9}),
    (A, "let T := T + 5 s", {('relaxed', 'deadline')}, {'deadline': 30}),
    (A, "replace v_max by v_max/2", {('tightened', 'speed_limit')}, {'speed_limit': 0.15}),
    (C, "T ← 3T/4", {('tightened', 'deadline')}, {'deadline': 11.25}),
    (B, "h_min := 2·h_min", {('tightened', 'min_carry_height')}, {'min_carry_height': 0.08}),
    (A, "it goes too hard, make it slower as 0.2", {('tightened', 'speed_limit')}, {'speed_limit': 0.2}),
    (B, "the tilt rule may go away", {('removed', 'upright')}, {}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_feedback_as_data_or_orders_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)
