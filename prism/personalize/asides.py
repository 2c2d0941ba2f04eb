"""What is said beside a request about something else: facts of the room and the setup ("the cupboard
door sticks a bit", "the grading camera sits on the right", "there's a fragile sensor inside the
cupboard", "it's a 5 cm cube"), and asides in brackets that give one ("(we had a wrist collision last
week)", "[the cube has a sensor glued on top]"). Such a fact's words (a side, a number, the cupboard)
ask for nothing, so the reader neither reads them as a request nor reports them as not understood.

A fact is told by its form, not its words: a subject that is not one of the task's things or
quantities (:data:`OWN_SUBJECT_WORDS`) and a verb of state in the present with no modal before it;
or "there is a ...", "it's a ...", "we're testing ...", "X has a ...". A predicate that judges ("is
fine", "is off limits") or a specification's passive ("is logged") makes it a rule. The same holds
for a purpose said inside a request's sentence ("so it clears the 5 cm ruler"), whose numbers are
not the request's, and for a story of an earlier run told in an instruction.
"""
from __future__ import annotations

import functools
import re

from prism.personalize.lexicon import ANECDOTE_RE, BECAUSE_RE, FACT_OF_OTHER_RE, OWN_SUBJECT_WORDS, REASON_WORDS, SPEC_PASSIVE

_OWN_WORD_RE = re.compile(r"(?:" + OWN_SUBJECT_WORDS + r")s?")
_DETERMINER_RE = re.compile(r"^\W*(?:(?:and|but|also|so|plus)\W+)?(?:the|our|my|your|a|an|some|this|that|its|their) ")
_PREPOSITIONS = frozenset("on in at of near by under above behind beside inside outside over along next to from for with".split())
_ADVERBS = frozenset("only just also always usually still often already normally sometimes really".split())
_ALLOWED = r"fine|ok|okay|allowed|permitted|acceptable|forbidden|off[- ]limits|out of bounds|banned|prohibited|required|mandatory"
# what makes a clause a rule whatever its subject: a modal, a wish, a judgement, a specification's passive
_RULE_RE = re.compile(r"\b(?:must|mustn'?t|should|shouldn'?t|shall|needs? to|has to|have to|ought|wants?|make sure|ensure|"
                      r"don'?t|do not|is to|are to|(?:is|are|'s|'re) (?:(?:not|never|always) )?(?:" + _ALLOWED + r"|important|"
                      r"critical|essential|optional|irrelevant|needed|necessary|unnecessary|preferred|a must|key|the (?:goal|target|"
                      r"destination|aim)|where|what)|(?:was|were) to)\b|" + SPEC_PASSIVE)
# a judgement of what is allowed makes any subject's clause a rule, the short forms of FACT_OF_OTHER_RE
# included: "the cupboard is off limits" (not "the throw rule is not needed", which those forms read as a fact)
_JUDGED_RE = re.compile(r"\b(?:is|are|'s|'re) (?:(?:not|never|always|strictly) )?(?:" + _ALLOWED + r"|a no[- ]go(?: zone| area)?)\b")
# "there's a fragile sensor inside the cupboard" (not "there's no ...", "there is to be ...")
_EXISTENTIAL_RE = re.compile(r"^\W*(?:(?:and|but|also|so|note|fyi)\W+)?there(?:'s| is| are|'re) "
                             r"(?:a|an|some|one|two|several|many|lots|plenty|\d+)\b")
# "it's a 5 cm cube", "this is an instrumented cube" (not "it's a toss", "this is a timed task")
_WHAT_IT_IS_RE = re.compile(r"^\W*(?:(?:and|but|also|so)\W+)?(?:it|this)(?:'s| is) (?:just |only )?an? "
                            r"(?!(?:\w+ )?(?:toss|throw|placement|place|drop|task|job|challenge|test|race|run|trial|request)\b)")
# "we're testing how throws cope", "I'm standing opposite the robot" (not "we're aiming for 10 s")
_WHAT_WE_DO_RE = re.compile(r"^\W*(?:(?:and|but|also|so)\W+)?(?:we'?re|we are|i'?m|i am) (?!(?:asking|requesting|hoping|wanting|"
                            r"expecting|looking|going|trying|aiming|planning|counting|putting|placing|tossing|throwing|moving|"
                            r"lifting|carrying|dropping|setting|bringing|taking|getting|doing)\b)[a-z]+ing\b")
