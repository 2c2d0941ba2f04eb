"""Typos in an instruction: a word that is neither English nor in the reader's vocabulary, and one
edit (a letter dropped, added, changed, or two swapped) away from exactly one vocabulary word (or
from several the reader reads alike), is read as that word: *"cupbaord"* as *cupboard*, *"slowley"*
as *slowly*, *"teh"* as *the*. Of readings that differ (*"gentley"*: gentle, gently or gentler),
one at least twice as common in English as the next is taken; otherwise the word is left as it is
and reported as not understood.

The vocabulary is every word of :mod:`prism.personalize.lexicon`'s patterns and word lists, so a
word the reader learns is one it also recognises misspelt. English words are never changed
(*"closer"* stays itself though *closet* is one letter away): pyspellchecker's English word list
decides what is English; without it nothing is corrected. A three-letter word is corrected only by a
swap (*"teh"*), and a change other than a swap only to a word of five letters or more, so that short
words are not turned into other short words. A word of seven letters or more that no single edit
reaches may be two edits from one (*"cubbord"*).
"""
from __future__ import annotations

import functools
import re
import string

from prism.personalize import lexicon

WORD_RE = re.compile(r"[a-z]+(?:'[a-z]+)*")     # a contraction is one word ("wouldn't" is no typo of "would")


@functools.lru_cache(maxsize=1)
def _patterns() -> tuple[re.Pattern, ...]:
    found = [v for v in vars(lexicon).values() if isinstance(v, re.Pattern)] + list(lexicon.RX.values())
    return tuple(dict.fromkeys(found))


@functools.lru_cache(maxsize=1)
def vocabulary() -> frozenset[str]:
    """The words the reader's patterns and word lists are made of."""
    words = set(lexicon.STOPWORDS)
    for key in lexicon.NUMBER_WORDS:
        words.update(key.split())
    for p in _patterns():
        words.update(re.findall(r"[a-z]{3,}", re.sub(r"\\[a-zA-Z]", " ", p.pattern)))
    return frozenset(words)


@functools.lru_cache(maxsize=8192)
def _known(word: str) -> bool:
    """In the vocabulary, or a whole match of one of its patterns (*"dont"*, *"avoiding"*)."""
    if word in vocabulary():
        return True
    return any(m.group(0) == word for p in _patterns() for m in p.finditer(word))


@functools.lru_cache(maxsize=1)
def _english():
    try:
        from spellchecker import SpellChecker
    except ImportError:         # the dependency missing: no word can be told a typo
        return None
    return SpellChecker(distance=1)


def _edits(word: str) -> dict[str, str]:
    """Every string one edit from ``word``, with the kind of edit ("swap" or "other")."""
    letters = string.ascii_lowercase
    splits = [(word[:i], word[i:]) for i in range(len(word) + 1)]
    out: dict[str, str] = {}
    for a, b in splits:
        if b:
            out.setdefault(a + b[1:], "other")
            for c in letters:
                out.setdefault(a + c + b[1:], "other")
        if len(b) > 1:
            out[a + b[1] + b[0] + b[2:]] = "swap"
        for c in letters:
            out.setdefault(a + c + b, "other")
    out.pop(word, None)
    return out


@functools.lru_cache(maxsize=8192)
def correction(word: str) -> str | None:
    """The vocabulary word a typo stands for, or None (not a typo, or no single reading)."""
    if len(word) < 3 or "'" in word or _known(word):
        return None
    english = _english()
    if english is None or word in english:
        return None
    # (a reading is a word: one a pattern's wildcard only happens to match, "dragghtsman" of
    # "drag\w*" for "draughtsman", "highg" of "high\w*" for "hihg", is none unless English)
    found = sorted(c for c, kind in _edits(word).items()
                   if (kind == "swap" or (len(word) >= 4 and len(c) >= 5)) and _known(c)
                   and (c in vocabulary() or c in english))
    if not found and len(word) >= 7:
        # two edits from a long word ("cubbord": cupboard), when one edit reaches none
        # (an English word of the vocabulary: not a stem of its patterns, "decimet" of "decimetre")
        found = sorted(c for c in vocabulary() if abs(len(c) - len(word)) <= 2 and len(c) >= 7
                       and c in english and _distance(word, c) <= 2)
    # two readings the reader cannot tell apart ("gentley": gentle or gently) are one reading
    if len({_meaning(c) for c in found}) == 1:
        return found[0]
    # readings that differ: the one far more common in English, as a typist's slip most likely
    # meant it ("carefull": careful, not carefully)
    ranked = sorted(found, key=lambda c: -english.word_usage_frequency(c))
    if len(ranked) >= 2 and english.word_usage_frequency(ranked[0]) >= 2.0 * english.word_usage_frequency(ranked[1]) \
            and english.word_usage_frequency(ranked[0]) > 0:
        return ranked[0]
    return None


def _distance(a: str, b: str) -> int:
    """Edits (insert, delete, change, swap of neighbours) from ``a`` to ``b`` (Damerau-Levenshtein)."""
    d = [[i + j if i * j == 0 else 0 for j in range(len(b) + 1)] for i in range(len(a) + 1)]
    for i in range(1, len(a) + 1):
        for j in range(1, len(b) + 1):
            d[i][j] = min(d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1]))
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                d[i][j] = min(d[i][j], d[i - 2][j - 2] + 1)
    return d[len(a)][len(b)]


def _meaning(word: str) -> tuple[int, ...]:
    """The patterns that match the whole word (its word list's marker when it is only listed)."""
    hits = tuple(i for i, p in enumerate(_patterns()) if any(m.group(0) == word for m in p.finditer(word)))
    return hits or (-1, hash(word))


def correct(norm: str) -> str:
    """``norm`` (lower case) with its typos replaced by the words they stand for."""
    return WORD_RE.sub(lambda m: correction(m.group(0)) or m.group(0), norm)


def corrections(text: str) -> list[tuple[str, str]]:
    """(typo, word) for each distinct typo of ``text``, in order."""
    out = []
    for w in WORD_RE.findall(text.lower()):
        c = correction(w)
        if c and (w, c) not in out:
            out.append((w, c))
    return out
