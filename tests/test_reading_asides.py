"""Reading what is said around a request: a ticket's priority, story and acceptance-criteria
labels; a retired hobbyist's greetings, anecdotes, inches and feet and polite wishes (*"I'd be
grateful if"*); a safety officer's numbered SHALL clauses with *"for the avoidance of doubt"*; a
lecturer's remarks to the class; a support chat's apologies; a paper's citations; a streamer's
chat; a parent talking to a child mid-sentence; and numbers taken back aloud (*"3 cm, no, make
that 2 cm"*, *"0.5, actually no, let's be conservative, 0.3"*). Feedback from a coach, a QA tester,
a texter, a child, a reviewer, a statistician, a designer, a professor, a safety auditor, a shift
log, a frustrated typist, a gamer, a schoolteacher and a chatbot user. What asks nothing of the
robot is not reported; what asks for something the reader cannot do still is. Each case is what a
careful reader takes from the text."""
from __future__ import annotations

import pytest

from prism.intent import compile_instruction, edit_intent
from prism.personalize.clauses import split_clauses
from test_reading_registers import _read, check_feedback, check_instruction

INSTRUCTIONS = [
    ('Priority: P1. Story: cube goes on the target pad. AC: cube resting on pad, within 2 cm of pad centre. AC: cube tilt never above 10 degrees. Business context: this unblocks the Q3 demo for the logistics customer.',
     'place_on_pad', 0.02, {'upright': 10}, False),
    ('Priority: P2. Cube to the back half of the table. AC: speed limit 0.3 m/s. AC: robot takes a photo of the cube once placed and attaches it to this ticket. Business value: QA traceability.',
     'back', None, {'speed_limit': 0.3}, True),
    ('Priority: P2. Place on pad. AC: lift cube at least 10 cm during carry. AC: cube stays within 20 degrees of upright. Definition of done: cube on pad, released, at rest. Background: in production the pad sits behind a 6 cm lip.',
     'place_on_pad', None, {'min_carry_height': 0.1, 'upright': 20}, False),
    ('put it on the right half then wave at me lol',
     'right', None, {}, True),
    ('Good afternoon. Would you kindly place the little cube on the target pad, within about an inch of its centre? I spent forty years as a draughtsman, so I do appreciate a bit of precision. Thank you ever so much.',
     'place_on_pad', 0.0254, {}, False),
    ("Hello there. I'd be grateful if the robot could set the block down on the left-hand half of the table, moving no faster than one foot per second. My grandson set this whole thing up for me last Christmas, bless him.",
     'left', None, {'speed_limit': 0.3048}, False),
    ('Would you please put the cube on the pad and keep it upright, never tipping it more than fifteen degrees? My late wife kept a china cabinet, and I learned the hard way what tipping things does.',
     'place_on_pad', None, {'upright': 15}, False),
    ("Would you be so kind as to place the cube on the right-hand half of the table, and afterwards give it a lick of blue paint? I've always fancied a blue one. Please keep the gripper under half a foot per second.",
     'right', None, {'speed_limit': 0.1524}, True),
    ("Kindly toss the cube into the cupboard within a minute and a half, and keep the gripper pointed downward within thirty degrees. I once pitched a horseshoe clean over the fence at the county fair, but that's another story.",
     'toss_into_cupboard', None, {'deadline': 90, 'gripper_down': 30}, False),
    ("Would you place the cube on the pad and then have the robot say 'hello' to my granddaughter, who is visiting this weekend? She'll be thrilled. Keep the cube level within five degrees, please.",
     'place_on_pad', None, {'upright': 5}, True),
    ("Kindly place the cube on the far half of the table. Please don't let the arm or the cube wander more than a foot and a half to the right of the centre line; that's where I keep my tea. Thank you kindly.",
     'back', None, {'keep_out_right': 0.4572}, False),
    ("If you'd be so kind, put the cube on the pad within three quarters of an inch, and be done within twenty seconds. Many thanks; my wife says I spend far too long at this computer.",
     'place_on_pad', 0.01905, {'deadline': 20}, False),
    ('1. The cube SHALL be placed on the target pad. 2. The cube MUST NOT be thrown. 3. For the avoidance of doubt, this document imposes no time limit.',
     'place_on_pad', None, {}, False),
    ('1. The cube SHALL be placed on the target pad. 2. The robot MUST log every joint torque to the safety audit file. 3. The gripper MUST NOT exceed 0.3 m/s.',
     'place_on_pad', None, {'speed_limit': 0.3}, True),
    ('1. The cube SHALL be tossed into the cupboard. 2. The task MUST be completed within 10 s. 3. For the avoidance of doubt, no restriction is placed on end-effector speed.',
     'toss_into_cupboard', None, {'deadline': 10}, False),
    ("Okay, so, as you can see, we've got a cube and a pad. Let's ask it to put the cube on the pad within, say, 3 cm, no, make that 2 cm. Note that I'm not giving it any other limits yet.",
     'place_on_pad', 0.02, {}, False),
    ("Right, for this next one, let's place the cube on the left half of the table and cap the speed at 0.5 metres per second, actually no, let's be conservative, 0.3. You'll see why in a minute.",
     'left', None, {'speed_limit': 0.3}, False),
    ("Now, the fun one. Toss the cube into the cupboard. I think we'll give it, hmm, 20 seconds. Note that the toss is the whole point here, so there's no speed cap.",
     'toss_into_cupboard', None, {'deadline': 20}, False),
    ("Okay, let's have it put the cube on the right half of the table and then, just for fun, stack a second cube on top of it. Note the second cube is sitting by the pad, as you can see.",
     'right', None, {}, True),
    ("For this one we put the cube on the far half, the half away from the robot, and we carry it at least 10 cm up, sorry, 10 is too much, let's do 7 cm. Note that this is checked at the end of the episode.",
     'back', None, {'min_carry_height': 0.07}, False),
    ("Okay, pad placement, 2.5 cm tolerance, lift it at least 5 cm while carrying, and let's give it a minute. Maybe a minute. Yes, 60 seconds.",
     'place_on_pad', 0.025, {'min_carry_height': 0.05, 'deadline': 60}, False),
    ("Now let's place the cube on the back half, and while it's doing that, have it record a video from the wrist camera so we can watch it afterwards. Speed limit, let's say, 0.4 metres per second.",
     'back', None, {'speed_limit': 0.4}, True),
    ("Toss it into the cupboard, and, note this, don't let the arm go more than 35 cm to the right of the centre line. And finish within 12 seconds, or 15, let's be generous, 15.",
     'toss_into_cupboard', None, {'keep_out_right': 0.35, 'deadline': 15}, False),
    ("And finally, put the cube on the back half, no tossing, done within 45 seconds. That's it for today, thanks everyone.",
     'back', None, {'deadline': 45}, False),
    # a support chat, a methods paragraph with citations, a streamer, literal English, a busy parent
    ("Hi there! 😊 Sorry to bother you, I'm new to this. Could the robot put the cube on the pad please? It needs to stay upright, no more than 10 degrees of tilt. Hope that makes sense! Thanks so much!!",
     'place_on_pad', None, {'upright': 10}, False),
    ('Hey! 👋 Apologies in advance, my last request was confusing. This time: just toss the cube into the cupboard, and please finish within 20 seconds. Thank you sooo much! 🙏',
     'toss_into_cupboard', None, {'deadline': 20}, False),
    ('Hi!! 😊 Could the robot place the cube on the pad and then take a photo of it for my report? Keep it under 15 cm high please. Sorry for the extra ask, thanks so much!!',
     'place_on_pad', None, {'max_height': 0.15}, True),
    ("Hi!! 😊 Could you toss the cube into the cupboard? Oh and please keep the gripper pointing downwards, no more than 45 degrees from straight down. Sorry, I know that's a lot! Thanks so much!!",
     'toss_into_cupboard', None, {'gripper_down': 45}, False),
    ('Hi there 🙂 Apologies if this is obvious. Please place the cube on the back half of the table, carrying it at least 8 cm above the table on the way. Thanks so much!!',
     'back', None, {'min_carry_height': 0.08}, False),
    ('The cube was required to be placed on the target pad with a horizontal tolerance of 1.5 cm (cf. Sec. 3). Throughout transport, the tilt of the cube was required to remain below 10°.',
     'place_on_pad', 0.015, {'upright': 10}, False),
    ('Placement on the pad was required, within ± 5 mm of the pad centre. The gripper approach axis was required to deviate by no more than 12° from the downward vertical (cf. Sec. 2.4).',
     'place_on_pad', 0.005, {'gripper_down': 12}, False),
    ('The cube was required to be placed in the half of the table nearest the robot base. Tossing of the object was not permitted, and release was required to be gentle, with a release speed not exceeding 0.05 m/s (cf. Sec. 3.1).',
     'front', None, {'gentle_release': 0.05}, False),
    ('The cube was required to be placed on the pad within 2 cm. In addition, the joint torques were to be logged at 100 Hz and exported as a CSV file for subsequent analysis (cf. Appendix B).',
     'place_on_pad', 0.02, {}, True),
    ('Placement on the pad was required within ± 8 mm. The cube was required to be released at a speed below 3 cm/s, and its tilt was required not to exceed 5° (cf. Sec. 2.2).',
     'place_on_pad', 0.008, {'gentle_release': 0.03, 'upright': 5}, False),
    ('Placement in the distal half of the table (far from the robot) was required, with the cube carried at a height of no less than 0.1 m (cf. Sec. 3.3).',
     'back', None, {'min_carry_height': 0.1}, False),
    ("chat we're going CRAZY today: place the cube on the pad and then make the robot do a little victory dance 💃 keep the cube under 20 cm high tho",
     'place_on_pad', None, {'max_height': 0.2}, True),
    ("right side of the table chat. don't let it wander more than 10 cm-ish to the left of the center line",
     'right', None, {'keep_out_left': 0.1}, False),
    ('Cube placing to pad, error under 5 mm. Releasing speed is under 2 cm/s. Cube tilt under 3 degree.',
     'place_on_pad', 0.005, {'gentle_release': 0.02, 'upright': 3}, False),
    ('Okay, put the cube on the pad, and keep it upright, no more than— Sam, put that down! —no more than ten degrees of tilt.',
     'place_on_pad', None, {'upright': 10}, False),
    ('Toss the cube into the cupboard, in, um, thirty sec— no, forty seconds. Forty. Mia, shoes on please.',
     'toss_into_cupboard', None, {'deadline': 40}, False),
    ("Put the cube on the front half, the half near the robot. Don't throw it. And let it go gently. Sam! Not on the sofa!",
     'front', None, {'gentle_release': None}, False),
    ("Put the cube on the pad, keep it under twenty centimetres high, and, hang on, and then play some music when it's done. Yes, play music.",
     'place_on_pad', None, {'max_height': 0.2}, True),
    ("Just put the cube on the pad. That's all. Mia, did you brush your teeth?",
     'place_on_pad', None, {}, False),
    ('Put the cube on the pad within one centimetre, let go of it gently, under three centimetres per second, and keep the tilt under five degrees. Sam, gentle with the cat!',
     'place_on_pad', 0.01, {'gentle_release': 0.03, 'upright': 5}, False),
    ('Right half of the table. Stay out of the left beyond, um, fifteen centimetres from the centre line. Mia, leave your brother alone.',
     'right', None, {'keep_out_left': 0.15}, False),
    ('Put the cube on the back half, the far side, and carry it at least three inches up. Three inches. Sam, come here.',
     'back', None, {'min_carry_height': 0.0762}, False),
    # what still asks (not an aside): a request in a question, a request beside a story
    ("Could you take a photo of the cube once it is on the pad? I spent years as a photographer.",
     'place_on_pad', None, {}, True),
    ("Let's not toss it: put the cube on the left half.",
     'left', None, {}, False),
    ("Why not lift it at least 10 cm on the way? Place the cube on the pad.",
     'place_on_pad', None, {'min_carry_height': 0.1}, False),
]