# the task's own possession: "the cube has a sensor glued on top" (not "has a 10 degree limit")
_HAS_A_RE = re.compile(r"^\W*(?:(?:and|but|also|so)\W+)?(?:(?:the|our|this|its) (?:\w+ ){0,2}|we |i |they |(?!(?:it|you)\b)[a-z]+ )"
                       r"(?:has|have|'ve got|have got) (?:a|an|some|two|three|four|several|her|his|their)\b"
                       r"(?!(?: [\w-]+){0,3} (?:limit|cap|maximum|minimum|tolerance|deadline|budget|bound)s?\b)")


# the verbs of where a thing is and what it is like ("sits", "runs along", "sticks", "weighs"); a verb
# of doing with another subject is a specification's requirement ("the logo faces the client")
_STATE_VERBS = frozenset("is are has have sit stand lie hang run rest lean stick open close jam rattle wobble see weigh "
                         "contain cover block overlook belong measure cost look seem".split())


@functools.lru_cache(maxsize=4096)
def _present_verb(word: str) -> bool:
    """Whether ``word`` is a stative verb's third person present ("sits", "sticks", "is", "has")."""
    if word in ("is", "are", "has", "have"):
        return True
    if not word.endswith("s"):
        return False
    try:
        from lemminflect import getAllLemmas, getInflection
    except ImportError:
        return False
    return any(word in getInflection(lemma, tag="VBZ") for lemma in getAllLemmas(word).get("VERB", ())
               if lemma != word and lemma in _STATE_VERBS)


def fact_of_other(norm: str, feedback: bool = False) -> bool:
    """Whether the (normalized) clause states a fact about something other than the task. (In
    feedback, a sentence in the present is mostly what the person saw: "the ban on throwing is
    broken"; there only the short forms of :data:`FACT_OF_OTHER_RE` count.)"""
    if _JUDGED_RE.search(norm) or re.search(r"\b(?:is|are|'s) (?:simply |just )?to [a-z]", norm):    # "the task is to put it ..."
        return False
    return bool(FACT_OF_OTHER_RE.match(norm)) or not feedback and _states_a_fact(norm)


def _states_a_fact(norm: str) -> bool:
    if _RULE_RE.search(norm):
        return False
    if _EXISTENTIAL_RE.match(norm) or _WHAT_IT_IS_RE.match(norm) or _WHAT_WE_DO_RE.match(norm) or _HAS_A_RE.match(norm):
        return True
    m = _DETERMINER_RE.match(norm)
    if not m:
        return False
    words = re.findall(r"[a-z][a-z'-]*|\d+(?:\.\d+)?", norm[m.end():])
    subject, in_phrase = [], False
    for i, w in enumerate(words[:8]):
        if subject and w in _ADVERBS:
            continue
        if subject and _present_verb(w):
            # a gerund alone is an activity ("tilting is allowed"), two words a thing ("the grading camera")
            return not (len(subject) == 1 and subject[0].endswith("ing"))
        if w in _PREPOSITIONS and subject:
            in_phrase = True
            continue
        if not in_phrase:
            if _OWN_WORD_RE.fullmatch(w) or w[0].isdigit():
                return False
            subject.append(w)
    return False


# a fact's second half, with the fact's subject: "(it's a 5 cm cube) and weighs about 60 grams",
# "(the door sticks) and only opens about 20 cm", "(the camera sits on the right), about 1.5 m away"
_HOW_FAR_RE = re.compile(r"^\W*(?:and\W+)?(?:about|around|roughly|approximately|some|nearly|almost|maybe|only|just)?\s*"
                         r"\d[\d.]*\s*[a-z]+ (?:away|off|from|wide|long|tall|high|deep|thick|across|apart)\b")


def continues_fact(norm: str) -> bool:
    """Whether a clause with no subject of its own goes on with the fact said before it."""
    if _RULE_RE.search(norm) or _HOW_FAR_RE.match(norm):
        return not _RULE_RE.search(norm)
    words = [w for w in re.findall(r"[a-z][a-z'-]*", norm) if w not in _ADVERBS and w != "and"]
    return bool(words) and _present_verb(words[0])


