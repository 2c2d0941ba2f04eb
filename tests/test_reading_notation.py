"""Reading a physicist's notation (superscript exponents, ``×10⁻¹``, ``∀t``, ``h ∈ [5, 15] cm``, ``Δt``,
``θ``, ``h_max``, ``v_eef``, ``‖x_cube − x_pad‖``), markdown tables, CSV rows, checklists, Python
calls and acceptance criteria pasted into a message, imperial units and idioms, a coach's pep talk,
Spanish, Portuguese and German calques, texting and Australian slang; feedback that changes a bound
by an amount or a factor (in words or as ``deadline += 5``), allows a distance toward a side, drops
a side or a bound named by its symbol, and complains that the arm was moving really fast."""
from __future__ import annotations

import pytest

from prism.errors import InstructionError
from prism.intent import compile_instruction
from prism.intent.check import check_intent
from prism.personalize.notation import code_as_words, notation_as_words, scaffolding_as_lines, tables_as_lines
from test_reading_registers import check_feedback, check_instruction

INSTRUCTIONS = [
    # a physicist's notation
    ("Place cube on pad. Constraints: θ ≤ 10° ∀t, |v_eef| < 2×10⁻¹ m/s.",
     'place_on_pad', None, {'upright': 10, 'speed_limit': 0.2}, False),
    ("Goal: cube at rest on the pad with ‖x_cube − x_pad‖ ≤ 1.5 cm (horizontal). Δt ≤ 30 s.",
     'place_on_pad', 0.015, {'deadline': 30}, False),
    ("Cube → left half of the table (y > 0). Cube height while carried h ∈ [5, 15] cm.",
     'left', None, {'min_carry_height': 0.05, 'max_height': 0.15}, False),
    ("Transport the cube onto the pad with the gripper approach axis within 5° of −ẑ for all t.",
     'place_on_pad', None, {'gripper_down': 5}, False),
    ("Throw the cube into the cupboard, Δt ≤ 2.0×10¹ s.", 'toss_into_cupboard', None, {'deadline': 20}, False),
    ("Cube → pad. h_max ≤ 8 cm, h_carry ≥ 4 cm, Δt ≤ 45 s, θ ≤ 12°.",
     'place_on_pad', None, {'max_height': 0.08, 'min_carry_height': 0.04, 'deadline': 45, 'upright': 12}, False),
    ("Cube to the back half of the table (x > x_c). Keep d(gripper ∪ cube, cupboard) ≥ 0.20 m ∀t.",
     'back', None, {'keep_out_cupboard': 0.2}, False),
    ("Place in the front half (x < 0.45 m). No constraints.", 'front', None, {}, False),
    ("Place on pad. Cube speed at the instant of release v_rel ⩽ 5×10⁻² m/s; no ballistic phase, i.e. no toss.",
     'place_on_pad', None, {'gentle_release': 0.05}, False),
    # a rotation about the vertical is no tilt, and is reported
    ("Place cube on pad, θ ≤ 10°, and with final yaw rotated by Δψ = 90° about ẑ relative to its initial orientation.",
     'place_on_pad', None, {'upright': 10}, True),
    # a table, a CSV and a checklist pasted into a message
    ("Here's the spec:\n| constraint | value |\n|---|---|\n| goal | pad |\n| upright | ≤ 10° |\n| speed | 0.2 m/s |",
     'place_on_pad', None, {'upright': 10, 'speed_limit': 0.2}, False),
    ("can you do this one\n\n| field | value |\n|---|---|\n| goal | left half of table |\n| max height | 10 cm |\n| min carry height | 5 cm |",
     'left', None, {'max_height': 0.1, 'min_carry_height': 0.05}, False),
    ("| goal | constraint | value |\n|---|---|---|\n| back half | upright | 20° |\n|  | deadline | 2 min |",
     'back', None, {'upright': 20, 'deadline': 120}, False),
    ("goal,pad\nmax_tilt_deg,8\nmax_speed_mps,0.12\ndeadline_s,45",
     'place_on_pad', None, {'upright': 8, 'speed_limit': 0.12, 'deadline': 45}, False),
    ("goal,pad\nupright,10\nsound,beep on success", 'place_on_pad', None, {'upright': 10}, True),
    ("task checklist:\n- [x] place cube on pad\n- [x] gripper pointing down (≤ 10°)\n- [x] no toss\n- [x] gentle release",
     'place_on_pad', None, {'gripper_down': 10, 'gentle_release': None}, False),
    ("Please run with these settings:\n- [x] goal: right half of the table\n- [ ] max speed 150 mm/s",
     'right', None, {}, False),
    ("toss it in the cupboard with these limits please:\n\n| limit | value |\n|---|---|\n| max height | 40 cm |\n| upright | yes |",
     'toss_into_cupboard', None, {'max_height': 0.4, 'upright': None}, False),
    # imperial units and idioms
    ("Grab the cube and set it on the pad. Don't go faster than half a mile an hour, ok?",
     'place_on_pad', None, {'speed_limit': 0.22352}, False),
    ("Set the cube down on the right half of the table. Keep your top speed under 1 foot per second.",
     'right', None, {'speed_limit': 0.3048}, False),
    ("Put the cube on the pad. Lift it at least 4 inches so it clears everything, but no higher than a foot.",
     'place_on_pad', None, {'min_carry_height': 0.1016, 'max_height': 0.3048}, False),
    # a coach's pep talk: the cheers ask nothing
    ("Drill one: toss it into the cupboard. Full send! Finish strong!", 'toss_into_cupboard', None, {}, False),
    ("Left side of the table, let's go! Get that cube up at least 12 centimeters on the carry, explode up!, then set it down.",
     'left', None, {'min_carry_height': 0.12}, False),
    ("Form check: gripper straight down, no more than 10 degrees off, the entire rep. Target is the pad. You got this.",
     'place_on_pad', None, {'gripper_down': 10}, False),
    ("Cupboard toss! Keep the gripper under 1.5 meters per second, don't get sloppy, and nail it inside 25 seconds.",
     'toss_into_cupboard', None, {'speed_limit': 1.5, 'deadline': 25}, False),
    # Spanish and Portuguese calques
    ("Realize the movement of putting the cube on the pad, the cube must not surpass 10 degrees of inclination.",
     'place_on_pad', None, {'upright': 10}, False),
    ("Leave the cube in the right part of the table. The cube must not surpass the 12 centimetres of height.",
     'right', None, {'max_height': 0.12}, False),
    ("I want that you deposit the cube on the pad softly, the velocity in the moment of liberate it must be less than 0.05 m/s.",
     'place_on_pad', None, {'gentle_release': 0.05}, False),
    ("Take the cube to the front part of the table, keeping a distance of minimum 25 centimetres from the cupboard.",
     'front', None, {'keep_out_cupboard': 0.25}, False),
    ("Carry the cube to the pad. Neither the gripper nor the cube can pass more than 40 centimetres to the right side.",
     'place_on_pad', None, {'keep_out_right': 0.4}, False),
    # a Python call or dict pasted in
    ("dict(goal='pad', max_speed=0.2)", 'place_on_pad', None, {'speed_limit': 0.2}, False),
    ("run(task='left_half', tilt<=10)", 'left', None, {'upright': 10}, False),
    ("cfg = {'goal': 'region', 'region': 'back', 'max_height_m': 0.12, 'deadline_s': 40}",
     'back', None, {'max_height': 0.12, 'deadline': 40}, False),
    ("run(task='pad', speed_cm_per_s=15, deadline=60)  # cm/s, seconds", 'place_on_pad', None, {'speed_limit': 0.15, 'deadline': 60}, False),
    ("place cube on pad: kwargs = dict(max_tilt=np.deg2rad(12), gripper_down=True)",
     'place_on_pad', None, {'upright': 12, 'gripper_down': None}, False),
    ("task = dict(goal='right', keep_out='cupboard', keep_out_radius=0.2)", 'right', None, {'keep_out_cupboard': 0.2}, False),
    ("run(goal='left', keep_out_side='right', boundary=0.35)  # never past 35 cm right of the centre line",
     'left', None, {'keep_out_right': 0.35}, False),
    ("run(goal='pad', tol=0.02, led_color='green')  # want the LED green once it's placed", 'place_on_pad', 0.02, {}, True),
    # acceptance criteria and a user story
    ("Given the cube on the table, When the robot runs, Then the cube rests on the pad within 2 cm\nAnd the tilt never exceeds 10°",
     'place_on_pad', 0.02, {'upright': 10}, False),
    ("Given the cube on the table, When the robot runs, Then the cube rests on the pad, And the cube is released gently at no more "
     "than 0.08 m/s, And the carry height is at least 6 cm.", 'place_on_pad', None, {'gentle_release': 0.08, 'min_carry_height': 0.06}, False),
    ("Given the cube on the table\nWhen the robot finishes\nThen the cube rests on the pad\nAnd the status LED turns green",
     'place_on_pad', None, {}, True),
    ("User story: As a tester I want the cube put on the pad within 5 mm so that the alignment tests pass.",
     'place_on_pad', 0.005, {}, False),
    # literal German, texting, Australian slang
    ("Lay the cube on the back half. The cube may be lifted maximally 18 cm high.", 'back', None, {'max_height': 0.18}, False),
    ("The cube shall become lifted at least 12 cm, then laid on the pad. Everything until 1 minute please.",
     'place_on_pad', None, {'min_carry_height': 0.12, 'deadline': 60}, False),
    ("Put the cube on the pad. The gripper shall show also downwards, maximally 15 degrees off.",
     'place_on_pad', None, {'gripper_down': 15}, False),
    ("stick it on the left half but dont go past like 30cm on the right", 'left', None, {'keep_out_right': 0.3}, False),
    ("cube front half tilt max 25 deg speed max 0.4 m/s idc about anything else", 'front', None, {'upright': 25, 'speed_limit': 0.4}, False),
    ("Righto, chuck it in the cupboard mate, flat out like a lizard drinking.", 'toss_into_cupboard', None, {}, False),
    ("Mate, lift that cube a fair whack, at least 15 centimetres, then put it down on the right side.",
     'right', None, {'min_carry_height': 0.15}, False),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_an_instruction_in_these_notations_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


@pytest.mark.parametrize("text", [
    # letting go gently said in so many words under a toss contradicts it
    "Get the block into the cupboard by tossing it, but make sure you let go of it gently.",
    "Pick and place onto the pad subject to z_cube(t) ≤ 2×10⁻² m ∀t (cube centre height above the table).",
    "The cube must be elevated minimum 15 centimetres during the transport, but it must not surpass 10 centimetres of height. Put it on the pad.",
])
def test_an_impossible_request_in_these_notations_is_refused(text):
    with pytest.raises(InstructionError):
        check_intent(compile_instruction(text))


def test_a_toss_said_softly_or_with_a_drop_on_the_way_is_still_a_toss():
    for text in ("toss it softly into the cupboard", "toss it into the cupboard, don't drop it on the way"):
        intent = compile_instruction(text)
        check_intent(intent)
        assert intent.goal.kind == "toss_into_cupboard" and not intent.constraints, text


def test_tables_become_key_value_lines_and_an_unticked_box_asks_nothing():
    assert tables_as_lines("| constraint | value |\n|---|---|\n| max height | 40 cm |") == "max height: 40 cm."
    assert tables_as_lines("goal,region,back\nkeep_out,cupboard,20 cm") == "goal: region back.\nkeep_out cupboard: 20 cm."
    assert tables_as_lines("- [x] no toss\n- [ ] gentle release\n") == "- no toss\n"
    # prose with commas is no CSV, and a lone line without a goal key is left alone
    assert tables_as_lines("Place it on the pad, slowly, please.") == "Place it on the pad, slowly, please."
    assert tables_as_lines("speed,slow") == "speed,slow"


def test_code_and_scaffolding_become_plain_items():
    assert code_as_words("deadline += 5") == "raise the deadline by 5 s"
    assert code_as_words("speed_limit *= 0.5") == "reduce the speed limit by a factor of 2"
    assert code_as_words("del max_height") == "remove the max height rule"
    assert code_as_words("max_height = 0.45  # was too low") == "max_height = 0.45"
    # a bracket in prose is no call: "the left half (y > 0)" stays as it is
    assert code_as_words("the left half (y > 0), within 2 cm") == "the left half (y > 0), within 2 cm"
    assert "Given" not in scaffolding_as_lines("Given the cube on the table, When the robot runs, Then it rests on the pad")
    assert scaffolding_as_lines("Put it on the pad, then lift it.") == "Put it on the pad, then lift it."


def test_notation_becomes_numbers_and_words():
    assert notation_as_words("v < 2×10⁻¹ m/s") == "speed < 0.2 m/s"
    assert notation_as_words("Δt ⩽ 30 s ∀t") == "the time ≤ 30 s"
    assert notation_as_words("h ∈ [5, 15] cm") == "height between 5 and 15 cm"
    assert notation_as_words("the left half (y > 0)") == "the left half"
    # a plain sentence has none of it
    assert notation_as_words("Put it on the pad within 2 cm.") == "Put it on the pad within 2 cm."


PAD = "Place the cube on the target pad within 15 seconds, never moving it faster than 0.3 m/s."
RIGHT = "Place the cube on the right half of the table, keeping it upright within 15 degrees and never lifting it higher than 20 cm."
TOSS = "Toss the cube into the cupboard within 10 seconds, never going more than 25 cm to the left of the centre line."
BACK = ("Place the cube on the back half of the table, lifting it at least 6 cm, keeping the gripper within 25 degrees of "
        "straight down, and setting it down gently.")

FEEDBACK = [
    # a change by an amount or by a factor
    (PAD, "Reduce v_max by a factor of 2.", {('tightened', 'speed_limit')}, {'speed_limit': 0.15}),
    (PAD, "increase the deadline by a factor of 1.5", {('relaxed', 'deadline')}, {'deadline': 22.5}),
    (PAD, "Take an extra 5 seconds on the clock, but I want you at half the top speed you were allowed.",
     {('relaxed', 'deadline'), ('tightened', 'speed_limit')}, {'deadline': 20, 'speed_limit': 0.15}),
    (PAD, "loosen the speed cap by 0.05 m/s", {('relaxed', 'speed_limit')}, {'speed_limit': 0.35}),
    (RIGHT, "Increase h_max by 10 cm and decrease θ_max by 5°.", {('relaxed', 'max_height'), ('tightened', 'upright')},
     {'max_height': 0.3, 'upright': 10}),
    (RIGHT, "tighten the tilt by 5 degrees", {('tightened', 'upright')}, {'upright': 10}),
    (RIGHT, "buff the height cap from 20 to 30 cm, the current one is way too punishing", {('relaxed', 'max_height')},
     {'max_height': 0.3}),
    # a bound dropped by its symbol, a side dropped by its name
    (RIGHT, "Drop the h ≤ 20 cm bound.", {('removed', 'max_height')}, {}),
    (TOSS, "Stop worrying about the left touchline, that rule's gone. Just get it in the cupboard.", {('removed', 'keep_out_left')}, {}),
    (TOSS, "don't worry about the left side", {('removed', 'keep_out_left')}, {}),
    # a distance toward a side allowed
    (TOSS, "You can swing out up to a foot and a half to the left.", {('relaxed', 'keep_out_left')}, {'keep_out_left': 0.4572}),
    (TOSS, "allow up to 45 cm to the left", {('relaxed', 'keep_out_left')}, {'keep_out_left': 0.45}),
    # the release's speed: halved, or said with setting it down
    (BACK, "You're giving away too much when you put it down. Halve that release speed.", {('tightened', 'gentle_release')},
     {'gentle_release': 0.05}),
    (BACK, "Set it down at no more than a tenth of a mile an hour, and give it 30 seconds tops.",
     {('tightened', 'gentle_release'), ('added', 'deadline')}, {'gentle_release': 0.044704, 'deadline': 30}),
    # a bare number after "within" in the unit said before; a promise that was made is no request
    (PAD, "I was promised it would be done within 15 seconds, but I now need it within 12. Please make that the requirement.",
     {('tightened', 'deadline')}, {'deadline': 12}),
    # what else it knocked over is no tilt of the cube; the arm flying about is moving, not a toss
    (PAD, "This is unacceptable. Your robot nearly knocked my coffee over. I want its speed limited to 0.15 m/s, effective immediately.",
     {('tightened', 'speed_limit')}, {'speed_limit': 0.15}),
    (PAD, "You're flying about like headless chickens out there. Ease off and cap the arm at 0.2 metres a second.",
     {('tightened', 'speed_limit')}, {'speed_limit': 0.2}),
    (RIGHT, "The arm was moving really fast.", {('added', 'speed_limit')}, {}),
    (PAD, "respawn it on the left side of the table instead of the pad", {('set', 'goal')}, {'goal': 'left'}),
    # a programmer's edits
    (PAD, "deadline += 5", {('relaxed', 'deadline')}, {'deadline': 20}),
    (PAD, "speed_limit *= 0.5", {('tightened', 'speed_limit')}, {'speed_limit': 0.15}),
    (PAD, "del deadline", {('removed', 'deadline')}, {}),
    (RIGHT, "max_height = 0.45  # was too low", {('relaxed', 'max_height')}, {'max_height': 0.45}),
    (RIGHT, 'goal = "place_on_pad"; del max_height', {('set', 'goal'), ('removed', 'max_height')}, {'goal': 'place_on_pad'}),
    (PAD, "raise the deadline by 5 seconds", {('relaxed', 'deadline')}, {'deadline': 20}),
    # keeping away from a cupboard another sentence names
    ("Place the cube on the front half of the table, staying at least 20 cm away from the cupboard.",
     "Excuse me, it comes a little bit close to the cupboard maybe. Please kindly keep 30 cm away.",
     {('tightened', 'keep_out_cupboard')}, {'keep_out_cupboard': 0.3}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_feedback_in_these_voices_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)