@pytest.mark.parametrize("text,goal,tolerance,constraints,reported", INSTRUCTIONS)
def test_what_is_said_around_a_request_asks_nothing(text, goal, tolerance, constraints, reported):
    check_instruction(text, goal, tolerance, constraints, reported)


FEEDBACK = [
    ('Place the cube on the target pad, keep it upright within 15 degrees, and finish within 10 seconds.',
     'the box is wobbly. make it stay flat flat flat. and it can take a bit more time, thats ok',
     {('relaxed', 'deadline'), ('tightened', 'upright')}, {}),
    ('Toss the cube into the cupboard, lifting it at least 10 cm before the throw, moving no faster than 0.5 m/s.',
     'ngl just put it on the pad instead',
     {('set', 'goal')}, {'goal': 'place_on_pad'}),
    ('Toss the cube into the cupboard, lifting it at least 10 cm before the throw, moving no faster than 0.5 m/s.',
     'dont need to lift it 10cm b4 the throw, 5cm is fine',
     {('relaxed', 'min_carry_height')}, {'min_carry_height': 0.05}),
    ('Toss the cube into the cupboard, lifting it at least 10 cm before the throw, moving no faster than 0.5 m/s.',
     'Nice work! One more thing: ease off the speed a little, and keep that gripper pointing down the whole time.',
     {('added', 'gripper_down'), ('tightened', 'speed_limit')}, {}),
    ('Toss the cube into the cupboard, lifting it at least 10 cm before the throw, moving no faster than 0.5 m/s.',
     'it swings the box way way up high. not so high',
     {('added', 'max_height')}, {}),
    ('Place the cube on the left half of the table, never lifting it higher than 25 cm, and releasing it gently.',
     'You were asked for the left half and delivered it. But the gentle-release rule in the spec was overkill, drop it, and add a 10 s deadline that the spec forgot.',
     {('removed', 'gentle_release'), ('added', 'deadline')}, {'deadline': 10}),
    ('Place the cube on the left half of the table, never lifting it higher than 25 cm, and releasing it gently.',
     'it takes soooo long. be quick! like before i count to 5 seconds',
     {('added', 'deadline')}, {'deadline': 5}),
    ('Place the cube on the left half of the table, never lifting it higher than 25 cm, and releasing it gently.',
     'Release speed measured 0.08 m/s against the 0.1 m/s limit. Tighten the release speed limit to 0.05 m/s. Max height 0.19 m, fine.',
     {('tightened', 'gentle_release')}, {'gentle_release': 0.05}),
    ('Place the cube on the left half of the table, never lifting it higher than 25 cm, and releasing it gently.',
     'thats the wrong side lol, other side pls',
     {('set', 'goal')}, {'goal': 'right'}),
    ('Place the cube on the left half of the table, never lifting it higher than 25 cm, and releasing it gently.',
     'Gripper angle from vertical measured up to 48 deg; add a 25 deg limit on it. Max cube height 0.24 m is too close to the 0.25 m ceiling; bring the ceiling down to 0.18 m.',
     {('added', 'gripper_down'), ('tightened', 'max_height')}, {'gripper_down': 25, 'max_height': 0.18}),
    ('Place the cube on the front half of the table, keeping the gripper within 20 degrees of straight down and staying at least 15 cm away from the cupboard.',
     'You placed it in the front half as asked. The cupboard rule was never required by the customer; drop it. The gripper rule stays.',
     {('removed', 'keep_out_cupboard')}, {}),
    ('Place the cube on the front half of the table, keeping the gripper within 20 degrees of straight down and staying at least 15 cm away from the cupboard.',
     'Ep 4: the cube left the gripper at 0.3 m height and flew 0.2 m, which is a toss. Forbid tossing. Also the 20 deg gripper limit can go to 30 deg.',
     {('added', 'no_toss'), ('relaxed', 'gripper_down')}, {'gripper_down': 30}),
    # a senior engineer, a designer, a statistician, a non-native speaker, a bulleted review
    ('Place the cube on the target pad within 2 cm, never lifting it higher than 20 cm, and finish within 15 seconds.',
     "Over 50 episodes: 96% on the pad, peak height median 11 cm, time median 9.1 s. Is the 20 cm ceiling measured from the table top or from the cube's centre?",
     set(), {}),
    ('Place the cube on the back half of the table, moving no faster than 0.3 m/s and keeping it upright within 10 degrees.',
     'Peak EE speed median 0.29 m/s, at the cap in 70% of episodes, median time 18 s. Raise the cap to 0.5 m/s.',
     {('relaxed', 'speed_limit')}, {'speed_limit': 0.5}),
    ('Place the cube on the back half of the table, moving no faster than 0.3 m/s and keeping it upright within 10 degrees.',
     'Wrong half. Front, not back.',
     {('set', 'goal')}, {'goal': 'front'}),
    ('Place the cube on the back half of the table, moving no faster than 0.3 m/s and keeping it upright within 10 degrees.',
     'Please not care about the cube angle. It is a cube, it is fine when it turns.',
     {('removed', 'upright')}, {}),
    ('Place the cube on the back half of the table, moving no faster than 0.3 m/s and keeping it upright within 10 degrees.',
     "Speed cap's too generous. 0.15 m/s. Tilt spec is fine.",
     {('tightened', 'speed_limit')}, {'speed_limit': 0.15}),
    ('Place the cube on the back half of the table, moving no faster than 0.3 m/s and keeping it upright within 10 degrees.',
     'In 25% of episodes the gripper passed within 8 cm of the cupboard. Keep a 20 cm radius around it clear.',
     {('added', 'keep_out_cupboard')}, {'keep_out_cupboard': 0.2}),
    ('Place the cube on the right half of the table, carrying it at least 8 cm above the table and releasing it gently, without tossing.',
     'The min carry height requirement buys nothing. Kill it.',
     {('removed', 'min_carry_height')}, {}),
    ('Place the cube on the right half of the table, carrying it at least 8 cm above the table and releasing it gently, without tossing.',
     'Please put it to the front side, not the right side.',
     {('set', 'goal')}, {'goal': 'front'}),
    ('Place the cube on the right half of the table, carrying it at least 8 cm above the table and releasing it gently, without tossing.',
     "Stop caring how it's let go. Drop the release constraint.",
     {('removed', 'gentle_release')}, {}),
    ('Place the cube on the right half of the table, carrying it at least 8 cm above the table and releasing it gently, without tossing.',
     'In 18% of episodes the gripper came within 10 cm of the cupboard, and median episode length is 21.7 s. Add a 15 cm exclusion radius and finish within 25 s.',
     {('added', 'deadline'), ('added', 'keep_out_cupboard')}, {'keep_out_cupboard': 0.15, 'deadline': 25}),

    # a professor's email, a safety auditor, a shift log, a frustrated typist
    ('Toss the cube into the cupboard within 8 seconds, keeping the gripper within 30 degrees of straight down.',
     'observation: cube projected in a ballistic arc across the workspace. corrective action required: cease tossing entirely; the cube shall be placed on the target pad instead.',
     {('added', 'no_toss'), ('set', 'goal')}, {'goal': 'place_on_pad'}),
    ('Toss the cube into the cupboard within 8 seconds, keeping the gripper within 30 degrees of straight down.',
     '09:15 run 7 - gripper angle rule is failing good tosses. drop the straight-down requirement, doesnt matter for a throw. pls fix',
     {('removed', 'gripper_down')}, {}),
    ('Toss the cube into the cupboard within 8 seconds, keeping the gripper within 30 degrees of straight down.',
     'its to slow, shoud be in the cubbord way quicker then that',
     {('tightened', 'deadline')}, {}),
    ('Toss the cube into the cupboard within 8 seconds, keeping the gripper within 30 degrees of straight down.',
     'dont need the time limit at all, just get it in teh cubbord',
     {('removed', 'deadline')}, {}),
    ('Place the cube on the left half of the table, keeping it upright within 20 degrees and never above 25 cm.',
     'dont lift it so hihg, 10cm max',
     {('tightened', 'max_height')}, {'max_height': 0.1}),
    ('Place the cube on the front half of the table, releasing it gently and finishing within 20 seconds.',
     'Dear Alex, on second thought, let us have the cube placed on the target pad rather than the front half. Please also make sure it is never thrown. Best,',
     {('added', 'no_toss'), ('set', 'goal')}, {'goal': 'place_on_pad'}),
    ('Place the cube on the front half of the table, releasing it gently and finishing within 20 seconds.',
     'meh, back half instead',
     {('set', 'goal')}, {'goal': 'back'}),
    ('Place the cube on the front half of the table, releasing it gently and finishing within 20 seconds.',
     '13:55 run 8 - gentle release check failing eps that look fine. drop it. also 5 s quicker pls',
     {('removed', 'gentle_release'), ('tightened', 'deadline')}, {'deadline': 15}),
    ('Place the cube on the front half of the table, releasing it gently and finishing within 20 seconds.',
     'its way to slow, shoud be done in like 10 secs',
     {('tightened', 'deadline')}, {'deadline': 10}),

    # a gamer, a schoolteacher, an imperial engineer, a chatbot user
    ('Place the cube on the back half of the table, lifting it at least 6 cm and never faster than 0.25 m/s.',
     'A 6 cm lift clearance is excessive for a flat table. 3/4 in. minimum carry height is adequate.',
     {('relaxed', 'min_carry_height')}, {'min_carry_height': 0.01905}),
    ('Place the cube on the back half of the table, lifting it at least 6 cm and never faster than 0.25 m/s.',
     "it's going full speedrun mode, nerf the speed",
     {('tightened', 'speed_limit')}, {}),
    ('Toss the cube into the cupboard, lifting it at least 12 cm first and never going more than 35 cm to the left of the centre line.',
     'nah the left-side wall is a skill issue, just delete that rule fr',
     {('removed', 'keep_out_left')}, {}),
    ('Place the cube on the left half of the table, keeping it upright within 12 degrees and staying at least 15 cm from the cupboard.',
     'hey prism, change of plans: toss the cube into the cupboard instead, and drop the rule about staying away from the cupboard',
     {('set', 'goal'), ('removed', 'keep_out_cupboard')}, {'goal': 'toss_into_cupboard'}),
    ('Place the cube on the left half of the table, keeping it upright within 12 degrees and staying at least 15 cm from the cupboard.',
     'C. It goes to the left half, but I wanted the back half. Please correct that next time.',
     {('set', 'goal')}, {'goal': 'back'}),
    ('Place the cube on the left half of the table, keeping it upright within 12 degrees and staying at least 15 cm from the cupboard.',
     'hey prism can you make it finish within 9 seconds? and keep it from lifting the cube above 12 cm',
     {('added', 'deadline'), ('added', 'max_height')}, {'deadline': 9, 'max_height': 0.12}),

]