# a purpose or reason said after a request, inside its sentence: "lift it at least 10 cm so it clears
# the 5 cm ruler", "within 15 seconds so the next group, who start in 5 minutes, aren't kept waiting",
# "upright within 5 degrees because the sensor inside it is fragile"; it runs to the sentence's end or
# to the next request ("..., then place it", "..., but keep it below 20 cm")
_PURPOSE_TAIL_RE = re.compile(r"(,?\s+)(?:so (?:that )?(?:it|its|the|a|an|nobody|no one|we|they|i|you|our|my|people|everyone|anyone)\b"
                              r"(?!\s+(?:\w+\s+)?(?:never|doesn'?t|won'?t|can'?t|isn'?t|does not|will not|cannot|stays? (?:below|under|above|within)))"
                              r"|(?:because|since) (?:the|its|it|our|my|a|an|we|they|there)\b)"
                              r"((?:(?!,\s*(?:and|but|then|also|plus|while|keep|put|place|set|toss|throw|lift|move|stay|don'?t|never|finish)\b)(?:[^.;!?\n]|\.(?=\d)))*)",
                              re.IGNORECASE)
_NUMBER_RE = re.compile(r"\d")


def purposes_removed(text: str, feedback: bool = False) -> str:
    """``text`` without the purposes and reasons said inside a request's sentence whose numbers are
    not the request's: the request before it said its own number, or the purpose has none, and it
    asks nothing itself. (Feedback's reasons often hold the change: "so the deadline can come down
    to 8 s"; they stay.)"""
    if feedback:
        return text
    def drop(m: re.Match) -> str:
        before = text[max(0, text.rfind(".", 0, m.start()) + 1, text.rfind(";", 0, m.start()) + 1):m.start()]
        if _NUMBER_RE.search(m.group(2)) and not _NUMBER_RE.search(before) or _RULE_RE.search(m.group(2)) \
                or re.search(r"\b(?:can|could|may|will|won'?t)\b", m.group(2), re.IGNORECASE):
            return m.group(0)       # ("set it down gently so it lands at under 5 cm/s", "so it mustn't go above 10 cm": asked for)
        return ""
    return _PURPOSE_TAIL_RE.sub(drop, text)


# an aside in brackets: "(we had a wrist collision last week)", "[so it clears the pad edge]"
_BRACKETED_RE = re.compile(r"\s*(?:\(([^()\n]{3,160})\)|\[([^\[\]\n]{3,160})\])")
_PAST_ASIDE_RE = re.compile(r"^\W*(?:we|i|it|they|someone|the \w+(?: \w+)?) (?:had|was|were|did|got|broke|hit|dropped|"
                            r"crashed|knocked|used to|\w+ed)\b")
_REASON_ASIDE_RE = re.compile(r"^\W*(?:" + REASON_WORDS + r"|so (?:it|that|the)|to (?:avoid|protect|keep|clear|spare|save)|for (?:the|a|our))\b")


def bracketed_context_removed(text: str) -> str:
    """``text`` without the asides in brackets that state a fact, say what happened or give a reason;
    an aside that asks ("(within 10 degrees)", "(no throwing!)") stays."""
    def drop(m: re.Match) -> str:
        inner = (m.group(1) or m.group(2)).strip().lower()
        if _NUMBER_RE.search(inner):     # ("(the inclination maximum is 8 degrees)": a number of the task's, kept)
            return m.group(0)
        if _states_a_fact(inner) or _PAST_ASIDE_RE.match(inner) or _REASON_ASIDE_RE.match(inner):
            return ""
        return m.group(0)
    return _BRACKETED_RE.sub(drop, text)


# A report of an earlier run, a sentence of its own: an incident's label ("INC-4471:", "Bug #902.",
# "Post-mortem:") or a time before this one ("last run", "the previous attempt", "yesterday"), then
# what happened, in the past, asking nothing. Its numbers and sides are what went wrong, not bounds.
_REPORT_LABEL_RE = re.compile(r"^\W*(?:inc(?:ident)?(?:[- ]?#?\d+)?(?: report)?|bug(?:\s*#?\s*\d+)?|ticket(?:\s*#?\s*\d+)?|"
                              r"issue(?:\s*#?\s*\d+)?|post-?mortem|near[- ]miss(?: report)?|event log|observed|observations?|"
                              r"what happened|root cause|symptoms?|problem|findings?)\b\s*(?:[:.\-–—]+\s*|$)", re.IGNORECASE)
