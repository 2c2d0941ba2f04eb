"""What a speaker takes back as they talk: a number, a place, a verb or a whole clause said and
then corrected or withdrawn.

Said aloud (or dictated), a request carries its own edits: *"30 seconds, I mean 40"*, *"on the
left, no wait, the right half"*, *"drop it off, I mean place it"*, *"don't toss it... actually
tossing is fine"*, *"keep it under 20 cm, scratch that"*. Only the final meaning is asked for, so
each correction is applied to the text before it is split into clauses: what was taken back is
gone, and what replaced it stands where it was said.
"""
from __future__ import annotations

import difflib
import re

from prism.personalize.lexicon import NUMBER_WORDS

# a number taken back for another: "0.3 m/s, er, I mean 0.2", "at least 10 - sorry, 15 centimetres"
# (said aloud, the taking back can run on: "3 cm, no, make that 2 cm", "0.5 m/s, actually no, let's
# be conservative, 0.3", "10 cm up, sorry, 10 is too much, let's do 7 cm", "40 cm, or, hmm, 50 cm";
# "5 cm, or 8 if you can" keeps both: the second is a preference)
_UNIT_WORD = (r"\s*(?:(?:centi|milli)?met(?:er|re)s?(?:\s+(?:a|per)\s+second)?|[cm]?m/s|mm/s|[cm]?m|inch(?:es)?|in|ft|feet|"
              r"foot|s|secs?|seconds?|min(?:ute)?s?|deg(?:rees?)?|°)(?![\w/])")
_TAKE_BACK = (r"(?:i mean|i meant|sorry|no|nope|wait(?=[,!.])|make that|make it|or rather|rather|correction|actually(?: no)?|or|maybe|scratch that|"
              r"let'?s (?:say|do|make it|go with|use)|let'?s be \w+|\d+(?:\.\d+)? is too (?:much|little|high|low|strict|"
              r"tight|loose|long|short|fast|slow)|er+|um+|uh+|erm|hmm+)")
# ("beyond 30 cm, no wait, beyond 5 cm": the bound's word said again with the number)
_BOUND_SAID_AGAIN = r"(?:(?:beyond|past|over|under|below|above|within|at most|at least|up to|max(?:imum)?|min(?:imum)?|about|around)\s+)?"
_NUMBER_CORRECTED_RE = re.compile(r"(\d+(?:\.\d+)?)(" + _UNIT_WORD + r")?(\s+(?:up|high|away|off|long|wide))?"
                                  r"\s*(?:,|-+|\.{2,}|[\u2014\u2013])\s*(?:" + _TAKE_BACK + r"\s*[,:]?\s*)+" + _BOUND_SAID_AGAIN +
                                  r"(\d+(?:\.\d+)?)(?!\s*is too)(?!(?:" + _UNIT_WORD + r")?\s*(?:if|at (?:the )?(?:most|outside|best|"
                                  r"worst|a push)|tops)\b)(" + _UNIT_WORD + r")?", re.IGNORECASE)
# "within 2 centimetres of the centre, actually 1": a number taken back past the words that said what
# it bounds (only for a marker that can mean nothing else)
_STRONG_TAKE_BACK = r"(?:i mean|i meant|sorry|make that|make it|scratch that|strike that|correction:?|or rather|no,? wait|wait|actually)"
_NUMBER_CORRECTED_AFTER_WORDS_RE = re.compile(r"(\d+(?:\.\d+)?)(" + _UNIT_WORD + r")?((?:\s+[a-z']+){0,4}?)\s*(?:,|\.{1,3}|[\u2014\u2013]|-+)\s*"
                                              r"(?:no,?\s*)?(?:" + _STRONG_TAKE_BACK + r"\s*[,:]?\s*)+(\d+(?:\.\d+)?)(" + _UNIT_WORD +
                                              r")?(?=\s*(?:[,.;!?]|$))(?!\s*(?:,|\.{1,3})\s*(?:no|nope|sorry|i mean|actually|wait)\b)", re.IGNORECASE)


