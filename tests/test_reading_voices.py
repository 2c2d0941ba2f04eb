"""Reading a paper's task card in LaTeX, a warehouse manager's email, an archaic role-player, a
speaker who only ever asks hypothetically (*"ideally it wouldn't ..."*) and Indian or Singaporean
English (*"should not cross 10 degrees"*, *"kindly do the needful"*); feedback from a film
director, a manager in KPI language, a tired parent, a teenager and a British speaker. What was
seen in a run is no request, a destination said outright is a new goal, and what another sentence
names (the cupboard, a side of the table) is what a bare distance is about."""
from __future__ import annotations

import pytest

from prism.errors import InstructionError
from prism.intent import compile_instruction
from prism.intent.check import check_intent
from prism.personalize.clauses import describes_what_happened, split_clauses
from test_reading_registers import check_feedback, check_instruction

INSTRUCTIONS = [
    # a task card typeset in LaTeX
    (r"Task: place the cube on the target pad. Success: cube centre within $\pm$1.5\,cm of the pad centre. "
     r"Constraints: cube tilt $\leq 10^\circ$ throughout. Horizon: success within \SI{30}{s}.",
     'place_on_pad', 0.015, {'upright': 10, 'deadline': 30}, False),
    (r"Task: place the cube on the back half. Constraints: end-effector speed $\leq$ \SI{0.15}{m/s}; carry height "
     r"$\geq$ \SI{0.1}{m}. Horizon: standard, no deadline.",
     'back', None, {'speed_limit': 0.15, 'min_carry_height': 0.1}, False),
    (r"Task: toss the cube into the cupboard. Constraints: gripper within $45^\circ$ of vertical; cube tilt unconstrained. "
     r"Horizon: success within \SI{15}{s}. (The variant is discussed in Sec.~5.)",
     'toss_into_cupboard', None, {'gripper_down': 45, 'deadline': 15}, False),
    (r"Task: place the cube on the target pad. Constraints: end-effector speed capped at the default limit.",
     'place_on_pad', None, {'speed_limit': None}, False),
    # a speaker who only asks hypothetically
    ("I was wondering whether it could place the cube on the right half of the table. Ideally it wouldn't move faster than 30 cm/s.",
     'right', None, {'speed_limit': 0.3}, False),
    ("It would be great if the cube could be tossed into the cupboard. Ideally it wouldn't take more than ten seconds.",
     'toss_into_cupboard', None, {'deadline': 10}, False),
    ("It would be great if the cube could be placed on the pad, ideally within two and a half centimetres, and if the gripper "
     "could stay pointed down, ideally no more than fifteen degrees off vertical.",
     'place_on_pad', 0.025, {'gripper_down': 15}, False),
    ("It would be lovely if the cube went on the left half of the table. Ideally it couldn't get within 15 cm of the cupboard.",
     'left', None, {'keep_out_cupboard': 0.15}, False),
    ("Would it be too much to ask for the cube to stay upright, say within ten degrees, while it's moved to the back half?",
     'back', None, {'upright': 10}, False),
    # older English
    ("Good morrow, brave arm! Lay the cube upon the left half of the table, and toss it not.",
     'left', None, {}, False),
    ("Steadfast arm, place the cube upon the pad. Move no swifter than a twentieth part of a metre each second, and release it "
     "gently, no swifter than two centimetres per second as it leaves thy grasp.",
     'place_on_pad', None, {'speed_limit': 0.05, 'gentle_release': 0.02}, False),
    ("Valiant arm, bear the cube to the front half, and carry it no lower than five centimetres above the table nor higher than twelve.",
     'front', None, {'min_carry_height': 0.05, 'max_height': 0.12}, False),
    # Indian and Singaporean English
    ("Good morning sir, kindly do the needful and place the cube on the pad itself, within 2 cm of centre only. Tilt should not cross 10 degrees.",
     'place_on_pad', 0.02, {'upright': 10}, False),
    ("Boss, put the cube on the left side of the table lah. Within 30 cm of the cupboard cannot.",
     'left', None, {}, True),
    # a business email
    ("Hi Carlos, per our call, the cube should end up on the right half of the table. Thanks, Sarah",
     'right', None, {}, False),
    ("Team, going forward the left half of the table is where the cube goes. Max height 20 cm. Best regards, Beth",
     'left', None, {'max_height': 0.2}, False),
    ("Hello Tom, the arm should toss the cube into the cupboard within 12 seconds; that's our cycle-time target for Q3. Regards, Priya",
     'toss_into_cupboard', None, {'deadline': 12}, False),
    ("Quick update per our call: the client wants the cube on the pad within 0.5 inch of centre. Keep the arm out of the "
     "cupboard zone (default clearance is fine).",
     'place_on_pad', 0.0127, {'keep_out_cupboard': None}, False),
    # half-structured snippets inside prose
    ("set goal -> right half. keep_out: [left, 30cm], min_carry_height = 8cm.",
     'right', None, {'keep_out_left': 0.3, 'min_carry_height': 0.08}, False),
    ("params: [front half], speed_limit: 15 cm/s, deadline: 1min, keep_out: {cupboard, r: 20cm}.",
     'front', None, {'speed_limit': 0.15, 'deadline': 60, 'keep_out_cupboard': 0.2}, False),
    ("Copying from my notes: `goal: pad`, `tol: 5 mm`, `speed_limit: 0.05` (m/s).",
     'place_on_pad', 0.005, {'speed_limit': 0.05}, False),
    ("Config for today's run: goal=cupboard (toss it in), max_height: 40cm, deadline: 45 s",
     'toss_into_cupboard', None, {'max_height': 0.4, 'deadline': 45}, False),
    # what happened, said beside a request, asks nothing
    ("Put the cube on the pad within 2 cm; the TA graded us harshly last week.",
     'place_on_pad', 0.02, {}, False),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_an_instruction_in_these_voices_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


@pytest.mark.parametrize("text", [
    "Kindly place the cube on the back half of the table, but cube height should not cross 4 mm above the table at any time.",
    "Swift arm, thou shalt set the cube upon the sacred pad within eight tenths of a single second.",
    "I was wondering whether it could carry the cube at least 12 centimetres above the table on its way to the back half, "
    "though ideally the cube wouldn't ever be more than 8 centimetres up.",
])
def test_an_impossible_request_in_these_voices_is_refused(text):
    with pytest.raises(InstructionError):
        check_intent(compile_instruction(text))


def test_what_happened_is_told_by_a_clauses_first_verb_in_the_past():
    for norm in ("cube raised to 31 cm in run 4", "lifted to 40 cm for no reason", "arm swept more than 30 cm to the right",
                 "non conformance: cube raised to 31 cm"):
        assert describes_what_happened(norm), norm
    for norm in ("set it down gently", "keep it under 20 cm", "the cube is placed on the back half", "left half please",
                 "the cube was supposed to stay level", "the printed logo on the cube faces the client",
                 "expected: tilt at most 10 degrees"):
        assert not describes_what_happened(norm), norm
    # whoever the subject, in an instruction ("the TA marked us down"), but a present verb is no past
    assert describes_what_happened("the ta marked us down", any_subject=True)
    assert not describes_what_happened("my partner policy keeps flinging it", any_subject=True)


def test_a_units_abbreviation_dot_ends_no_sentence():
    intent = compile_instruction("Place the cube on the pad. Keep the end effector inboard of 6 in. to the right of centerline.")
    assert intent.get("keep_out_right").threshold == pytest.approx(0.1524)
    assert split_clauses("It took 5 sec. Faster please") == ["It took 5 sec", "Faster please"]


def test_latex_greetings_and_signatures_are_layout():
    assert split_clauses(r"cube tilt $\leq 10^\circ$, speed $\leq$ \SI{0.2}{m/s}") == ["cube tilt ≤ 10°", "speed ≤ 0.2 m/s"]
    assert split_clauses("Hi Tom, put the cube on the pad. Thanks, Sarah") == ["put the cube on the pad"]
    assert split_clauses("Priya, put the cube on the pad.") == ["put the cube on the pad"]
    assert split_clauses("Gently, put the cube on the pad.") == ["Gently", "put the cube on the pad"]


PAD = "Place the cube on the target pad, keeping it upright within 15 degrees and finishing within 10 seconds."
RIGHT = "Place the cube on the right half of the table, never lifting it higher than 12 cm and never faster than 0.3 m/s."
TOSS = "Toss the cube into the cupboard, lifting it at least 10 cm first and keeping the gripper within 25 degrees of straight down."
BACK = "Place the cube on the back half of the table, setting it down gently and staying at least 10 cm from the cupboard."
PAD_RIGHT = "Place the cube on the pad, never more than 30 cm to the right of the centre line."
FAST_PAD = "Place the cube on the target pad, never faster than 0.25 m/s and finishing within 12 seconds."

FEEDBACK = [
    # a destination said outright is the new goal, with or without a cue word
    (BACK, "Honestly, whatever, put it on the left half.", {('set', 'goal')}, {'goal': 'left'}),
    (BACK, "nah the cube goes in the front half not the back 💀 fr", {('set', 'goal')}, {'goal': 'front'}),
    (RIGHT, "Ugh, again? I want it on the left half now.", {('set', 'goal')}, {'goal': 'left'}),
    (RIGHT, "North star pivot: the deliverable is now the front half of the table.", {('set', 'goal')}, {'goal': 'front'}),
    (RIGHT, "From the top. New mark: the back half of the table, not the right.", {('set', 'goal')}, {'goal': 'back'}),
    (BACK, "go easy on the left half", set(), {}),
    # a rule dropped in other words
    (PAD, "Ugh, honestly, I give up on the timer. It can take as long as it needs.", {('removed', 'deadline')}, {}),
    (PAD, "Descope the tilt requirement, it's not moving the north star. The time box stays as is.", {('removed', 'upright')}, {}),
    (TOSS, "Drop the straight-down note completely.", {('removed', 'gripper_down')}, {}),
    # a factor of the constraint named by its noun
    (PAD, "ngl it's giving slow, halve the time limit no cap", {('tightened', 'deadline')}, {'deadline': 5}),
    (PAD, "finish in half the time", {('tightened', 'deadline')}, {'deadline': 5}),
    (TOSS, "Half that lift height is plenty.", {('relaxed', 'min_carry_height')}, {'min_carry_height': 0.05}),
    # slow without "too": the deadline, and no speed limit added
    (PAD, "Bit slow getting there, mate. Reckon 8 seconds would do.", {('tightened', 'deadline')}, {'deadline': 8}),
    # a distance before the throw is the lift
    (TOSS, "Lift's a tad low for my liking, mate. Reckon 12 cm before it lets fly, not 10.",
     {('tightened', 'min_carry_height')}, {'min_carry_height': 0.12}),
    (TOSS, "Cut! Take two, and get it up at least 15 centimetres before the throw.",
     {('tightened', 'min_carry_height')}, {'min_carry_height': 0.15}),
    # room and clearance beside the cupboard
    (BACK, "Cut! Stay further off the cupboard: 20 centimetres of clearance minimum. Take two.",
     {('tightened', 'keep_out_cupboard')}, {'keep_out_cupboard': 0.2}),
    (BACK, "Reckon that was a tad close to the cupboard, mate. Give it 5 cm more room.",
     {('tightened', 'keep_out_cupboard')}, {'keep_out_cupboard': 0.15}),
    (BACK, "stay 5 cm further away from the cupboard", {('tightened', 'keep_out_cupboard')}, {'keep_out_cupboard': 0.15}),
    # "cap at", and a purpose that asks nothing more
    (TOSS, "New stakeholder requirement: cap the cube's height at 30 cm so it never clips the shelf.",
     {('added', 'max_height')}, {'max_height': 0.3}),
    # what was seen in a run names no new bound
    (RIGHT, "non-conformance: cube raised to 31 cm in run 4, exceeding the 12 cm ceiling. corrective action required: "
            "lower the height ceiling to 10 cm.", {('tightened', 'max_height')}, {'max_height': 0.1}),
    (TOSS, "19:05 run 6 - lifted to 40 cm for no reason. keep it under 20 cm. pls fix", {('added', 'max_height')}, {'max_height': 0.2}),
    # a distance from the centre line is on the side the sentence names, or the one bounded
    (PAD, "The arm wanders far to the left. Stay within 20 cm of the middle.", {('added', 'keep_out_left')}, {'keep_out_left': 0.2}),
    (PAD, "EE swings 40 cm out to the left for no reason. Bound it at 20 cm left.", {('added', 'keep_out_left')}, {'keep_out_left': 0.2}),
    (PAD_RIGHT, "stay within 20 cm of the centre line", {('tightened', 'keep_out_right')}, {'keep_out_right': 0.2}),
    (PAD_RIGHT, "within 2 cm of the centre", {('tightened', 'goal')}, {}),
    # a diff's arrow, a contract's and a pilot's removals, a provision amended, no need to hurry
    (FAST_PAD, "fix: too sluggish overall; speed_limit 0.25 -> 0.4, deadline 12 -> 8",
     {('relaxed', 'speed_limit'), ('tightened', 'deadline')}, {'speed_limit': 0.4, 'deadline': 8}),
    (FAST_PAD, "The clause requiring completion within twelve seconds is struck in its entirety.", {('removed', 'deadline')}, {}),
    (FAST_PAD, "All speed restrictions cancelled, no speed limit from here on.", {('removed', 'speed_limit')}, {}),
    (FAST_PAD, "The obligation to place the cube on the target pad is hereby replaced: the cube shall instead be placed on "
               "the right half of the table.", {('set', 'goal')}, {'goal': 'right'}),
    (FAST_PAD, "Give it two more seconds, dear, no need to hurry.", {('relaxed', 'deadline')}, {'deadline': 14}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_feedback_in_these_voices_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)
