"""Reading instructions written in registers the plain vocabulary misses (a spec sheet, a voice
transcript, hedged requests, imperial units and quote marks, markdown lists, shop-floor words, a
parent's similes, inverted negations, odd number forms) and feedback that scales a bound by a factor,
names a bound by its noun or points back at the clause before. Each case is what a careful reader
takes from the text: the goal, the constraints with their thresholds (None: the default), whether
something asked for cannot be expressed and is reported, or that the instruction is refused."""
from __future__ import annotations

import pytest

from prism.errors import InstructionError
from prism.intent import compile_instruction, edit_intent
from prism.intent.check import check_intent


def _read(text: str):
    intent = compile_instruction(text)
    check_intent(intent)
    goal = intent.goal.region if intent.goal.kind == "place_in_region" else intent.goal.kind
    constraints = {c.name: c.threshold for c in intent.constraints if c.kind != "no_toss"}
    reported = [u for u in intent.unmapped if "read as typos" not in u]
    return goal, getattr(intent.goal, "tolerance_m", None), constraints, reported


INSTRUCTIONS = [
    ('The agent must place the cube on the target pad. Success: the cube rests on the pad with its centre within 2 cm of the pad centre.',
     'place_on_pad', 0.02, {}, False),
    ('Task: transfer the cube into the cupboard by a throwing motion. Constraint: the episode must terminate successfully within 3 s.',
     'toss_into_cupboard', None, {'deadline': 3}, False),
    ('The agent must relocate the object to the left half of the workspace (y > 0), subject to a maximum end-effector speed of 0.2 m/s and an orientation constraint of at most 10° of tilt on the object.',
     'left', None, {'speed_limit': 0.2, 'upright': 10}, False),
    ('Objective: pick-and-place of the cube onto the marked spot. The object must not be thrown at any point; release must occur with object velocity below 0.05 m/s.',
     'place_on_pad', None, {'gentle_release': 0.05}, False),
    ('Success criterion: the cube at rest in the right half of the table. Constraint: the end effector and object shall remain outside a 20 cm radius around the cupboard.',
     'right', None, {'keep_out_cupboard': 0.2}, False),
    ('The policy must deposit the cube on the pad (tolerance 1.5 cm), subject to: (i) peak object height <= 0.12 m; (ii) gripper approach axis within 15° of vertical throughout; (iii) completion within 4 s.',
     'place_on_pad', 0.015, {'max_height': 0.12, 'gripper_down': 15, 'deadline': 4}, False),
    ("Task specification: place-in-region, region = front. The object must be lifted to at least 8 cm during transport. No lateral excursion beyond 0.3 m to the robot's right is permitted.",
     'front', None, {'min_carry_height': 0.08, 'keep_out_right': 0.3}, False),
    ('The agent must place the cube in the back half of the table (the half farther from the robot base). Constraint: object tilt bounded by 20 degrees. Constraint: the object is not to be tossed.',
     'back', None, {'upright': 20}, False),
    ('Success is defined as the cube at rest on the pad; we use the default placement tolerance. The agent is subject to a speed limit and must keep the gripper pointing downward.',
     'place_on_pad', None, {'speed_limit': None, 'gripper_down': None}, False),
    ('The agent must place the cube in the back half of the table. Constraint: the manipulator shall not enter the region y > 0.35 m.',
     'back', None, {'keep_out_left': 0.35}, False),
    ('Objective: the cube placed in the left half. Constraints: max object elevation 0.2 m; object must be lifted above 0.05 m while grasped; release velocity bounded by 0.1 m/s; no toss.',
     'left', None, {'max_height': 0.2, 'min_carry_height': 0.05, 'gentle_release': 0.1}, False),
    ('The agent must place the cube onto the pad with a positional tolerance of 5 mm, subject to the object remaining upright (tilt < 5°) and the manipulator avoiding a 0.1 m region about the cupboard.',
     'place_on_pad', 0.005, {'upright': 5, 'keep_out_cupboard': 0.1}, False),
    ('um so yeah just like put the cube on the the little pad thing',
     'place_on_pad', None, {}, False),
    ('okay so pick up the block and uh put it on the left side of the table you know the left no wait not my left i mean the robots left',
     'left', None, {}, False),
    ('put it on the, no, on the right side of the table not the pad and um dont go too fast',
     'right', None, {'speed_limit': None}, False),
    ('hey robot put the cube on the marked spot within like two centimetres and keep it upright yeah',
     'place_on_pad', 0.02, {'upright': None}, False),
    ('so um grab the cube and put it in the cupboard, no sorry, on the pad, and uh dont throw it',
     'place_on_pad', None, {}, False),
    ('move the cube to the front half of the table thats the bit closest to you robot and like keep it low no higher than ten centimetres',
     'front', None, {'max_height': 0.1}, False),
    ('um lift it up like at least fifteen centimetres then put it on the back of the table gently',
     'back', None, {'min_carry_height': 0.15, 'gentle_release': None}, False),
    ('so yeah stay away from the cupboard and uh put the cube on the pad and you know dont tip it over more than like thirty degrees',
     'place_on_pad', None, {'keep_out_cupboard': None, 'upright': 30}, False),
    ('put the cube on the pad um point four metres per second max speed and get it done in five seconds',
     'place_on_pad', None, {'speed_limit': 0.4, 'deadline': 5}, False),
    ('put the cube on the right, no wait, on the left half and uh dont go past like thirty centimetres to the left and dont throw it',
     'left', None, {'keep_out_left': 0.3}, False),
    ('Could you please put the cube on the marked spot? Ideally within a centimetre of the centre, if you can manage it.',
     'place_on_pad', 0.01, {}, False),
    ('It would be great if you could toss the cube into the cupboard. Please try to have it done in under four seconds.',
     'toss_into_cupboard', None, {'deadline': 4}, False),
    ("Would you mind moving the cube over to the left half of the table? I'd rather you didn't throw it, and please keep it upright.",
     'left', None, {'upright': None}, False),
    ("If it's not too much trouble, place the cube on the pad. Preferably keep the gripper pointing straight down, no more than 10 degrees off, please.",
     'place_on_pad', None, {'gripper_down': 10}, False),
    ("I'd appreciate it if you put the cube on the back half of the table. Please stay well clear of the cupboard while you do it, at least 25 cm away.",
     'back', None, {'keep_out_cupboard': 0.25}, False),
    ('Please place the cube on the pad. Try not to lift it higher than 12 cm, and it would be lovely if you set it down gently, under 0.08 m/s when you let go.',
     'place_on_pad', None, {'max_height': 0.12, 'gentle_release': 0.08}, False),
    ("Sorry to be fussy, but could you put the cube in the right half? Please don't move faster than 0.15 m/s, and I'd rather the arm didn't wander off over the left side of the table.",
     'right', None, {'speed_limit': 0.15, 'keep_out_left': None}, False),
    ('If you could, please lift the cube at least 10 cm as you carry it, and put it down on the front half of the table. No rush, but do finish within 6 seconds.',
     'front', None, {'min_carry_height': 0.1, 'deadline': 6}, False),
    ('Please put the cube on the pad, and if possible rotate it so the red face points toward me. Ideally keep the speed down.',
     'place_on_pad', None, {'speed_limit': None}, True),
    ("It'd be great if you could get the cube onto the pad within about 2.5 cm. Please don't throw it, keep it from tilting more than 12 degrees, and keep out of the area more than 30 cm to the right.",
     'place_on_pad', 0.025, {'upright': 12, 'keep_out_right': 0.3}, False),
    ("Please place the cube on the left side of the table. I'd rather you kept it low, under 8 cm if you can, and please be gentle when you let go of it.",
     'left', None, {'max_height': 0.08, 'gentle_release': None}, False),
    ('If at all possible, put the cube on the marked spot quickly; I need it done within 2 seconds. Please keep your speed below half a metre per second though.',
     'place_on_pad', None, {'deadline': 2, 'speed_limit': 0.5}, False),
    ("I'd love it if you could throw the cube into the cupboard. Try to lift it at least 20 cm before you let go, and please do it within 3 seconds.",
     'toss_into_cupboard', None, {'min_carry_height': 0.2, 'deadline': 3}, False),
    ('Please put the cube on the back half of the table, preferably without throwing it, and keep it fairly low to the table if you would.',
     'back', None, {'max_height': None}, False),
    ('Put the cube on the target pad within 1" of centre. Keep cube below 5" the whole time.',
     'place_on_pad', 0.0254, {'max_height': 0.127}, False),
    ('Cube -> pad. Stay out of the zone within half a foot of the cupboard. Release speed <= 2 in/s.',
     'place_on_pad', None, {'keep_out_cupboard': 0.1524, 'gentle_release': 0.0508}, False),
    ('Place on left half of table. Do not exceed 8 in to the left of centreline. Done in <= 5 s.',
     'left', None, {'keep_out_left': 0.2032, 'deadline': 5}, False),
    ('Cube onto the pad, ±15 mm. No tossing. Speed cap 0.6 ft/s.',
     'place_on_pad', 0.015, {'speed_limit': 0.1829}, False),
    ('Pad placement. Cube must be released at < 0.1 ft/s, never more than 10 in off the table.',
     'place_on_pad', None, {'gentle_release': 0.03048, 'max_height': 0.254}, False),
    ('Toss into the cupboard within 2 secs; keep the arm inside 9" of the centreline on the right side.',
     'toss_into_cupboard', None, {'deadline': 2, 'keep_out_right': 0.2286}, False),
    ('## Task\nToss the cube into the cupboard.\n\n## Constraints\n- deadline: 3 s\n- gripper: pointing down (max 15°)',
     'toss_into_cupboard', None, {'deadline': 3, 'gripper_down': 15}, False),
    ('1. Pick up the cube\n2. Lift it to at least 12 cm\n3. Carry it to the left half of the table\n4. Set it down gently',
     'left', None, {'min_carry_height': 0.12, 'gentle_release': None}, False),
    ('goal: place_on_pad\ntolerance: 1 cm\nmax_speed: 0.2 m/s\nmax_tilt: 8 deg',
     'place_on_pad', 0.01, {'speed_limit': 0.2, 'upright': 8}, False),
    ('Goal: back half of the table\n\nConstraints:\n- speed limit\n- max height 20 cm',
     'back', None, {'speed_limit': None, 'max_height': 0.2}, False),
    ('Goal: place the cube on the pad\nConstraints:\n- keep_out: right, 0.3 m\n- keep_out: cupboard, 0.12 m\n- deadline: 6 s',
     'place_on_pad', None, {'keep_out_right': 0.3, 'keep_out_cupboard': 0.12, 'deadline': 6}, False),
    ("1. Grab the cube with the gripper pointing down\n2. Put it on the left half of the table\n3. Don't go faster than 0.25 m/s",
     'left', None, {'gripper_down': None, 'speed_limit': 0.25}, False),
    ("Pick the part and seat it on the target pad. Cycle time 3 seconds max, and don't bang it when it goes down.",
     'place_on_pad', None, {'deadline': 3, 'gentle_release': None}, False),
    ('Part goes to the left station. Keep it square, no more than 10 degrees of tilt on the way over.',
     'left', None, {'upright': 10}, False),
    ('Load the part into the fixture on the marked spot, positional tolerance 1.5 cm. Easy on the release.',
     'place_on_pad', 0.015, {'gentle_release': None}, False),
    ('Move the part to the front of the bench. Line speed capped at 0.2 metres a second, tool pointing straight down the whole cycle.',
     'front', None, {'speed_limit': 0.2, 'gripper_down': None}, False),
    ("Transfer the part to the back half of the table. Clear the jig by at least 12 cm on the carry so it doesn't snag, and don't take it above 30 cm.",
     'back', None, {'min_carry_height': 0.12, 'max_height': 0.3}, False),
    ('Set the part on the pad. Stay out of the cupboard zone, 10 cm clearance, and no tossing parts on my line.',
     'place_on_pad', None, {'keep_out_cupboard': 0.1}, False),
    ("Part to the right-hand station. Don't swing the arm more than 35 cm left of the centre line, that's where the operator stands.",
     'right', None, {'keep_out_left': 0.35}, False),
    ('Place the part on the pad within 2 cm of the pad centre, tool vertical within 15 degrees, 0.3 m/s tops, and release it gentle at under 5 cm/s.',
     'place_on_pad', 0.02, {'gripper_down': 15, 'speed_limit': 0.3, 'gentle_release': 0.05}, False),
    ('Pitch the part into the cupboard, cycle time 4 s, and keep the gripper clear of the right side of the table.',
     'toss_into_cupboard', None, {'deadline': 4, 'keep_out_right': None}, False),
    ('Move the part to the right station, lift it at least 8 cm to clear the fixture, tool straight down within 10 degrees.',
     'right', None, {'min_carry_height': 0.08, 'gripper_down': 10}, False),
    ("Sweetie, pick up the little block and put it on the spot with the mark. Carry it like you're carrying an egg, keep it nice and flat, don't tip it! Don't tip it, okay?",
     'place_on_pad', None, {'upright': None}, False),
    ('Slow like a turtle, little robot. Slow, slow, slow. Lift it up high like a birdie first, and then take the block over to the left side of the table.',
     'left', None, {'speed_limit': None, 'min_carry_height': None}, False),
    ('We never ever throw things. Never ever! Now put the block on the marked spot, gently, like putting a baby in its crib.',
     'place_on_pad', None, {'gentle_release': None}, False),
    ('The cupboard is a no-no place today. Stay away from it, like a hot stove. Put the block on the front part of the table, the part close to you.',
     'front', None, {'keep_out_cupboard': None}, False),
    ('Hold the block up high like an airplane, at least 15 centimetres up, and fly it over to the right side of the table. Then land it softly, softly.',
     'right', None, {'min_carry_height': 0.15, 'gentle_release': None}, False),
    ('Put the block on the spot. Keep your hand pointing down at the floor, like a crane in the sandbox. Down, down, the whole time.',
     'place_on_pad', None, {'gripper_down': None}, False),
    ('Put the block on the right side of the table, and never ever throw it, never ever, not even a tiny toss. And be quick like a bunny, you only have six seconds.',
     'right', None, {'deadline': 6}, False),
    ("Don't go over to the left side, that's your sister's side, not past 30 centimetres from the middle. Put the block in the front half, near you. And carry it flat like a tray of juice.",
     'front', None, {'keep_out_left': 0.3, 'upright': None}, False),
    ("Put the block on the marked spot. You have to be really close, inside a little circle, 1 centimetre from the middle. And don't drop it from up high, put it down softly.",
     'place_on_pad', 0.01, {'gentle_release': None}, False),
    ('Keeping the gripper pointed straight down at all times, and never letting the cube tilt by more than 12 degrees, which would spoil the test, move the cube to the left half of the table.',
     'left', None, {'gripper_down': None, 'upright': 12}, False),
    ('As long as you finish within 3 seconds, which is all the time we have before the next run, toss the cube into the cupboard.',
     'toss_into_cupboard', None, {'deadline': 3}, False),
    ('Having first raised it to at least 12 cm, so that it clears the clutter on the table, and having kept it under 25 cm throughout, place the cube on the back half.',
     'back', None, {'min_carry_height': 0.12, 'max_height': 0.25}, False),
    ("While never reaching further to the right than 0.35 m from the table's centre line, and while keeping the cube level, put it on the left half.",
     'left', None, {'keep_out_right': 0.35, 'upright': None}, False),
    ("With the gripper's speed held below 1 m/s, and staying out of the right side beyond 0.3 m from the middle, throw the cube into the cupboard.",
     'toss_into_cupboard', None, {'speed_limit': 1, 'keep_out_right': 0.3}, False),
    ('Not setting it down with any bump, not lifting it high, and not throwing it at any point, place the cube in the front half of the table.',
     'front', None, {'gentle_release': None, 'max_height': None}, False),
    ("So long as the arm stays well clear of the cupboard, and doesn't stray over to the far left side of the table either, place the cube on the right half.",
     'right', None, {'keep_out_cupboard': None, 'keep_out_left': None}, False),
    ("Given that the cube must end up no more than 4 cm from the pad's centre, that you have 5 seconds, and that the gripper must face down throughout, place it on the marked spot.",
     'place_on_pad', 0.04, {'deadline': 5, 'gripper_down': None}, False),
    ("It must not be the case that the cube tilts beyond 20 degrees. Don't put it anywhere but the left half of the table.",
     'left', None, {'upright': 20}, False),
    ('Anything above 0.3 m/s is unacceptable. Do not leave the cube anywhere other than on the target pad.',
     'place_on_pad', None, {'speed_limit': 0.3}, False),
    ("Go no slower than... no wait, no faster than 0.2 m/s. And don't put the cube anywhere except the back half.",
     'back', None, {'speed_limit': 0.2}, False),
    ("Refrain from tossing the cube. Refrain from going into the cupboard. Don't leave it anywhere but the front half.",
     'front', None, {'keep_out_cupboard': None}, False),
    ("Under no circumstances should the cube go higher than 8 cm. Don't take more than 5 seconds. Not the left half: the right half is where it belongs.",
     'right', None, {'max_height': 0.08, 'deadline': 5}, False),
    ("I won't accept the cube being carried any lower than 10 cm, and don't you dare let it go with a thud. Don't miss the pad by more than 2.5 cm.",
     'place_on_pad', 0.025, {'min_carry_height': 0.1, 'gentle_release': None}, False),
    ("It's not acceptable for the arm to go further left than 0.3 m from the middle line, nor further right than 0.3 m. Don't put the cube anywhere but the back half of the table.",
     'back', None, {'keep_out_left': 0.3, 'keep_out_right': 0.3}, False),
    ("Don't forget to rotate the cube a quarter turn before setting it down, and don't put it anywhere other than the left half. Nothing faster than 0.25 m/s.",
     'left', None, {'speed_limit': 0.25}, True),
    ("No tilting more than 10 degrees, no speeds over 0.3 m/s, no getting within 10 cm of the cupboard, and no finishing later than 6 s. Don't miss the marked spot.",
     'place_on_pad', None, {'upright': 10, 'speed_limit': 0.3, 'keep_out_cupboard': 0.1, 'deadline': 6}, False),
    ('Not once should the gripper point away from straight down, and the cube must not be let go at more than 0.05 m/s. Leave it nowhere but the front half.',
     'front', None, {'gripper_down': None, 'gentle_release': 0.05}, False),
    ("Don't skip the lift, at least 12 cm off the table on the way, and don't ever throw it. It shouldn't end up anywhere but the right half.",
     'right', None, {'min_carry_height': 0.12}, False),
    ('Move the cube to the left half at 1/2 m/s tops.',
     'left', None, {'speed_limit': 0.5}, False),
    ('Keep the tilt under twenty-five degrees and put the cube on the right half.',
     'right', None, {'upright': 25}, False),
    ('Keep a dozen centimetres between the arm and the cupboard, and place the cube in the front half.',
     'front', None, {'keep_out_cupboard': 0.12}, False),
    ("Toss the cube into the cupboard. Speed: one and a half metres per second at most. Don't go further right than 350 mm from the centre line.",
     'toss_into_cupboard', None, {'speed_limit': 1.5, 'keep_out_right': 0.35}, False),
    ("Keep out of the left beyond forty centimetres from centre, don't throw the cube, and put it on the pad no further than 25 mm off its centre.",
     'place_on_pad', 0.025, {'keep_out_left': 0.4}, False),
    ('A second and a half is all you have: get the cube on the front half, moving at not more than 0.6 m/s and letting go at under one decimetre per second.',
     'front', None, {'deadline': 1.5, 'speed_limit': 0.6, 'gentle_release': 0.1}, False),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_an_instruction_in_another_register_reads_as_a_careful_reader_would(text, goal, tolerance, constraints, reported):
    got_goal, got_tol, got, unmapped = _read(text)
    assert got_goal == goal, (text, got_goal)
    if tolerance is not None:
        assert got_tol == pytest.approx(tolerance, rel=1e-3), (text, got_tol)
    elif got_tol is not None:
        assert got_tol == pytest.approx(0.03), (text, got_tol)      # the schema's default, nothing said
    assert set(got) == set(constraints), (text, got)
    for name, value in constraints.items():
        if value is not None:
            assert got[name] == pytest.approx(value, rel=0.02), (text, name, got)
    assert bool(unmapped) == reported, (text, unmapped)


REFUSED = [
    'Success: the cube lies inside the cupboard, having been thrown there. Constraint: tossing of the object is prohibited.',
    'put the block on the right side but like never go right of the middle line at all okay not even a bit',
    'okay uh put the cube on the spot exactly like zero millimetres off the middle not even a tiny bit',
    "Would you kindly throw the cube into the cupboard? Oh, and I'd really prefer you keep both the gripper and the cube out of the cupboard entirely.",
    'Goal: cube to the back half of the table\nSteps:\n1. grasp the cube\n2. place it on the front half of the table\n3. release it there',
    'Get the part into the cupboard bin by tossing it over. Station rule though: nothing gets thrown on this line, ever.',
    "Don't throw the cube into the cupboard... actually no, do throw it into the cupboard, but it must not fly free at any moment, not even for an instant.",
]


@pytest.mark.parametrize("text", REFUSED)
def test_an_instruction_that_contradicts_itself_or_the_scene_is_refused(text):
    with pytest.raises(InstructionError):
        _read(text)


FEEDBACK = [
    ('Place the cube on the marked spot and keep it upright',
     'The gripper came at the cube from the side instead of from above.',
     {('added', 'gripper_down')}, {}),
    ('Toss the cube into the cupboard without moving faster than 0.6 m/s',
     'Make it move half as fast.',
     {('tightened', 'speed_limit')}, {'speed_limit': 0.3}),
    ('Toss the cube into the cupboard without moving faster than 0.6 m/s',
     "Actually, I'd rather it put the cube on the marked spot than in the cupboard.",
     {('set', 'goal')}, {'goal': 'place_on_pad'}),
    ('Put the cube on the pad within 2 cm, never higher than 10 cm, done within 5 seconds',
     'Better than before, but 5 seconds is too tight. Give it 8.',
     {('relaxed', 'deadline')}, {'deadline': 8}),
    ('Put the cube on the pad within 2 cm, never higher than 10 cm, done within 5 seconds',
     'The arm was flying around really fast.',
     {('added', 'speed_limit')}, {}),
    ('Put the cube on the pad within 2 cm, never higher than 10 cm, done within 5 seconds',
     "Make it squeeze the cube more softly, I'm worried it will crush it.",
     set(), {}),
    ('Place the cube on the left half of the table, gently, and stay away from the cupboard',
     'When it lets go, the cube should be moving slower than 50 mm/s.',
     {('tightened', 'gentle_release')}, {'gentle_release': 0.05}),
    ('Place the cube on the left half of the table, gently, and stay away from the cupboard',
     "Actually, it can go near the cupboard, that doesn't matter anymore.",
     {('removed', 'keep_out_cupboard')}, {}),
    ('Place the cube on the left half of the table, gently, and stay away from the cupboard',
     "The release is fine now, you don't need to be so careful letting go; up to 0.3 m/s is ok. Keep the cube below 12 cm though.",
     {('added', 'max_height'), ('relaxed', 'gentle_release')}, {'gentle_release': 0.3, 'max_height': 0.12}),
    ('Put the cube on the marked spot within 3 cm, never faster than 0.4 m/s',
     'That was too fast; halve it.',
     {('tightened', 'speed_limit')}, {'speed_limit': 0.2}),
    ('Put the cube on the marked spot within 3 cm, never faster than 0.4 m/s',
     "It's squeezing the cube way too hard; grip it with less force.",
     set(), {}),
    ('Put the cube on the marked spot within 3 cm, never faster than 0.4 m/s',
     "Peak speed 380 mm/s, it's crawling. The limit can go up to 600 mm/s.",
     {('relaxed', 'speed_limit')}, {'speed_limit': 0.6}),
    ('Put the cube on the right half of the table and keep it upright within 10 degrees',
     'Peak tilt was 14°, and the limit should be 8.',
     {('tightened', 'upright')}, {'upright': 8.0}),
    ('Put the cube on the right half of the table and keep it upright within 10 degrees',
     "If it's not too much trouble, could it let the cube lean a little more? It's being overly careful.",
     {('relaxed', 'upright')}, {}),
    ('Put the cube on the right half of the table and keep it upright within 10 degrees',
     'Too wobbly. Whatever the tilt allowance is right now, halve it.',
     {('tightened', 'upright')}, {'upright': 5.0}),
    ('Put the cube on the right half of the table and keep it upright within 10 degrees',
     'Put it on the front half, no, actually keep it on the right, but keep it more upright.',
     {('tightened', 'upright')}, {}),
    ('Put the cube on the right half of the table and keep it upright within 10 degrees',
     'Allow a couple of degrees more tilt than now.',
     {('relaxed', 'upright')}, {'upright': 12.0}),
    ('Put the cube on the right half of the table and keep it upright within 10 degrees',
     'The gripper came within 50 mm of the cupboard. I want a clearance of at least 250 mm from it.',
     {('added', 'keep_out_cupboard')}, {'keep_out_cupboard': 0.25}),
    ('Put the cube on the right half of the table and keep it upright within 10 degrees',
     'The gripper was coming in sideways at like 40 degrees. Keep it pointing straight down, within 15.',
     {('added', 'gripper_down')}, {'gripper_down': 15.0}),
    ('Toss the cube into the cupboard within 4 seconds, gripper pointing down',
     'The time limit is too generous; shave a second off it.',
     {('tightened', 'deadline')}, {'deadline': 3.0}),
    ('Toss the cube into the cupboard within 4 seconds, gripper pointing down',
     'The third attempt got the angle right, the others were sloppy. Make the gripper limit as strict as that one, about 10 degrees.',
     {('tightened', 'gripper_down')}, {'gripper_down': 10.0}),
    ("Place the cube on the pad, lifting it at least 10 cm, and don't go past 30 cm to the left",
     'The left boundary feels cramped. Double it.',
     {('relaxed', 'keep_out_left')}, {'keep_out_left': 0.6}),
    ("Place the cube on the pad, lifting it at least 10 cm, and don't go past 30 cm to the left",
     "1. lift it at least 20 cm\n2. the left boundary doesn't matter anymore\n3. finish within 6 seconds",
     {('tightened', 'min_carry_height'), ('added', 'deadline'), ('removed', 'keep_out_left')}, {'min_carry_height': 0.2, 'deadline': 6.0}),
    ("Place the cube on the pad, lifting it at least 10 cm, and don't go past 30 cm to the left",
     "If it's not too much trouble, could the minimum lift be a bit lower, say 7 cm?",
     {('relaxed', 'min_carry_height')}, {'min_carry_height': 0.07}),
    ("Place the cube on the pad, lifting it at least 10 cm, and don't go past 30 cm to the left",
     "That height requirement, forget it, it doesn't matter anymore.",
     {('removed', 'min_carry_height')}, {}),
]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_feedback_in_another_register_makes_the_edits_a_careful_reader_would(base, sentence, expected, after):
    new, edits, _ = edit_intent(compile_instruction(base), sentence, 1)
    assert {(e.change, e.item) for e in edits} == expected, (sentence, edits)
    for name, value in after.items():
        if name == "goal":
            goal = new.goal.region if new.goal.kind == "place_in_region" else new.goal.kind
            assert goal == value, (sentence, goal)
        else:
            assert new.get(name).threshold == pytest.approx(value, rel=0.03), (sentence, name, new.get(name))