def numbers_taken_back(text: str) -> str:
    """Each number taken back replaced by the one said after it, in turn ("12 seconds, or 15, let's
    be generous, 15")."""
    # ("30 seconds, I mean forty": the number that replaces one in digits, in digits)
    text = _WORDS_AFTER_TAKE_BACK_RE.sub(lambda m: f"{m.group(1)}{NUMBER_WORDS[m.group(2).lower()]:g}", text)
    text = _WORDS_BEFORE_TAKE_BACK_RE.sub(lambda m: f"{NUMBER_WORDS[m.group(1).lower()]:g}{m.group(2)}", text)     # "ten, no, 12 s"
    text = _ONE_UNIT_TAKEN_BACK_RE.sub(r"1 \1", text)      # "in under a minute, scratch that, 40 seconds"
    for _ in range(3):
        text = _NUMBER_CORRECTED_RE.sub(_corrected_number, text)
    return _NUMBER_CORRECTED_AFTER_WORDS_RE.sub(lambda m: f"{m.group(4)}{m.group(5) or m.group(2) or ''}{m.group(3)}", text)


_WORDS_AFTER_TAKE_BACK_RE = re.compile(r"(\d(?:" + _UNIT_WORD + r")?\s*(?:,|\.{1,3}|-+|[\u2014\u2013])\s*(?:" + _TAKE_BACK +
                                       r"\s*[,:]?\s*)+)(" + "|".join(sorted(NUMBER_WORDS, key=len, reverse=True)) + r")\b",
                                       re.IGNORECASE)


_WORDS_BEFORE_TAKE_BACK_RE = re.compile(r"\b(" + "|".join(sorted(NUMBER_WORDS, key=len, reverse=True)) + r")(\s*(?:,|\.{1,3}|-+|[\u2014\u2013])"
                                        r"\s*(?:" + _TAKE_BACK + r"\s*[,:]?\s*)+\d)", re.IGNORECASE)


_ONE_UNIT_TAKEN_BACK_RE = re.compile(r"\b(?:a|an|one) (second|minute|met(?:er|re)|centimet(?:er|re)|foot|inch)\b(?=\s*(?:,|\.{1,3}|-+|[\u2014\u2013])\s*"
                                     r"(?:" + _TAKE_BACK + r")\s*[,:]?\s*\d)", re.IGNORECASE)


def _corrected_number(m: re.Match) -> str:
    unit = m.group(5) or m.group(2) or ""
    return f"{m.group(4)}{unit}{m.group(3) or ''}"


_BOUNDARY = r"(?:[,.;!?\u2014\u2026]|\.{3}|\s-+\s)"
# a destination or a side said again in its place: "on the left, no wait, the right half", "30 cm to
# the left, I mean to the right", "on the pad, actually no, the left half"
_PLACE = r"(?:the\s+)?(?:(?:left|right|front|back)(?:[ -]hand)?(?:\s+(?:half|side))?|pad|cupboard|target)"
_PLACE_CORRECTED_RE = re.compile(r"\b(" + _PLACE + r")\b([^,.;!?\n]{0,30}?)\s*" + _BOUNDARY + r"+\s*"
                                 r"(?:(?:no|wait|sorry|actually|oh|hmm|oops)[,!]?\s+)*(?:i mean|i meant|or rather|rather|make that|no|"
                                 r"wait|actually|sorry)[,!]?\s+(?:(?:to|on|in|into|onto)\s+)?(" + _PLACE + r")\b(?=\s*(?:[,.;!?]|$))",
                                 re.IGNORECASE)
# a verb said again in its place: "then drop it off, I mean place it, on the left half"
_MOTION_VERB = r"(?:drop|put|place|set|lay|toss|throw|fling|move|bring|take|carry|lift|push|slide|pose|deposit|plate)"
_VERB_CORRECTED_RE = re.compile(r"(?:(?<=^)|(?<=[,.;!?]))(\s*(?:then |and |just )?)" + _MOTION_VERB + r"\w* (?:it|the cube|the block)"
                                r"(?: \w+)?\s*,\s*(?:i mean|i meant|or rather|rather|sorry|no wait|wait|no)\s*,?\s*"
                                r"(?=" + _MOTION_VERB + r"\w*\b)", re.IGNORECASE)