@pytest.mark.parametrize("base,sentence,expected,after", FEEDBACK)
def test_feedback_from_a_coach_a_tester_a_texter_a_child_and_a_reviewer(base, sentence, expected, after):
    check_feedback(base, sentence, expected, after)


def test_a_number_taken_back_aloud_is_the_last_one_said():
    for text, expected in [("Place it on the pad within 3 cm, no, make that 2 cm.", 0.02),
                           ("Place it on the pad within 3 cm, or, hmm, 2.5 cm.", 0.025),
                           ("Place it on the pad within 3 cm - sorry, 1 cm is too much, let's do 0.5 cm.", 0.005)]:
        assert compile_instruction(text).goal.tolerance_m == pytest.approx(expected), text
    # a second number said as a preference, or a bound after it, is not a taking back
    assert split_clauses("lift it at least 5 cm, or 8 cm if you can") == ["lift it at least 5 cm", "or 8 cm if you can"]
    assert split_clauses("done in 5 seconds, or 7 at the outside") == ["done in 5 seconds", "or 7 at the outside"]


def test_a_typo_is_read_only_as_a_word_the_reader_knows():
    # "draughtsman" is one letter from "dragghtsman", which only a pattern's wildcard ("drag...") matches
    _goal, _tol, got, _unmapped = _read("Place the cube on the pad. I worked as a draughtsman.")
    assert got == {}
    _goal, _tol, got, _unmapped = _read("Put it in the cupbaord, and go slowley, under 0.2 m/s.")
    assert got == {"speed_limit": pytest.approx(0.2)}