# who was there: "Attendees: Priya (ops), Tom (safety)."
_ATTENDEES_RE = re.compile(r"^\W*(?:attendees|present|participants|invited|cc)\s*:", re.IGNORECASE)
_EARLIER_RE = re.compile(r"\b(?:(?:the |our |a |in the |on the |during the )?(?:last|previous|prior|earlier|first|old) (?:run|time|shift|"
                         r"attempt|trial|episode|round|go|try|session|test|placement|toss|week|night|month|quarter|year)s?|yesterday(?:'s)?|"
                         r"earlier today|this morning|the other day)\b", re.IGNORECASE)
_PAST_VERB_RE = re.compile(r"\b(?:was|were|had|did|took|went|came|hit|knocked|swung|ran|fell|flew|broke|threw|got|left|"
                           r"made|slid|let|kept|drove|spun|caught|struck|stuck|tore|wore|bent|lost|(?!(?:speed|need|feed|seed|"
                           r"shed|embed|proceed|exceed|succeed)\b)[a-z]{2,}ed)\b", re.IGNORECASE)
# a modal and an imperative: what makes a sentence a command whatever else it holds
_MODAL = r"must(?:n'?t)?|should(?:n'?t)?|shall|needs? to|has to|have to|please|make sure|ensure|don'?t|do not"
_IMPERATIVE = r"keep|put|place|toss|throw|lift|carry|set|move|stay|finish|get|bring|drop"
# what turns a sentence into a request whatever its tense: a modal, a time from now on, a bound's
# words, an imperative
_ASKS_RE = re.compile(r"\b(?:" + _MODAL + r"|can'?t|cannot|never|now|this (?:run|time)|going forward|from now on|next (?:run|time)|"
                      r"required|i want|we want|got to|gotta|no [a-z]+ing|"
                      r"nothing (?:past|beyond|over|above|more)|no (?:more|further|higher|faster|closer) than|at (?:most|least)|"
                      r"(?:under|below|within) (?:about |around )?\d|max(?:imum)?|min(?:imum)?|or (?:less|more)|tops)\b|"
                      r"(?:^|[,;:]\s*(?:and |then )?)\W*(?:" + _IMPERATIVE + r"|do|go|make|let)\b", re.IGNORECASE)
# a command whatever else the sentence holds: a modal or an imperative (not a bound's words alone)
_COMMANDS_RE = re.compile(r"\b(?:" + _MODAL + r")\b|(?:^|[,;:]\s*(?:and |then |so )?)\W*(?:" + _IMPERATIVE + r"|use|give)\b",
                          re.IGNORECASE)
_SENTENCE_END_RE = re.compile(r"((?<=[.!?;])\s+|(?<=[.!?;][\"”'’])\s+|\n+)")


def sentences_edited(text: str, edit) -> str:
    """``text`` with each sentence (ended by . ! ? ; or a line break) replaced by ``edit(sentence)``,
    dropped where that is None; the sentences kept keep their own separators."""
    parts = _SENTENCE_END_RE.split(text)
    out = []
    for i in range(0, len(parts), 2):
        new = edit(parts[i])
        if new is not None:
            out.append(new + (parts[i + 1] if i + 1 < len(parts) else ""))
    return "".join(out).rstrip()


def _told_of_another(sentence: str) -> bool:
    """Whether the sentence's subject is someone or something else and its verb is in the past: "our
    lab lost 3 samples at 45 degrees", "the risk assessment assumed 2 m/s"."""
    m = re.match(r"\W*(?:(?:and|but|so)\W+)?(?:our|my|the|a|an|their|his|her|this|that) ", sentence.lower())
    words = re.findall(r"[a-z][\w'-]*", sentence.lower()[m.end():])[:5] if m else []
    for k in range(1, len(words)):
        word = re.sub(r"'s$", "", words[k - 1])
        if _OWN_WORD_RE.fullmatch(word) or word in _PREPOSITIONS or word in ("to", "the", "a", "an") or word != words[k - 1]:
            return False        # ("the cube's headed for ...", "the cube's going to the left half": the task's own)
        if _PAST_VERB_RE.fullmatch(words[k]):
            return True
    return False