# a clause withdrawn: "keep it under 20 cm, scratch that", "drop the tilt rule. Actually, no, leave it"
_WITHDRAWN_RE = re.compile(r"([^,.;!?\n\u2014\u2026]*?)" + _BOUNDARY + r"+\s*(?:no,?\s+)?(?:actually,?\s+)?"
                           r"(?:scratch that|strike that|belay that(?! last)|never ?mind(?: that)?|forget (?:that|i said that)|ignore that|"
                           r"cancel that|disregard that|delete that|take that back|actually,? no|no,? actually|no,? no,? no)"
                           r"(?:\s+(?:part|bit|one|last (?:bit|part)))?\s*(?:" + _BOUNDARY + r"+|$|\s+(?=[a-z]))", re.IGNORECASE)
# "don't toss it... actually tossing is fine": the clause after *actually* says again what the one
# before was about, and replaces it
_TOPICS = (r"toss|throw|fling|flick|lob", r"speed|fast|slow|quick|m/s", r"tilt|upright|lean|level|flat", r"high|height|lift|low",
           r"seconds?|minutes?|time|deadline|quick", r"gripper|claw|hand", r"cupboard|pad|left|right|front|back")
_ACTUALLY_RE = re.compile(r"([^,.;!?\n\u2014\u2026]+?)\s*" + _BOUNDARY + r"+\s*actually,?\s+(?!no\b|\d)([^,.;!?\n]+)", re.IGNORECASE)


def _actually_replaces(m: re.Match) -> str:
    before, after = m.group(1), m.group(2)
    place = r"\b(?:pad|cupboard|half|side|left|right|front|back)\b"
    if re.match(r"(?:make|let'?s|say|go with)\b", after, re.IGNORECASE) or \
            re.search(place, before, re.IGNORECASE) and not re.search(place, after, re.IGNORECASE):
        return m.group(0)       # ("put it on the pad within a minute. Actually make it two": a number's change)
    shared = any(re.search(r"\b(?:" + t + r")", before, re.IGNORECASE) and re.search(r"\b(?:" + t + r")", after, re.IGNORECASE)
                 for t in _TOPICS)
    return f" {after}" if shared else m.group(0)


def _place_replaced(m: re.Match) -> str:
    return f"{m.group(3)}{m.group(2)}"


_ALL_TAKEN_BACK_RE = re.compile(r"\b(?:scratch|forget|ignore|disregard|cancel|drop|strike) (?:all (?:of )?(?:that|this|the above|of it)|"
                                r"everything(?: (?:i (?:just )?said|above|before|so far))?)\b|\b(?:let'?s |let me )?start (?:over|again)\b",
                                re.IGNORECASE)


def clauses_taken_back(text: str, feedback: bool = False) -> str:
    """``text`` with each place, verb and clause the speaker took back replaced by what they said
    instead, or gone when they said nothing instead (numbers: :func:`numbers_taken_back`). In
    ``feedback`` a withdrawn clause stays, its marker said as one clause ("actually no"): the
    intent editor takes back what that clause asked, and keeps what the clause after it keeps."""
    text = _PLACE_CORRECTED_RE.sub(_place_replaced, text)
    text = _VERB_CORRECTED_RE.sub(r"\1", text)
    if feedback:
        # (a marker that opens a sentence takes back the sentence before: "drop the tilt rule. Actually, no, leave it")
        text = re.sub(r"(?<!\.)[.!?](?!\.)\s+(actually,?\s+no|scratch that|never ?mind)\b", r", \1", text, flags=re.IGNORECASE)
        return re.sub(r"\bactually,\s+no\b", "actually no", text, flags=re.IGNORECASE)
    # "put it on the pad and go slow. actually scratch all that, just toss it": only what follows counts
    restarts = list(_ALL_TAKEN_BACK_RE.finditer(text))
    if restarts and text[restarts[-1].end():].strip(" ,.;:!-"):
        text = re.sub(r"^[\s,.;:!-]*(?:just\s+)?", "", text[restarts[-1].end():])
    text = _ACTUALLY_RE.sub(_actually_replaces, text)
    for _ in range(3):
        m = _WITHDRAWN_RE.search(text)
        if not m:
            break
        # (what is withdrawn is the clause before the marker, from its "and" or "but" on: "put it on the
        # pad and keep it below 15 cm, scratch that" keeps the pad)
        joins = list(re.finditer(r"\s(?:and|but|then|plus)\s", m.group(1)))
        start = m.start(1) + joins[-1].start() if joins else m.start()
        text = text[:start] + " " + text[m.end():]
    return re.sub(r"[ \t]{2,}", " ", text).strip()


