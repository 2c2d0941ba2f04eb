"""Feedback said in forms the clause reader does not read directly, as the forms it does: a side
limit given up (*"let it go as far left as it likes"*), moved (*"move the left limit out to 70 cm"*,
*"let it wander 30 cm further to the left"*), a constraint dismissed (*"the gripper rule can go"*,
*"take the speed limit off"*, *"the speed limit is the problem, so take it off"*), a change offered on
a condition about the run (*"if it can't make it in 15 s, give it 20"*), and a goal asked for as a
wish (*"could we have it on the front half?"*).
"""
from __future__ import annotations

import re

_ITEM = (r"(?:(?:left|right)(?:[- ]side)? (?:limit|boundary|bound)|gripper (?:angle )?(?:rule|limit)|speed (?:limit|cap)|"
         r"height (?:cap|limit)|time limit|deadline|tilt (?:limit|rule)|upright rule|lift (?:height|rule)|cupboard (?:clearance|limit))")
_NUM_UNIT = r"(\d+(?:\.\d+)?\s*(?:cm|mm|m|centimet(?:re|er)s?|inch(?:es)?))"
def _unit_from_condition(condition: str, change: str) -> str:
    """The change, its bare number in the unit the condition said ("in 15 seconds, ... give it 20")."""
    unit = re.search(r"\d+(?:\.\d+)?\s*(seconds?|s|cm|mm|degrees?|m/s|cm/s)\b", condition, re.IGNORECASE)
    if unit:
        change = re.sub(r"\b(\d+(?:\.\d+)?)\b(?!\s*(?:[a-z/°%]|\.\d))", rf"\1 {unit.group(1)}", change, count=1)
    return change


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
    # a change offered on a condition about the run: "if it can't make the pad in 15 s, give it 20"; the
    # condition's number is the current one, the change is what follows it
    (r"^\W*if (?:it|the robot|the arm|the hand) (?:can'?t|cannot|doesn'?t|won'?t|isn'?t able to|struggles to|fails to)\b([^,;]{0,80}),\s*"
     r"(?:(?:i|we) (?:suppose|guess|think)\s*,?\s*)?(?:then\s+)?([^.;!?]*)", lambda m: _unit_from_condition(m.group(1), m.group(2))),
    (r"^\W*if (?:the )?(\d+(?:\.\d+)?)\s*(seconds?|s|cm|degrees?|m/s)\b[^,;]{0,40}\bis (?:too|a bit|rather) (?:tight|strict|short|"
     r"little|long|much|low|high|fast|slow)\b[^,;]*,\s*(?:(?:i|we) (?:suppose|guess|think)\s*,?\s*)?(\d+(?:\.\d+)?)\b(?!\s*[a-z/]*\d)",
     r"\3 \2"),
    # a goal asked for as a wish: "could we have it on the front half instead?"
    (r"\b(?:could|can) (?:we|you|i) (?:please )?have (?:it|the cube) (on|in|into)\b", r"put it \1"),
))


_CHANGE_VERBS = (r"(?:cap|raise|allow|let|give|have|make|set|lower|drop|remove|move|put|increase|decrease|use|switch|keep|loosen|"
                 r"tighten|relax|widen|extend|push|take|scrap|lift|bring|go with|add)")
# a condition, or someone's view, then the change: "if the 25 cm height cap is what's slowing it down,
# raise it to 35 cm", "Priya thinks it's too slow, so let it move at up to 0.4 m/s"; the change is
# what is asked, and its "it" is the item the condition named
_CONDITION_THEN_CHANGE_RE = re.compile(r"^\W*(?:(?i:if)\b(?P<cond>[^,;]{3,120}),|(?:[A-Z][a-z]+|[Tt]he [\w ]{2,20}?|[Mm]y \w+) (?:thinks|reckons|"
                                       r"says|feels|believes|points out)\b(?P<view>[^;]{3,120}?),?\s+(?:so|and so)\b)\s*"
                                       r"(?:(?:i|we) (?:suppose|guess|think)\s*,?\s*)?(?:then\s+)?(?=" + _CHANGE_VERBS + r"\b)")
_ITEM_RE = re.compile(r"\b(?:the |that )?(?:\d+(?:\.\d+)?\s*(?:cm|s|seconds?|degrees?|m/s)\s+)?(" + _ITEM + r")\b", re.IGNORECASE)


def _change_after_condition(text: str) -> str:
    m = _CONDITION_THEN_CHANGE_RE.match(text)
    if not m:
        return text
    change = text[m.end():]
    item = _ITEM_RE.search(m.group("cond") or m.group("view") or "")
    if item:     # "raise it to 35 cm": it is the height cap
        change = re.sub(r"^(" + _CHANGE_VERBS + r") it\b", rf"\1 the {item.group(1)}", change, count=1, flags=re.IGNORECASE)
    # a change that names nothing of its own ("allow 4 cm") needs its condition to say what it changes
    if not (_ITEM_RE.search(change) or re.search(r"\b(?:speed|height|tilt|upright|deadline|time|seconds?|limit|half|pad|cupboard|"
                                                 r"gripper|left|right|m/s|degrees?)\b", change, re.IGNORECASE)):
        return text
    return change


def feedback_forms_as_words(text: str) -> str:
    for rx, replacement in _FORMS:
        text = rx.sub(replacement, text)
    return _change_after_condition(text)