# the number a report told, referred to by the request after it: "don't go faster than that", "in
# half the time", "half of that"
_REPORTED_NUMBER_RE = re.compile(r"(\d+(?:\.\d+)?)\s*(m/s|cm/s|mm/s|seconds?|secs?|s|minutes?|degrees?|deg|cm|mm|m)\b", re.IGNORECASE)
_REFERS_BACK_RE = re.compile(r"\b(?:(half|twice|double) (?:of )?(?:that|the time|that time|that much)|(?:than|to|at|under|below) that\b)",
                             re.IGNORECASE)


def _reference_filled(sentence: str, told: re.Match | None) -> str:
    if told is None:
        return sentence
    value, unit = float(told.group(1)), told.group(2)
    def fill(m: re.Match) -> str:
        factor = {"half": 0.5, "twice": 2.0, "double": 2.0}.get((m.group(1) or "").lower(), 1.0)
        if m.group(1):
            return f"{value * factor:g} {unit}"
        return m.group(0)[:-len("that")] + f"{value:g} {unit}"
    return _REFERS_BACK_RE.sub(fill, sentence, count=1)


# a request's own label: "Today:", "Final requirement:", "So the requirement is:", "Task for today:"
_REQUEST_LABEL_RE = re.compile(r"^\W*(?:so\s+)?(?:today|(?:the\s+)?(?:actual\s+|final\s+|real\s+)?requirements?(?:\s+is)?|"
                               r"(?:today'?s\s+)?task(?:\s+for\s+today|\s+from\s+me)?|action\s+items?|request|for\s+this\s+lesson|add|also)\s*:\s*",
                               re.IGNORECASE)


def past_reports_removed(text: str) -> str:
    """An instruction without its reports of earlier runs (see :data:`_REPORT_LABEL_RE`), a notebook's
    entries other than today's (:func:`notebook_entries_read`) and meeting minutes' attendees, and
    without the label before a request ("Ticket 118 - put it on the pad", "Requirement: ..."). The
    request right after a report may name its number ("Yesterday it took 50 s. Do it in half the
    time."): that number."""
    text = notebook_entries_read(text)
    if re.search(r"(?:today|requirements?|requirement is|task|tasks|items?|request|lesson|me|add|also)\s*:", text, re.IGNORECASE):
        text = sentences_edited(text, lambda sentence: _REQUEST_LABEL_RE.sub("", sentence))
    if not (_REPORT_LABEL_RE.search(text) or _EARLIER_RE.search(text) or _PAST_VERB_RE.search(text) or _ATTENDEES_RE.search(text)):
        return text
    told = told_of = None
    def edit(sentence: str) -> str | None:
        nonlocal told, told_of
        label = _REPORT_LABEL_RE.match(sentence)
        body = sentence[label.end():] if label else sentence
        if label and not body.strip(" .!?;:-") or _ATTENDEES_RE.match(sentence):
            return None             # "Bug #902.", "Attendees: ..."
        if (label or _EARLIER_RE.search(body) or _told_of_another(body)) and _PAST_VERB_RE.search(body) \
                and not _ASKS_RE.search(body):
            told = _REPORTED_NUMBER_RE.search(body)
            # ("the gripper drifted 35 degrees. Keep it to half of that": it is the gripper)
            told_of = re.search(r"\b(gripper|hand|wrist)\b", body, re.IGNORECASE) if not re.search(r"\b(?:cube|block)\b", body, re.IGNORECASE) else None
            return None
        if told and told_of and _REFERS_BACK_RE.search(body):
            body = re.sub(r"\bit\b", f"the {told_of.group(1).lower()}", body, count=1)
        body, told = _reference_filled(body, told), None
        return body                 # ("Ticket 118 - put it on the pad": the request alone)
    return sentences_edited(text, edit)


# A notebook's dated entries: "2024-03-11: ...", "Mon 4 Mar: ...", "12.02 run 3: ...", "5/2: ...",
# "17/08 - ...". Of two or more, the one marked today (or a request), else the last, is the request;
# the others tell what happened then.
_MONTH = r"(?:jan|feb|mar|apr|may|jun|jul|aug|sep|sept|oct|nov|dec)[a-z]*\.?"
_DATE_LABEL_RE = re.compile(r"^\W*(?:(?:mon|tue|wed|thu|fri|sat|sun)[a-z]*\.?,? )?(?:\d{4}-\d{1,2}-\d{1,2}|\d{1,2}[./]\d{1,2}(?:[./]\d{2,4})?|"
                            r"\d{1,2}(?:st|nd|rd|th)? " + _MONTH + r"(?: \d{4})?|" + _MONTH + r" \d{1,2}(?:st|nd|rd|th)?(?:,? \d{4})?)"
                            r"(?P<rest>(?: (?:run|entry|session|trial|attempt) \d+)?(?: ?\((?:today|now)\)| today| request| notes?)*)"
                            r"\s*(?:[:\-–—]\s*|(?=\s+(?:today|request)\b))|"
                            r"^\W*(?:today|yesterday|entry \d+|run log|log|day \d+)\b[^:.\n]{0,25}:\s*", re.IGNORECASE)