# -- a written chat's self-edits: "~~20 cm~~ 15 cm", "s/20/15/", "*back half", "edit: make that 30 s",
# "typo: 10 degrees not 100", "(ignore the lift part)", "wait I meant the right half not left"
_STRUCK_RE = re.compile(r"~~([^~\n]+?)~~[ \t]*")
_SED_RE = re.compile(r"(?:^|(?<=\s))s/([^/\n]+)/([^/\n]*)/g?(?=\s|$)[ \t]*([^\n]*)", re.MULTILINE)
_STAR_RE = re.compile(r"(?:^|(?<=[.!?:]\s)|(?<=\n))[ \t]*\*([\w][^\n*.;]*?)\s*(?=$|[\n.;])", re.MULTILINE)
_EDIT_LABEL_RE = re.compile(r"(?:^|(?<=[.!?]\s)|(?<=\n))[ \t]*(?:edit|typo|correction|update|fix|eta)\s*:\s*", re.IGNORECASE | re.MULTILINE)
_NOT_B_RE = re.compile(r"^(?:i meant\s+|i mean\s+)?(.+?),?\s+not\s+(?:the\s+)?([\w. ]+?)\W*$", re.IGNORECASE)
# (the words after a comma go with the edit only inside its brackets: "(ignore the lift part, it's fine)";
# "forget the cupboard thing, just don't go past 25 cm" keeps what follows)
_IGNORE_PART_RE = re.compile(r"(\()?\s*(?:please\s+)?(?:ignore|disregard|skip|forget|drop)\s+the\s+(.+?)\s+(?:part|bit|one|thing|clause)\b"
                             r"(?(1)(?:\s*,[^)\n]*)?\s*\)?)", re.IGNORECASE)
_MEANT_RE = re.compile(r"(?:^|(?<=\n)|(?<=[.!?]\s))[ \t]*(?:wait,?\s+|oh,?\s+|oops,?\s+|sorry,?\s+)*i meant\s+([^\n]+)", re.IGNORECASE | re.MULTILINE)
_NUMBER_UNIT_RE = re.compile(r"(?<![\w.])(\d+(?:\.\d+)?)\s*(" + _UNIT_WORD.strip(r"\s*") + r")?")
_CLAUSE_SPLIT_RE = re.compile(r"[,;\n]|(?<=[.!?])\s")
_VERB_LEAD_RE = re.compile(r"^\s*(?:" + _MOTION_VERB + r"|keep|stay|finish|go)\w*\b", re.IGNORECASE)


def unit_kind(unit: str | None) -> str | None:
    """The quantity a unit measures: "speed", "angle", "time" or "dist" (None for no unit)."""
    if not unit:
        return None
    u = unit.strip().lower()
    if re.search(r"/|second$|\bsec$|mps", u) and re.search(r"m|met|inch|ft|feet", u):
        return "speed"
    if u.startswith(("deg", "°", "rad")):
        return "angle"
    return "time" if u.startswith(("s", "min")) else "dist"


def _replace_last_before(text: str, end: int, old: str, new: str) -> str | None:
    """``text`` with the last whole-word ``old`` before ``end`` replaced by ``new``; None if there is none."""
    hits = list(re.finditer(r"(?<![\w.])" + re.escape(old) + r"(?![\w])", text[:end], re.IGNORECASE))
    if not hits:
        return None
    m = hits[-1]
    return text[:m.start()] + new + text[m.end():]


