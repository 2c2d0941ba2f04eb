"""Feedback said in forms the clause reader does not read directly, as the forms it does: a side
limit given up (*"let it go as far left as it likes"*), moved (*"move the left limit out to 70 cm"*,
*"let it wander 30 cm further to the left"*), a constraint dismissed (*"the gripper rule can go"*,
*"take the speed limit off"*, *"the speed limit is the problem, so take it off"*), and a goal asked
for as a wish (*"could we have it on the front half?"*).
"""
from __future__ import annotations

import re

_ITEM = (r"(?:(?:left|right)(?:[- ]side)? (?:limit|boundary|bound)|gripper (?:angle )?(?:rule|limit)|speed (?:limit|cap)|"
         r"height (?:cap|limit)|time limit|deadline|tilt (?:limit|rule)|upright rule|lift (?:height|rule)|cupboard (?:clearance|limit))")
_NUM_UNIT = r"(\d+(?:\.\d+)?\s*(?:cm|mm|m|centimet(?:re|er)s?|inch(?:es)?))"
_FORMS = tuple((re.compile(p, re.IGNORECASE), r) for p, r in (
    # a side limit given up: "let it go as far left as it likes / needs"
    (r"\b(?:let|allow) (?:it|the arm|the hand|the robot)(?: to)? (?:go |reach |wander |move |swing )?as far (left|right)"
     r"(?: as it (?:likes|wants|needs|can|pleases))?\b", r"remove the \1 limit"),
    # a side limit moved: "move the left limit out to 70 cm", "push the left boundary out by 10 cm"
    (r"\b(?:move|push|widen|extend|shift|put) (?:the|that) (?:(left|right)(?:[- ]side)? (?:limit|boundary|bound)|(?:limit|boundary|bound) "
     r"on the (left|right)) (?:out )?to " + _NUM_UNIT, lambda m: f"allow up to {m.group(3)} to the {m.group(1) or m.group(2)}"),
    (r"\b(?:move|push|widen|extend|shift) (?:the|that) (?:(left|right)(?:[- ]side)? (?:limit|boundary|bound)|(?:limit|boundary|bound) "
     r"on the (left|right)) out by " + _NUM_UNIT, lambda m: f"increase the {m.group(1) or m.group(2)} limit by {m.group(3)}"),
    # "let it wander 30 cm further to the left (than before)"
    (r"\b(?:let|allow) (?:it|the arm|the hand)(?: to)? (?:go|reach|wander|move|swing) " + _NUM_UNIT +
     r" (?:further|farther|more) (?:to the )?(left|right)(?: than (?:before|now|it does))?", r"increase the \2 limit by \1"),
    # a constraint dismissed: "the gripper rule can go", "the left limit has to go"
    (r"\b(?:the |that |this )?(" + _ITEM + r")\b\s*(?:\?\s*)?(?:can|has to|must|should|may) go\b", r"remove the \1"),
    (r"\btake (?:the |that )(" + _ITEM + r") off\b", r"remove the \1"),
    # "the speed limit is what's making it miss, ... so take it off": the item said before the pronoun
    (r"\b(?:the |that )(" + _ITEM + r")\b([^.;!?]{0,80}?)\b(?:take|drop|scrap|ditch|lose|remove) it(?: off| away| out)?\b",
     r"the \1\2remove the \1"),
    # a goal asked for as a wish: "could we have it on the front half instead?"
    (r"\b(?:could|can) (?:we|you|i) (?:please )?have (?:it|the cube) (on|in|into)\b", r"put it \1"),
))


def feedback_forms_as_words(text: str) -> str:
    for rx, replacement in _FORMS:
        text = rx.sub(replacement, text)
    return text