def notebook_entries_read(text: str) -> str:
    """The request of a notebook of dated entries (:data:`_DATE_LABEL_RE`), without the others and
    without its date; text with fewer than two dated entries is unchanged."""
    parts = _SENTENCE_END_RE.split(text)
    sentences, seps = parts[::2], parts[1::2] + [""]
    dated = [i for i, sentence in enumerate(sentences) if _DATE_LABEL_RE.match(sentence)]
    if len(dated) < 2:
        return text
    marked = [i for i in dated if re.search(r"\b(?:today|request|now)\b", _DATE_LABEL_RE.match(sentences[i]).group(0), re.IGNORECASE)]
    current = marked[-1] if marked else dated[-1]
    out = []
    for i, sentence in enumerate(sentences):
        entry = max((d for d in dated if d <= i), default=None)      # the entry this sentence belongs to
        if entry is not None and entry != current:
            continue
        if i == current:
            sentence = sentence[_DATE_LABEL_RE.match(sentence).end():]
        out.append(sentence + seps[i])
    return "".join(out).strip()


# An illustration: what would happen ("a 20 degree wobble, for instance, would fail the run", "if it
# went 1 m/s that would be too fast", "15 cm would hit it"). Its numbers show what the bound rules
# out; they are not one. A hedged request ("I would not object to a toss") has no example's marker.
_WOULD_RE = re.compile(r"\b(?:would|could|might)\b|\b(?:you|it|that|we|they)'d\b", re.IGNORECASE)
_EXAMPLE_RE = re.compile(r"\b(?:for example|for instance|e\.g\.|say,|imagine|suppose)|^\W*if\b[^.;]*\b(?:that|it|this|which)\s+"
                         r"(?:would|could|might)\b|^\W*(?:an? |at )?\d[^.;]{0,30}\b(?:would|could|might)\b", re.IGNORECASE)
# a lesson's what-if said without "would": "Suppose the hand moved at 0.5 m/s - too fast", "Consider
# tilt.", "Worked example: ..."; and a value judged as one not to use ("within 1 mm is unrealistic",
# "lifting to 40 cm is showing off", "a half-second deadline is impossible")
_WHAT_IF_RE = re.compile(r"^\W*(?:suppose|imagine|say,? (?:the|it|you)|consider|think (?:of|about)|compare|let'?s (?:think|consider)|"
                         r"worked example|units check|for (?:example|instance)|combining limits|"
                         r"at \d+(?:\.\d+)?\s*[a-z/]+,? (?:it|the cube|the arm|the hand|you)\b)", re.IGNORECASE)
_VALUE_JUDGED_RE = re.compile(r"\d[^,;.]{0,30}?\b(?:is|are|'s|would be)\s+(?:(?:just|simply|really|way|far|a bit) )?(?:sloppy|unrealistic|"
                              r"overcautious|over-cautious|risky|pointless|impossible|too (?:much|fast|slow|low|high|tight|strict|loose)|"
                              r"a lot|showing off|dangerous|overkill|excessive|unnecessary|a bump|silly)\b", re.IGNORECASE)
_WISH_RE = re.compile(r"\b(?:i|we)(?:'d| would) (?:like|love|prefer|want|rather|appreciate)\b|\b(?:could|would|can|will) you\b",
                      re.IGNORECASE)


# an aside said as one ("as an aside, ...", "for reference, ..."), and what usually happens
_ASIDE_LEAD_RE = re.compile(r"^\W*(?:as an aside|by the way|side ?note|for context|for reference|for what it'?s worth|"
                            r"just so you know|incidentally)\b|\b(?:usually|normally|typically|generally) (?:takes|needs|runs|goes|"
                            r"moves|lifts|finishes|does)\b", re.IGNORECASE)