def _number_corrected(before: str, said: str) -> str | None:
    """``before`` with its last number of the kind ``said`` measures ("30 s": a time) set to ``said``."""
    m = _NUMBER_UNIT_RE.search(said)
    if not m:
        return None
    kind = unit_kind(m.group(2))
    for old in reversed(list(_NUMBER_UNIT_RE.finditer(before))):
        if kind is None or unit_kind(old.group(2)) == kind:
            unit = m.group(2) or old.group(2) or ""
            return before[:old.start()] + f"{m.group(1)} {unit}".strip() + before[old.end():]
    return None


def _last_place_replaced(before: str, new: str, old: str | None = None) -> str | None:
    """``before`` with its last place of the kind ``new`` is (a half, or the pad or cupboard), or the
    last that says ``old``, replaced by ``new``."""
    half = re.search(r"\b(?:left|right|front|back)\b", new, re.IGNORECASE) is not None
    places = [m for m in re.finditer(r"\b" + _PLACE + r"\b", before, re.IGNORECASE)
              if (re.search(r"\b" + re.escape(old) + r"\b", m.group(0), re.IGNORECASE) if old else
                  (re.search(r"\b(?:left|right|front|back)\b", m.group(0), re.IGNORECASE) is not None) == half)]
    if not places:
        return None
    m = places[-1]
    said = new.strip() if re.match(r"the\b", new.strip(), re.IGNORECASE) or not re.match(r"the\b", m.group(0), re.IGNORECASE) \
        else "the " + new.strip()
    return before[:m.start()] + said + before[m.end():]


def _place_or_word_replaced(before: str, new: str) -> str | None:
    """``before`` with the place or the near-spelled word that ``new`` corrects replaced by it."""
    if re.fullmatch(_PLACE, new.strip(), re.IGNORECASE) and (placed := _last_place_replaced(before, new)) is not None:
        return placed
    if _NUMBER_UNIT_RE.match(new.strip()):
        return _number_corrected(before, new)
    if " " not in new.strip():
        words = re.findall(r"[A-Za-z]+", before)
        close = difflib.get_close_matches(new.strip().lower(), [w.lower() for w in words], n=1, cutoff=0.6)
        if close:
            return _replace_last_before(before, len(before), close[0], new.strip())
    return None


def _clause_removed(text: str, end: int, phrase: str) -> str | None:
    """``text`` with the last clause before ``end`` that says ``phrase`` (or its first word) taken out."""
    spans, start = [], 0
    for m in _CLAUSE_SPLIT_RE.finditer(text[:end]):
        spans.append((start, m.start()))
        start = m.end()
    spans.append((start, end))
    for words in (phrase, phrase.split()[0]):
        for a, b in reversed(spans):
            if re.search(r"\b" + re.escape(words) + r"\b", text[a:b], re.IGNORECASE):
                return text[:a] + text[b:]
    return None


