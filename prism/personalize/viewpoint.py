"""Sides said from where the speaker stands. The scene's left and right are the robot's (y to the
robot's left, ``prism.tasks.state_api``). A person who says they face the robot ("standing opposite
the robot", "facing it from across the table") has the robot's left on their right, so "the half to
my left" is the robot's right half; a person who says nothing of where they stand, or speaks "from
the robot's point of view", is read in the robot's frame. The sentence that says where the speaker
stands asks for nothing and is taken out.
"""
from __future__ import annotations

import re

_FACING = r"(?:facing (?:the robot|the arm|it)|opposite (?:the robot|the arm|it)|across (?:the table )?from (?:the robot|the arm|it)|" \
          r"(?:from )?across the table|in front of (?:the robot|the arm)|with the robot facing me|" \
          r"(?:on|at) the (?:far|other|opposite) (?:side|end) of the table)"
# standing where the robot looks the same way: its sides are the speaker's
_BESIDE = r"(?:behind|beside|next to|alongside) (?:the robot|the arm|it)"
_FACES_ROBOT_RE = re.compile(r"\b" + _FACING, re.IGNORECASE)
# the sentence or lead that only says where the speaker stands: "Standing facing the robot:",
# "I'm standing opposite the robot, facing it.", "standing here facing the robot,", "From the robot's
# own point of view:"
_STANDPOINT_RE = re.compile(r"(?:(?<=^)|(?<=[.;:!?,]\s)|(?<=\n))\s*(?:also,?\s+)?(?:(?:i'?m|i am)\s+)?(?:(?:standing|sitting)(?:\s+here)?\s+)?"
                            r"(?:" + _FACING + r"(?:,?\s+(?:facing it|from across the table|" + _FACING + r"))*|"
                            r"from the robot'?s (?:own )?(?:point of view|perspective|viewpoint|side)|" + _BESIDE + r"(?:\s+here)?)\s*[:.,;]\s*",
                            re.IGNORECASE)
_MY_SIDE_RE = re.compile(r"\b(?:(to|on|at|toward|towards)\s+)?my\s+(left|right)(?:[- ]hand)?(\s+(?:side|half))?\b", re.IGNORECASE)
_ITS_SIDE_RE = re.compile(r"\b(?:(to|on|at|toward|towards)\s+)?(?:its|the robot'?s)\s+(?:own\s+)?(left|right)(?:[- ]hand)?(\s+(?:side|half))?\b",
                          re.IGNORECASE)
# "the half of the table to my left" -> "the left half of the table"
_HALF_TO_SIDE_RE = re.compile(r"\bthe (half|side)( of the table)? (?:to|on|at) the (left|right)(?:[- ]hand)?(?: side)?\b", re.IGNORECASE)
_MIRROR = {"left": "right", "right": "left"}


def speaker_sides_as_robot_sides(text: str) -> str:
    """``text`` with "my left / right" said as the robot's side, and the standpoint taken out."""
    if not re.search(r"\b(?:my|its|robot'?s)\s+(?:own\s+)?(?:left|right)\b|\bthe (?:half|side)(?: of the table)? (?:to|on|at) the\b|"
                     r"\b(?:closest|nearest|closer|nearer|furthest|farthest|further|farther) (?:to|from) me\b|\b" + _BESIDE,
                     text, re.IGNORECASE):
        return text
    mirror = bool(_FACES_ROBOT_RE.search(text)) and \
        not re.search(r"\bfrom the robot'?s (?:own )?(?:point of view|perspective|viewpoint)\b", text, re.IGNORECASE)
    beside = bool(re.search(r"\b" + _BESIDE, text, re.IGNORECASE))
    text = _STANDPOINT_RE.sub(" ", text)
    if mirror or beside:        # "the half closest to me": the far half seen from across the table, the near one from behind
        near, far = ("back", "front") if mirror else ("front", "back")
        text = re.sub(r"\bthe (half|side)(?: of the table)? (?:that'?s |that is )?(?:closest|nearest|closer|nearer) to me\b", rf"the {near} \1", text,
                      flags=re.IGNORECASE)
        text = re.sub(r"\bthe (half|side)(?: of the table)? (?:that'?s |that is )?(?:furthest|farthest|further|farther) (?:away )?from me\b",
                      rf"the {far} \1", text, flags=re.IGNORECASE)

    def side(m: re.Match, flip: bool) -> str:
        word = m.group(2).lower()
        word = _MIRROR[word] if flip else word
        return f"{m.group(1) + ' ' if m.group(1) else ''}the {word}{m.group(3) or ''}"
    text = _MY_SIDE_RE.sub(lambda m: side(m, mirror), text)
    text = _ITS_SIDE_RE.sub(lambda m: side(m, False), text)
    # ("move the cube over to my right": that half)
    text = re.sub(r"\b(put|place|move|set|bring|take|drop|lay)\s+(it|the cube|the block|the box)\s+(?:over\s+)?(?:to|on|onto)\s+the (left|right)\b"
                  r"(?!\s*(?:half|side|hand|of|-))", r"\1 \2 on the \3 half", text, flags=re.IGNORECASE)
    return _HALF_TO_SIDE_RE.sub(lambda m: f"the {m.group(3).lower()} {m.group(1)}{m.group(2) or ''}", text)