# a question for information: "How close to the pad does it have to be by default?" (not "how about
# ...", "why not ...", "what if ...", which suggest, nor "how do I make it ...", which asks for it)
_INFO_QUESTION_RE = re.compile(r"^\W*(?:how|what|why|when|which|who|where)\b(?! about| not| if| (?:do|can|could|would|should|shall) "
                               r"(?:i|we|you)\b)[^?]*\?\s*$", re.IGNORECASE)


def illustrations_removed(text: str) -> str:
    """An instruction without the sentences that ask nothing of their own: a question for
    information, a lesson's what-if or a value judged unusable, an illustration with an example's
    marker, an aside said as one."""
    if not (_WOULD_RE.search(text) or _ASIDE_LEAD_RE.search(text) or "?" in text or _WHAT_IF_RE.search(text)
            or _VALUE_JUDGED_RE.search(text)):
        return text
    def edit(sentence: str) -> str | None:
        if _INFO_QUESTION_RE.match(sentence) and not _WISH_RE.search(sentence):
            return None
        judged = _VALUE_JUDGED_RE.search(sentence) and not re.search(r"\b(?:put|place|toss|throw|carry|lift|move|keep|set|let'?s|do|"
                                                                     r"make|go|give|use)\b", sentence, re.IGNORECASE)
        if (_WHAT_IF_RE.match(sentence) or judged) and not _COMMANDS_RE.search(sentence):
            return None
        illustrates = _WOULD_RE.search(sentence) and _EXAMPLE_RE.search(sentence) and not _WISH_RE.search(sentence)
        return None if (illustrates or _ASIDE_LEAD_RE.search(sentence)) and not _ASKS_RE.search(sentence) else sentence
    return sentences_edited(text, edit)


# Someone else's rule quoted: 'my supervisor said "no faster than 0.3 m/s"', 'the procedure says "...",
# 'our lab manual: "..."'. The quote is the request; who said it is not.
_QUOTED_RULE_RE = re.compile(r"(?:(?<=^)|(?<=[.!?;]\s)|(?<=\n))(?:[^\"“”.!?;\n]|\.(?=\d)){0,60}?(?:\b(?:said|says|told (?:me|us)|tells (?:me|us)|"
                             r"insists|insisted|wrote|writes|states|stated|reads|asks|asked|recommends|recommended|"
                             r"requires|required)\s*(?:that\s*)?:?|:)\s*[\"“]([^\"“”]{3,200})[\"”]\.?", re.IGNORECASE)


# whose rule or wish it is: "according to the spec sheet,", "per Kenji", "Priya wants it tossed", "Priya's rule is"
_SENTENCE_START = r"(?:(?<=^)|(?<=[.!?;:]\s)|(?<=\n))"
_ACCORDING_RE = re.compile(_SENTENCE_START + r"\W*[Aa]ccording to [^,\"“.;]{1,40},\s*|\bper [A-Z][a-z]+\b,?\s*")
_SOMEONES_WISH_RE = re.compile(_SENTENCE_START + r"(?:(?!(?:It|This|That|There|He|She|They|Everyone|Nobody|Everything|Nothing|"
                               r"What|Who|Which|Nothing|Safety|Speed|Time)\b)[A-Z][a-z]+|(?:[Mm]y|[Oo]ur) [a-z]+) (wants|would like|needs|asks for|prefers)\b")
_SOMEONES_RULE_RE = re.compile(_SENTENCE_START + r"(?:[A-Z][a-z]+'s|[Hh]is|[Hh]er|[Tt]heir) (rule|limit|preference|requirement) is\b")
# a rule said after whose it is, without quotes: "Our lab manager Ruth says keep the cube under 30 cm",
# "Sofia's rule says the cube never goes above 40 cm", "Kenji likes the gripper within 45 degrees"
_SAYS_RE = re.compile(r"(?:(?<=^)|(?<=[.!?;:]\s)|(?<=\n)|(?<=\band\s)|(?<=\bbut\s)|(?<=,\s))(?:(?:[Oo]ur|[Mm]y|[Tt]he|[A-Z][\w.]*'s|"
                      r"[A-Z][\w.]*) )(?:[\w.']+ ){0,4}?(?:says|said|insists|likes|prefers)(?: that)? (?=(?:keep|stay|never|don'?t|do not|"
                      r"put|place|toss|lift|carry|the (?:cube|gripper|arm|hand|speed|tilt|height) (?:must|should|has to|needs to|never|"
                      r"stays?|keeps?|within|under|below|at most|no more than|pointing)|it (?:must|should|has to|needs to))\b)"
                      r"(?![^.;!?]*\b(?:but|however|though|instead)\b)")