def chat_edits_applied(text: str) -> str:
    """``text`` with a written chat's self-edits carried out on what was typed before them; an edit
    that finds nothing to change before it is left as it was said (in feedback it edits the intent)."""
    # ("give it 20 seconds -- actually ignore that": a dash before a take-back is a pause, not a code comment)
    text = re.sub(r"\s+(?:-{2,}|\u2014|\u2013)\s+(?=(?:actually|no|wait|scratch|never ?mind|ignore|forget|disregard)\b)", ", ", text,
                  flags=re.IGNORECASE)
    if "~~" in text:
        for m in reversed(list(_STRUCK_RE.finditer(text))):
            struck, rest = m.group(1).strip(), text[m.end():]
            head = _NUMBER_UNIT_RE.match(rest) if _NUMBER_UNIT_RE.fullmatch(struck) else None
            earlier = _replace_last_before(text, m.start(), struck, head.group(0).strip() if head else "")
            if earlier is not None:         # "within 2 cm ... wait, ~~2 cm~~ 5 cm is fine": the earlier 2 cm is 5 cm
                # (the correcting clause goes with its lead: "wait, ... is fine")
                shift = len(earlier) - len(text)
                end = m.end() + (head.end() if head else 0)
                end += len(re.match(r"[^,.;\n]*", text[end:]).group(0))
                lead = re.search(r"(?:(?:wait|oh|oops|sorry|no|actually)\W*)*$", text[:m.start()], re.IGNORECASE)
                text = earlier[:lead.start() + shift] + earlier[end + shift:]
            else:                           # "keep it under ~~20 cm~~ 15 cm": struck where it stands
                text = text[:m.start()] + text[m.end():]
    for m in reversed(list(_SED_RE.finditer(text))):
        changed = _replace_last_before(text, m.start(), m.group(1), m.group(2))
        if changed is not None:
            text = changed[:m.start() - len(text) + len(changed)] + changed[m.end() - len(text) + len(changed):]
        else:                               # (feedback: "s/15 seconds/10 seconds/" edits the intent's words)
            what = re.sub(r"^(?:for|on|in|of)\s+", "", m.group(3).strip())
            said = f"{what}: {m.group(2)}" if what else f"{m.group(2)} instead of {m.group(1)}"
            text = text[:m.start()] + said + text[m.end():]
    for m in reversed(list(_IGNORE_PART_RE.finditer(text))):
        removed = _clause_removed(text, m.start(), m.group(2))
        if removed is not None:
            text = removed[:m.start() - len(text) + len(removed)] + removed[m.end() - len(text) + len(removed):]
    for m in reversed(list(_MEANT_RE.finditer(text))):
        said = m.group(1).strip()
        if (nb := _NOT_B_RE.match(said)) and m.start() > 0:
            new, old = nb.group(1), nb.group(2).strip()
            if _VERB_LEAD_RE.match(new):     # "I meant toss it into the cupboard, not the pad": the clause that said it
                removed = _clause_removed(text, m.start(), old)
                if removed is not None:
                    text = removed[:m.start() - len(text) + len(removed)] + new + removed[m.end() - len(text) + len(removed):]
                    continue
            changed = _last_place_replaced(text[:m.start()], new, old) if re.fullmatch(_PLACE, new, re.IGNORECASE) else None
            changed = changed + text[m.start():] if changed is not None else _replace_last_before(text, m.start(), old, new)
            if changed is not None:
                text = changed[:m.start() - len(text) + len(changed)] + changed[m.end() - len(text) + len(changed):]
    for m in reversed(list(_EDIT_LABEL_RE.finditer(text))):
        before, rest = text[:m.start()], text[m.end():]
        line, tail = (rest.split("\n", 1) + [""])[:2]
        said = re.sub(r"^(?:no,?\s*|make (?:that|it)\s*|\*)", "", line.strip(), flags=re.IGNORECASE)
        changed = None
        if (nb := _NOT_B_RE.match(said)) and before:
            new, old = nb.group(1), nb.group(2)
            if re.fullmatch(r"[a-z]+", old.strip(), re.IGNORECASE) and (n := _NUMBER_UNIT_RE.match(new)):
                changed = _replace_last_before(before, len(before), f"{n.group(1)} {old.strip()}", new.strip())
            elif re.fullmatch(r"\d+(?:\.\d+)?", old.strip()) and (n := _NUMBER_UNIT_RE.fullmatch(new.strip())) and n.group(2):
                # "typo: 10 degrees not 100": the 100 said with its unit
                changed = _number_corrected(before, new) if re.search(r"(?<![\w.])" + re.escape(old.strip()) + r"(?![\w.])", before) else None
            else:
                changed = _replace_last_before(before, len(before), old.strip(), new.strip())
        elif _NUMBER_UNIT_RE.fullmatch(said) and before:
            changed = _number_corrected(before, said)
        text = (changed + "\n" + tail) if changed is not None else before + rest
    for m in reversed(list(_STAR_RE.finditer(text))):
        changed = _place_or_word_replaced(text[:m.start()], m.group(1))
        if changed is not None:
            text = changed + text[m.end():]
    return text.strip()