def test_limit_the_height_to_a_number_is_a_maximum():
    intent = compile_instruction("Toss it into the cupboard and limit the cube's height to 40 cm.")
    assert intent.get("max_height").max_height_m == pytest.approx(0.4)
    assert intent.get("min_carry_height") is None


def test_ease_off_takes_the_speed_down_and_ease_the_deadline_relaxes_it():
    base = compile_instruction("Place the cube on the pad, no faster than 0.5 m/s, within 10 seconds.")
    new, edits, _ = edit_intent(base, "One more thing: ease off the speed a little.", 1)
    assert [(e.change, e.item) for e in edits] == [("tightened", "speed_limit")]
    assert new.get("speed_limit").max_speed_mps < 0.5
    new, edits, _ = edit_intent(base, "Ease the deadline a bit.", 1)
    assert [(e.change, e.item) for e in edits] == [("relaxed", "deadline")]


def test_an_unread_clause_is_reported_when_it_has_a_requests_form():
    from prism.personalize.clauses import looks_like_request
    for asks in ("take a photo of it", "sing a song", "could you wave at me", "the robot must beep twice",
                 "i'd like a video", "a report of each run is emailed to me", "led_color=green",
                 "turning the lights off after", "a notification goes to the team when complete"):
        assert looks_like_request(asks), asks
    for says in ("the weather's been dreadful here", "my wife says i spend far too long at this computer", "hope that makes sense",
                 "magnificent", "consistent with prior work", "shoes on please", "investors have short attention spans"):
        assert not looks_like_request(says), says