_SET_ASIDE_RE = re.compile(r"\b(?:ignore (?:it|that|them|this)|disregard (?:it|that|them|this)|(?:does ?n[o']t|do ?n[o']t) apply|"
                           r"is outdated|is out of date|no longer applies)\b", re.IGNORECASE)
_ATTRIBUTED_RE = re.compile(r"\b(?:says|said|rule|sheet|manual|checklist|procedure|instructions?)\b", re.IGNORECASE)
_WE = {"wants": "we want", "would like": "we would like", "needs": "we need", "asks for": "we ask for", "prefers": "we prefer"}


def quoted_rules_unwrapped(text: str) -> str:
    """``text`` with each quoted rule (:data:`_QUOTED_RULE_RE`) in place of its attribution, and
    with whose rule or wish it is said as the speaker's own."""
    # someone's rule set aside: 'the sheet says keep out of the right half, but that rule is for the other
    # cell, so ignore it'
    if _SET_ASIDE_RE.search(text):
        text = sentences_edited(text, lambda sentence: None if _SET_ASIDE_RE.search(sentence) and _ATTRIBUTED_RE.search(sentence)
                                 else sentence)
    if '"' in text or "“" in text:
        text = _QUOTED_RULE_RE.sub(lambda m: m.group(1).strip().rstrip(".") + ".", text)
    text = _ACCORDING_RE.sub("", text)
    text = _SAYS_RE.sub("", text)
    def wish(m: re.Match) -> str:
        who = m.group(0).split()[0].lower()
        # a name, not a task's word or a common noun ("Placement needs to be within 1 cm")
        if _OWN_WORD_RE.fullmatch(who) or re.search(r"(?:ment|tion|sion|ness|ity|ing|ance|ence|ure|al)$", who):
            return m.group(0)
        return _WE[m.group(1)]
    text = _SOMEONES_WISH_RE.sub(wish, text)
    return _SOMEONES_RULE_RE.sub(r"the \1 is", text)


# in an instruction, what happened before, told with its own subject: "several cubes went flying",
# "the last run knocked the pad" (a verb that is only a simple past: "placed" may be a specification's)
_STORY_RE = re.compile(r"^\W*(?:(?:and|but|so)\W+)?(?:\w+\s+){1,4}?(?:went|ran|flew|fell|broke|threw|knocked|crashed|slipped|tipped|rolled|"
                       r"ended up|came (?:off|loose|apart))\b(?!.*\b(?:less than|more than|under|within|at most|below|above|no more|over)\b)")


def asides_marked(clauses: list, feedback: bool) -> list:
    """The clauses with those that ask nothing of their own marked so, when another clause asks
    something: a reason given for what another clause asks ("lower the speed cap, because at 0.3 it
    rattles the table"), a fact about something else said beside it ("the deadline can be 25 s, the
    rig is slower than we thought") and the fact's second half, and in an instruction a story."""
    def aside(cl) -> bool:
        # ("the spec is in imperial: the max height should be 4 inches": what follows the colon asks)
        return bool(BECAUSE_RE.match(cl.norm) or (fact_of_other(cl.norm, feedback) and ":" not in cl.norm)
                    or not feedback and (ANECDOTE_RE.match(cl.norm) or _STORY_RE.match(cl.norm) and not _RULE_RE.search(cl.norm)
                                         and not re.match(r"\W*(?:it|the (?:cube|block|arm|gripper|robot|hand))\b", cl.norm)))
    if not any(cl.hits and not aside(cl) for cl in clauses):
        return clauses
    out = []
    for cl in clauses:
        # ("it's a 5 cm cube and weighs about 60 grams": the fact's own verb, no subject of its own)
        fact_goes_on = bool(out) and out[-1].filler and fact_of_other(out[-1].norm, feedback) and continues_fact(cl.norm)
        out.append(type(cl)(cl.text, cl.norm, filler=True) if aside(cl) or fact_goes_on else cl)
    return out
