"""Reading temporal-logic specifications (LTL, signal temporal logic): G / □ / always as a rule that holds
throughout, F / ◇ / eventually as the goal and a bounded F (``F[0,30s]``, ``F_{≤40 s}``, ``◇[0, 1 min]``)
as its deadline, U, ∧ / && / ∨ / ¬ / ! and their LaTeX, ``:=`` definitions and a symbol's gloss, the
signals (tilt, θ_grip, ‖v_ee‖, z_cube, y, dist(·, cupboard), ‖p_cube − p_pad‖); and feedback that edits
the spec: *X to / by / into / for Y*, *Y instead of X*, *drop the X conjunct*, *conjoin / add X*."""
from __future__ import annotations

import pytest

from prism.errors import InstructionError
from prism.intent import compile_instruction
from prism.intent.check import check_intent
from prism.personalize.temporal_logic import temporal_logic_as_words
from test_reading_registers import check_feedback, check_instruction

INSTRUCTIONS = [
    # a bounded eventually is a deadline, not the decimal "0,30"
    ("G(tilt < 12°) ∧ F[0,45s](on_pad)", 'place_on_pad', None, {'upright': 12, 'deadline': 45}, False),
    ("F_{≤ 40 s} on_pad ∧ G(|y| ≤ 0.35)", 'place_on_pad', None,
     {'deadline': 40, 'keep_out_left': 0.35, 'keep_out_right': 0.35}, False),
    ("F[0, 1 min] right_half ∧ G(d(gripper, cupboard) > 0.15 m)", 'right', None, {'deadline': 60, 'keep_out_cupboard': 0.15}, False),
    ("□(tilt(t) ≤ π/12) ∧ ◇_{[0,35]} (cube ∈ right_half)", 'right', None, {'upright': 15, 'deadline': 35}, False),
    ("spec: G(v_ee < 150 mm/s) /\\ F<=20s on_pad", 'place_on_pad', None, {'speed_limit': 0.15, 'deadline': 20}, False),
    ("eventually within 50 s: cube ∈ front_half. always z_cube < 0.3 m", 'front', None, {'deadline': 50, 'max_height': 0.3}, False),
    # ASCII and LaTeX operators
    ("[] (v <= 0.4) && <> on_pad", 'place_on_pad', None, {'speed_limit': 0.4}, False),
    (r"$\Box (\theta \leq 12^\circ) \wedge \Diamond_{[0,45]} \mathit{on\_pad}$", 'place_on_pad', None,
     {'upright': 12, 'deadline': 45}, False),
    ("always (z < 0.3) && eventually (in_cupboard)", 'toss_into_cupboard', None, {'max_height': 0.3}, False),
    # negation, implication, until, G F
    ("G(¬(tilt > 0.2 rad)) ∧ F(cube ∈ left_half)", 'left', None, {'upright': 11.46}, False),
    ("G(grasped → z_cube ≥ 8 cm) ∧ G(z_cube ≤ 0.4 m) ∧ F on_pad", 'place_on_pad', None,
     {'min_carry_height': 0.08, 'max_height': 0.4}, False),
    ("◇[0,20] on_pad ∧ □(release → v_cube ≤ 0.1)", 'place_on_pad', None, {'deadline': 20, 'gentle_release': 0.1}, False),
    ("(¬toss) U (on_pad ∧ ‖p_cube − p_pad‖ ≤ 0.01 m)", 'place_on_pad', 0.01, {}, False),
    ("G F back_half ∧ G !thrown ∧ G(v < 0.5)", 'back', None, {'speed_limit': 0.5}, False),
    ("G(y_cube ≥ -0.3 m) ∧ F left_half", 'left', None, {'keep_out_right': 0.3}, False),
    ("G (θ_ee ≤ 25°) ∧ F (at_pad ∧ ‖p_cube − p_pad‖ < 1.5 cm)", 'place_on_pad', 0.015, {'gripper_down': 25}, False),
    # definitions: inlined where used in a formula, a symbol's gloss, a bound's symbol
    ("ψ := G(tilt ≤ 8°); φ := F[0,30] on_pad ∧ ψ", 'place_on_pad', None, {'upright': 8, 'deadline': 30}, False),
    ("φ = G_[0,T](‖v‖ < 0.3 m/s) ∧ F_[0,T](on(cube, pad)), T = 25 s", 'place_on_pad', None,
     {'speed_limit': 0.3, 'deadline': 25}, False),
    ("F left_half ∧ G(α ≤ 0.35), α = angle between the gripper's approach axis and straight down", 'left', None,
     {'gripper_down': 20.05}, False),
    # a conjunct that names nothing the reader knows is reported
    ("F[0,40s] on_pad ∧ G(lamp_on)", 'place_on_pad', None, {'deadline': 40}, True),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_a_temporal_logic_spec_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


@pytest.mark.parametrize("text", [
    "F[0,500ms] on_pad",                                       # faster than any pick and place
    "◇ in(cube, cupboard) ∧ □ ¬airborne",                      # the cupboard is reached by a toss
    "F on_pad ∧ G(grasped → z ≥ 0.3) ∧ G(z ≤ 0.2)",           # carried above the ceiling
])
def test_an_impossible_spec_is_refused(text):
    with pytest.raises(InstructionError):
        check_intent(compile_instruction(text))


@pytest.mark.parametrize("text", ["(¬toss) U on_pad", "G F back_half ∧ G !thrown", "□ ¬in_flight(cube) ∧ ◇ left_half"])
def test_a_negated_toss_is_no_tossing(text):
    assert compile_instruction(text).get("no_toss") is not None, text


def test_formulas_become_sentences_and_plain_text_is_left_alone():
    assert temporal_logic_as_words("G(tilt ≤ 10°) ∧ F[0,30s] on_pad") == (
        "never tilt more than 10 degrees; put the cube on the target pad within 30 seconds")
    assert temporal_logic_as_words("G ¬toss") == "never toss it"
    assert temporal_logic_as_words("drop the G(v ≤ 0.2) conjunct") == "drop the speed_limit constraint"
    for text in ("Put it on the pad within 30 s, G-force be damned.", "Place it on the left half (y > 0), 0,30 m high.",
                 "Grade F work: place the cube on the pad!"):
        assert temporal_logic_as_words(text) == text


A = "Place the cube on the target pad within 20 seconds, never moving faster than 0.3 m/s."
B = "Place the cube on the right half of the table, keeping it upright within 12 degrees and never lifting it higher than 20 cm."
C = "Toss the cube into the cupboard within 10 seconds, never going more than 25 cm to the left of the centre line."
D = "Place the cube on the front half of the table, lifting it at least 4 cm and keeping the gripper within 25 degrees of straight down."

FEEDBACK = [
    (A, "G(v ≤ 0.3) becomes G(v ≤ 0.15)", {('tightened', 'speed_limit')}, {'speed_limit': 0.15}),
    (A, "use G(v ≤ 0.2) instead of G(v ≤ 0.3)", {('tightened', 'speed_limit')}, {'speed_limit': 0.2}),
    (A, "strengthen F[0,20] on_pad to F[0,12] on_pad and G(v ≤ 0.3) to G(v ≤ 0.25)",
     {('tightened', 'deadline'), ('tightened', 'speed_limit')}, {'deadline': 12, 'speed_limit': 0.25}),
    (A, "tighten the F[0,20] bound to F[0,8]", {('tightened', 'deadline')}, {'deadline': 8}),
    (A, "add □(z_cube ≤ 0.2 m) to φ", {('added', 'max_height')}, {'max_height': 0.2}),
    (B, "weaken □(tilt ≤ 12°) into □(tilt ≤ 18°)", {('relaxed', 'upright')}, {'upright': 18}),
    (B, "delete the conjunct G(z ≤ 0.2)", {('removed', 'max_height')}, {}),
    (B, "replace F(right_half) with F(back_half)", {('set', 'goal')}, {'goal': 'back'}),
    (B, "φ should also include G ¬toss", {('added', 'no_toss')}, {}),
    (C, "remove the F[0,10] bound", {('removed', 'deadline')}, {}),
    (C, "change G(y ≤ 0.25) to G(y ≤ 0.15)", {('tightened', 'keep_out_left')}, {'keep_out_left': 0.15}),
    (D, "swap F(cube ∈ front_half) for F(cube ∈ left_half)", {('set', 'goal')}, {'goal': 'left'}),
    (D, "relax F(grasped ∧ z ≥ 0.04) to F(grasped ∧ z ≥ 0.02), and remove the G(θ_grip ≤ 25°) conjunct",
     {('relaxed', 'min_carry_height'), ('removed', 'gripper_down')}, {'min_carry_height': 0.02}),
    (D, "I considered weakening G(θ_grip ≤ 25°) to G(θ_grip ≤ 35°), but the spec is fine as it is", set(), {}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_feedback_on_a_spec_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)