def test_without_the_verb_word_list_every_unread_clause_is_reported(monkeypatch):
    import builtins
    from prism.personalize import clauses
    real_import = builtins.__import__

    def no_lemminflect(name, *args, **kwargs):
        if name == "lemminflect":
            raise ImportError(name)
        return real_import(name, *args, **kwargs)
    monkeypatch.setattr(builtins, "__import__", no_lemminflect)
    clauses._verb_lemmas.cache_clear()
    assert clauses.looks_like_request("the light in my den hangs rather low")
    assert clauses.looks_like_request("the weather's been dreadful here")
    clauses._verb_lemmas.cache_clear()


def test_a_typo_with_one_english_reading_is_read_as_it():
    from prism.personalize.spelling import correction
    assert correction("hihg") == "high"         # ("highg", which a pattern's wildcard matches, is no word)
    assert correction("cubbord") == "cupboard"
    assert correction("uprite") is None         # three edits away: reported, not guessed


def test_the_words_that_frame_a_request_are_not_reported_and_an_apology_takes_nothing_back():
    _goal, _tol, got, unmapped = _read("Caution: End-effector speed must not exceed 0.4 m/s. Verify that the cube stays "
                                       "upright, within 8 degrees. The Party shall place the Cube upon the Pad.")
    assert got == {"speed_limit": pytest.approx(0.4), "upright": pytest.approx(8)} and unmapped == []
    # the request before "Sorry, that's probably silly" stands, and is reported (no term waves)
    _goal, _tol, got, unmapped = _read("I think the cube should go on the pad, and then maybe the robot could wave at "
                                       "me afterwards? Sorry, that's probably silly.")
    assert any("wave" in u for u in unmapped), unmapped


def test_hard_as_an_intensifier_and_a_complaint_of_caution_ask_for_no_gentler_release():
    base = compile_instruction("Place the cube on the target pad, keeping the gripper within 20 degrees of straight "
                               "down and finishing within 12 seconds.")
    _new, edits, _ = edit_intent(base, "Bro it's lagging so hard, 12 sec is way too tight. Buff the timer to 20 s.", 1)
    assert {(e.change, e.item) for e in edits} == {("relaxed", "deadline")}
    _new, edits, _ = edit_intent(base, "It's so cautious it looks timid; let it move faster.", 1)
    assert "gentle_release" not in {e.item for e in edits}
    # about letting go, the same words are the release's
    _new, edits, _ = edit_intent(base, "It drops the cube so hard it bounces.", 1)
    assert ("added", "gentle_release") in {(e.change, e.item) for e in edits}
