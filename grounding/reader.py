"""The one reply reader: a person's words after one question -> one :class:`Answer`.

Every answer source goes through :func:`read_answer`: the scripted transcripts, a person at the
keyboard, the commanders' real SCOUT replies, and (with its exact words) the oracle. A reply is
read as one of :data:`STATUSES`:

- ``answer``: slot values (the asked one and any other the reply names: "left, 20 degrees");
  a range ("two or three feet") takes its first value, the others kept in ``alternatives``;
- ``command``: the reply rephrases or corrects the command ("turn left", "I meant go into the
  kitchen"); ``command`` holds its words, to be grounded again (with the first command) and
  its stated values written in;
- ``cancel``: the person called it off ("no", "never mind", "forget it"); nothing moves;
- ``vague``: an amount without a value ("a bit more", "not too far", "I don't know");
- ``social``: talk that is no answer and no command ("thanks", "where are you?");
- ``unread``: words the reader cannot use; ``none``: no words at all.

A reply the robot cannot use (vague, social, unread, none) carries no value, never a guess.
Corrections ("left, no wait, right", "sorry, I meant the kitchen") read what follows the last
correction; misspelt number words and directions are corrected first ("nintety", "trun",
"rigth"); "the left one" is a direction, not the number one.
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field

from asktoact.grounding.labels import (
    ACTION_VERBS,
    COMPASS,
    MOTION_SYNONYMS,
    normalize_text,
    parse_label,
    split_clauses,
)
from asktoact.grounding.numbers import NUMBER_WORD_PATTERN, fix_number_typos, parse_number
from asktoact.grounding.replies import (
    AMOUNT,
    _only_slot_words,
    read_reply,
    space_units,
    stated_slots,
)
from asktoact.grounding.slot_answers import DIRECTION_WORDS, parse_answer, turn_amounts, yes_no

ANSWERED, COMMAND, CANCELLED = "answer", "command", "cancel"
VAGUE, SOCIAL, UNREAD, SILENT = "vague", "social", "unread", "none"
STATUSES = (ANSWERED, COMMAND, CANCELLED, VAGUE, SOCIAL, UNREAD, SILENT)
"""What a reply is; only ``answer`` and ``command`` lead to a motion the reply shaped."""
NEITHER = "neither"  # the answer to a closed choice that names none of its options
_COMMAND_WORDS = ("turn", "move", "rotate", "drive", "go", "face", "head", "spin", "back",
                  "forward", "left", "right", "degrees", "feet", "through", "into")  # fmt: skip
_REAL_WORDS = frozenset("lift light night sight fight might tight bright mover movie".split())
_CORRECTION = re.compile(
    r"\b(?:no\s+wait|wait\s+no|no\s+sorry|sorry\s+i\s+meant?|i\s+meant?|i\s+mean|i\s+said"
    r"|actually|rather|make\s+that|correction|scratch\s+that|not\s+\w+\s+but|sorry)\b[\s,]*"
    r"|(?<=,)\s*no\s*,[\s,]*"  # "3 feet, no, 2 feet": a bare no between commas
)
_NUMBER_RUN = re.compile(rf"\b{NUMBER_WORD_PATTERN}\b")
_UNIT_WORDS = frozenset(
    "degrees degree deg feet foot ft inches inch meters meter metres metre m cm yards yard".split()
)
_DETERMINERS = frozenset("the a an that this".split())
_PREPOSITIONS = frozenset("to into through toward towards onto at".split())
_JOINERS = frozenset({"then", "and", ","})
_SOCIAL = re.compile(
    r"^(?:(?:ok(?:ay)?|great|good|cool|nice|perfect|awesome)[\s,]*)*(?:thanks?(?:\s+you)?"
    r"|thank\s+you(?:\s+very\s+much)?|ty|cheers|(?:good|nice|great)\s+(?:job|work)|well\s+done"
    r"|hello|hi|hey|good\s+(?:morning|afternoon|evening))"
    r"(?:\s+(?:robot|so\s+much|again|a\s+lot|very\s+much|buddy|there|mate))*$"
    r"|^(?:where|what|who|why|how)\b.*\b(?:you|your)\b.*$|^(?:are|do|did|is)\s+you\b.*$"
    r"|^i\s+(?:was|am)\s+asking\b"
)
_INTERROGATIVE = re.compile(
    r"^(?:what|whats|where|wheres|who|whos|why|how|hows|when|which)\b"
    r"|^(?:is|are|am|do|does|did|was|were|have|has|will|would|should|could|can|may)\s+"
    r"(?:you|i|we|it|there|the|this|that|they|he|she|your|my)\b"
)
"""A question: a wh-word first, or an auxiliary before its subject ("is it", "do you", not
"do a barrel roll")."""
_ACTION_WORD = re.compile(
    r"\b(?:"
    + "|".join(ACTION_VERBS)
    + r"|turning|rotating|spinning|moving|going|driving|facing|walking|keep|get|come|photo|picture"
    r"|pic|image|stop|cancel)s?\b"
)


def not_a_command(text: object) -> str | None:
    """``"social"`` for talk that is no command ("thanks", "nice job robot", "hello") and
    ``"question"`` for a question to the robot that asks for no action ("what's two plus two",
    "where are you?", "is it raining"); None for anything else, a command put as a question
    included ("can you turn left?", "could you go to the kitchen"). Never raises."""
    t = prepare(text).replace("'", "").rstrip(" ?.!")
    if not t:
        return None
    if _SOCIAL.search(t):
        return "question" if _INTERROGATIVE.match(t) else "social"
    if _INTERROGATIVE.match(t) and not _ACTION_WORD.search(t):
        return "question"
    return None


_VAGUE = re.compile(
    r"\b(?:a\s+(?:bit|little|tad|touch|smidge)|bit|little|some(?:\s+more)?|more|less|further"
    r"|farther|not\s+(?:too|that|so)\s+(?:far|much)|a\s+few|couple|far|enough|not\s+sure"
    r"|i\s+don'?t\s+know|dunno|no\s+idea|whatever|you\s+(?:decide|choose|pick)|up\s+to\s+you"
    r"|slightly|somewhat)\b"
)
_RANGE = re.compile(rf"\b({NUMBER_WORD_PATTERN})\s*(?:\bor\b|\bto\b|-)\s*({NUMBER_WORD_PATTERN})\b")
_START_VERBS = (*ACTION_VERBS, "keep", "come", "get")
"""The verbs a reply that is a command of its own starts with: the label grammar's
:data:`~asktoact.grounding.labels.ACTION_VERBS` (its motion synonyms included), and a few
more."""
_VERB_START = re.compile(
    r"^(?:(?:robot|okay|ok|uh+|um+|so|and|then|now|maybe|well|like|i think|i want you to)[\s,]+)*"
    r"(?:please\s+|just\s+|can\s+you\s+|could\s+you\s+|will\s+you\s+)?(?:"
    + "|".join(_START_VERBS)
    + r")\b"
)
_KIND_SLOTS = {"turn": {"direction", "angle"}, "move": {"direction", "distance"},
               "face": {"direction", "target"}, "goto": {"traversal", "target"}, "photo": {"image"}}  # fmt: skip
_RELATIVE = frozenset(
    "your you my me one ones the to on of at in front directly ahead straight "
    "closest nearest first second other this that there here side".split()
)
_ASSENT = frozenset(
    "yes yeah yep yup sure please proceed ok okay correct right no nope that's "
    "it fine do go ahead".split()
)
_CLAUSE_WORDS = frozenset(
    "then until turn move go send take picture photo image degrees feet foot "
    "meter meters proceed continue travel".split()
)
_PROPOSAL = re.compile(
    r"\b(?:should i|shall i|do you mean|did you mean|would you like me to|do you want me to"
    r"|you want me to|i can)\s+(?P<what>[^?]+)\?"
)
_BARE_YES = re.compile(
    r"^(?:yes|yeah|yep|yup|sure|ok(?:ay)?|correct)(?:\s+(?:please|proceed"
    r"|do it|go ahead|that'?s right|exactly))*$"
)
_POINTING = re.compile(r"\bthe\s+(?:one\s+)?(?:on|to|at)\s+(?:your|the|my)\s+(?:left|right)\b")
_PRONOUN_ONE = re.compile(r"\b(the|that|this)\s+(\w+\s+)?one\b")


@dataclass
class Answer:
    """A reply to one question, as read: the one answer type from the reader to the record.

    ``value`` is the asked slot's value (None: none usable), ``slots`` every slot value the reply
    names, ``status`` one of :data:`STATUSES` (derived when left empty), ``command`` the reply's
    words when it is a re-command, ``alternatives`` a range's other values.
    """

    text: str | None
    value: str | None
    slots: dict = field(default_factory=dict)
    cancel: bool = False  # the person called the episode off
    problem: str | None = None  # why a number in the reply could not be used
    status: str = ""
    command: str | None = None
    choice: int | None = None  # the offered option picked by position
    alternatives: tuple[str, ...] = ()

    def __post_init__(self):
        if not self.status:
            words = bool(self.text and self.text.strip())
            has = self.value is not None or bool(self.slots)
            self.status = (
                CANCELLED if self.cancel else ANSWERED if has else UNREAD if words else SILENT
            )
        if self.status not in STATUSES:
            raise ValueError(f"answer status must be one of {STATUSES}, got {self.status!r}")
        self.cancel = self.status == CANCELLED

    @property
    def usable(self) -> bool:
        """Whether the reply gives the robot something to act on (or to stop on)."""
        return self.status in (ANSWERED, COMMAND, CANCELLED)

    @property
    def unusable(self) -> bool:
        """Words were given, but nothing the robot can act on (or stop on)."""
        return bool(self.text and self.text.strip()) and not self.usable

    def to_dict(self) -> dict:
        """JSON-ready form for episode records."""
        return {
            "text": self.text,
            "value": self.value,
            "slots": dict(self.slots),
            "status": self.status,
            "command": self.command,
            "problem": self.problem,
            "alternatives": list(self.alternatives),
        }


def _swap_typo(word: str, vocabulary) -> str | None:
    """The vocabulary word ``word`` misspells by one adjacent transposition ("trun", "rigth")."""
    for i in range(len(word) - 1):
        swapped = word[:i] + word[i + 1] + word[i] + word[i + 2 :]
        if swapped in vocabulary:
            return swapped
    return None


def _fix_word(m: re.Match) -> str:
    w = m.group(0)
    if w in _COMMAND_WORDS or w in DIRECTION_WORDS or w in _REAL_WORDS or len(w) < 4:
        return w
    vocab = set(_COMMAND_WORDS) | set(DIRECTION_WORDS)
    if fixed := _swap_typo(w, vocab):
        return fixed
    close = difflib.get_close_matches(w, sorted(vocab), n=1, cutoff=0.85) if len(w) >= 5 else []
    return close[0] if close else w


def prepare(text: object) -> str:
    """A reply or command normalised for reading: lower case, typos of number words and
    direction or motion words corrected, "2m" spaced ("2 m"), "the left one" without "one"."""
    t = normalize_text(text)
    t = fix_number_typos(t)
    t = re.sub(r"[a-z]+", _fix_word, t)
    t = space_units(t)
    t = re.sub(r"[\s,]*\b(?:obviously|of course|clearly|duh)\b", "", t).strip()
    return _PRONOUN_ONE.sub(lambda m: f"{m.group(1)} {(m.group(2) or '').strip()}".strip(), t)


def _segments(t: str) -> list[tuple[str, str]]:
    """(category, words) of a text: a spoken or written number is one segment ("forty five");
    categories: num, unit, dir, heading, det, prep, join, word."""
    t = re.sub(r"\s*,\s*", " , ", t)
    out: list[tuple[str, str]] = []
    at = 0
    for m in _NUMBER_RUN.finditer(t):
        out.extend(_word_segments(t[at : m.start()]))
        out.append(("num", m.group(0).strip()))
        at = m.end()
    return out + _word_segments(t[at:])


def _word_segments(t: str) -> list[tuple[str, str]]:
    out = []
    for w in t.split():
        if w in _UNIT_WORDS:
            out.append(("unit", w))
        elif w in DIRECTION_WORDS:
            out.append(("dir", w))
        elif w in COMPASS and len(w) > 1:
            out.append(("heading", w))
        elif w in _DETERMINERS:
            out.append(("det", w))
        elif w in _PREPOSITIONS:
            out.append(("prep", w))
        elif w in _JOINERS:
            out.append(("join", w))
        else:
            out.append(("word", w))
    return out


def _restates(rest: str) -> bool:
    """Whether a repair is a whole command of its own ("no wait, go into the office")."""
    first = rest.split()[0] if rest.split() else ""
    return bool(_VERB_START.match(rest)) and (
        first not in DIRECTION_WORDS or bool(re.match(r"back\s+(?:up|away|off)\b", rest))
    )


def _clause_end(segs: list[tuple[str, str]], i: int) -> int:
    """The index of the first joiner at or after ``i`` ("... the kitchen | then turn")."""
    return next((j for j in range(i, len(segs)) if segs[j][0] == "join"), len(segs))


def splice_repair(before: str, repair: str) -> str:
    """``before`` with ``repair`` put in place of what it repairs: the last stretch of ``before``
    of the same kind (a direction for a direction, a number and its unit for a number, a place
    phrase for a place phrase: "move forward 3 feet" + "2 feet" -> "move forward 2 feet",
    "go to the kitchen" + "the office" -> "go to the office"); a repair that is a whole command,
    or that finds nothing of its kind, replaces everything."""
    b, r = _segments(before), _segments(repair)
    if not b or not r or _restates(repair):
        return repair
    kind = r[0][0]
    if kind in ("num", "dir", "unit", "heading"):
        starts = [i for i, (k, _) in enumerate(b) if k == kind]
        if not starts:
            return repair
        i, k = starts[-1], 0
        while k < len(r) and i + k < len(b) and r[k][0] == b[i + k][0] != "word":
            k += 1
        if k < len(r) and r[k][0] == "unit" and i + k < len(b) and b[i + k][0] == "unit":
            k += 1
        merged = b[:i] + r + b[i + k :]
    else:  # a place or object phrase: from its determiner or preposition to the clause's end
        if kind in ("det", "prep"):
            starts = [i for i, (k, _) in enumerate(b) if k == kind]
            if not starts and kind == "det":
                starts = [i + 1 for i, (k, _) in enumerate(b) if k == "prep"]
            at = starts[-1] if starts else None
        else:
            dets = [i for i, (k, _) in enumerate(b) if k == "det"]
            at = dets[-1] + 1 if dets else None
        if at is None or at >= len(b):
            return repair
        merged = b[:at] + r + b[_clause_end(b, at) :]
    return re.sub(r"\s+,", ",", " ".join(w for _, w in merged))


def after_correction(t: str) -> tuple[str, bool]:
    """The words with every self-repair applied, and whether there was one: the part a
    correction repairs is replaced by what follows it ("left, no wait, right" -> "right";
    "move forward 3 feet, no, 2 feet" -> "move forward 2 feet"; "go to the kitchen, sorry, the
    office" -> "go to the office"). A correction with nothing after it keeps the words. The one
    reader of corrections, for replies (:func:`read_answer`) and commands (the live loop)."""
    parts = [p.strip(" ,") for p in _CORRECTION.split(t)]
    if len(parts) < 2 or not parts[-1]:
        return t, False
    text = parts[0]
    for repair in parts[1:]:
        if repair:
            text = splice_repair(text, repair) if text else repair
    return text, True


def command_text(instruction: str) -> str:
    """What a spoken command finally means, for grounding: the instruction itself, or with its
    self-repairs applied ("turn right, I mean left" -> "turn left") and its spoken turn amounts
    in degrees ("a quarter turn to the left" -> "turn 90 degrees to the left";
    :func:`~asktoact.grounding.slot_answers.turn_amounts`)."""
    t, corrected = after_correction(prepare(instruction))
    base = t if corrected else instruction
    said = normalize_text(base)
    # typos of number words and of direction or motion words ("turn rigth ninety") corrected,
    # as the reply reader corrects them; nothing else of prepare's rewriting
    fixed = re.sub(r"[a-z]+", _fix_word, fix_number_typos(said))
    turned = photo_verbs(turn_amounts(round_words(motion_verbs(small_amounts(fixed)))))
    return turned if turned != said else base


_SYNONYM = re.compile(
    r"(?<!\ba )(?<!\bthe )(?<!\bone )\b(" + "|".join(MOTION_SYNONYMS) + r")(?:s|ed|ing)?\b"
    r"(?:\s+(?:yourself|it|(?:your|its)\s+way|on|along|over))*"
    r"(?=\s+(?:(?:slowly|gently|carefully|just|a\s+bit|a\s+little)\s+)*"
    r"(?:forwards?|ahead|straight|back(?:wards?)?|left|right|up|away|to\s+the|clockwise"
    r"|counter|anti|a\s+(?:bit|little|tad|touch|smidge|hair|few)|slightly|\d|"
    + NUMBER_WORD_PATTERN
    + r"))"
)
_SMALL = re.compile(
    r"\ba\s+(?:(?:wee|tiny|teeny(?:\s+tiny)?|little|small|very\s+small)\s+)?"
    r"(?:hair(?:'?s\s+(?:breadth|width))?|smidge(?:on|n)?|skosh|notch|whisker|fraction|tad"
    r"|touch|jot|pinch|nudge)\b(?:\s+(?:more|further|farther))?"
    r"|\ba\s+(?:wee|tiny|teeny(?:\s+tiny)?|itsy\s+bitsy|teensy)\s+(?:bit|amount)\b"
    r"|\bju+st\s+barely\b|\bever\s+so\s+slightly\b|\bmarginally\b"
)


_NOT_AFTER = frozenset("a an the one of in into more few your my this that each every".split())


def motion_verbs(t: str) -> str:
    """A motion verb the grammar has no rule for, said with a way or an amount, as the grammar's
    verb (:data:`~asktoact.grounding.labels.MOTION_SYNONYMS`): "roll forward a bit" -> "move
    forward a bit", "scoot back a little" -> "move back a little", "swivel left" -> "turn
    left" ("take a step forward", a noun, is left alone)."""

    def verb(m: re.Match) -> str:
        before = t[: m.start()].split()
        if before and (before[-1] in _NOT_AFTER or _NUMBER_RUN.fullmatch(before[-1])):
            return m.group(0)  # "three steps back", "move in reverse": a noun, not the verb
        said = MOTION_SYNONYMS[m.group(1)]
        if re.match(r"[^,]*?\bdeg(?:ree)?s?\b", t[m.end() :]):
            said = "turn"  # "shift twenty degrees to the left": a turn
        way = re.match(
            r"\s+(?:forwards?|ahead|straight|back(?:wards?)?|left|right)\b", t[m.end() :]
        )
        return said.split()[0] if way else said  # "reverse back": the way said once

    return _SYNONYM.sub(verb, t)


def small_amounts(t: str) -> str:
    """A small amount said without a value in any of its many words, as the one the grammar's
    readers know: "turn a hair", "a smidge to the left", "a wee bit", "a tad" -> "a little" (an
    amount still to ask, never a value)."""
    return _SMALL.sub("a little", t)


_ROUND = re.compile(
    rf"\b(turn|spin|rotate|pivot|swing)\s+round\b(?!\s+(?:\d|{NUMBER_WORD_PATTERN}))"
)


def round_words(t: str) -> str:
    """ "Round" said for "around" after a turn ("turn round" -> "turn around")."""
    return _ROUND.sub(r"\1 around", t)


_PHOTO_VERB = r"(^|\band\s+|\bthen\s+|\bplease\s+|,\s*)(?:photograph|film|shoot)"


def photo_verbs(t: str) -> str:
    """ "photograph" said as the verb of a photo request, in the grammar's words: "photograph
    it" / "the room" -> "take a picture", "photograph the barrel" -> "take a picture of the
    barrel" (the noun, "a photograph", is left alone)."""
    t = re.sub(
        _PHOTO_VERB + r"\s+(?:it|this|that|them|there|the\s+(?:room|area|place|scene)|everything"
        r"|what\s+you\s+see)\b",
        r"\1take a picture",
        t,
    )
    t = re.sub(_PHOTO_VERB + r"\s+(?=(?:the|a|an|that|this)\b)", r"\1take a picture of ", t)
    t = re.sub(_PHOTO_VERB + r"\s*$", r"\1take a picture", t)
    # the photo's other names ("take a snapshot", "grab a shot")
    return re.sub(
        r"\b((?:take|send|snap|grab|get)\s+(?:me\s+)?an?\s+)(?:snapshot|shot)\b", r"\1picture", t
    )


def is_yes_no(question) -> bool:
    """Whether ``question`` is answered yes or no (a proposed action, or the image request)."""
    return question.proposed is not None or question.slot in ("image", "confirmation")


def _range(t: str, slot: str) -> tuple[str, ...]:
    """The values of a range in ``t`` for ``slot`` ("two or three feet" -> ("2 feet", "3
    feet")), first-said first; () when there is none."""
    m = _RANGE.search(t)
    if m is None or slot not in ("angle", "distance"):
        return ()
    a, b = parse_number(m.group(1)), parse_number(m.group(2))
    if a is None or b is None or a == b:
        return ()
    rest = t[m.end() :]
    values = []
    for n in (m.group(1), m.group(2)):
        read = parse_answer(slot, f"{n}{rest}")
        if read:
            values.append(read)
    return tuple(dict.fromkeys(values))


_LEAD_NO = re.compile(
    r"^(?:no|nope|nah|wait|hold\s+on|oh|instead)\b[\s,]+(?=(?:please\s+|just\s+)?(?:"
    + "|".join(ACTION_VERBS)
    + r")\b)"
)
_INSTEAD = re.compile(r"[\s,]+instead$")


def _unframe(t: str) -> str:
    """A re-command without its frame: "no, turn right instead" -> "turn right"."""
    return _INSTEAD.sub("", _LEAD_NO.sub("", t)) or t


def _command(t: str, question, slots: dict) -> str | None:
    """The reply's words when they are a command of their own, else None: a verb first, a
    structured action, and the asked slot not among its values (a "turn left" answered to
    "How far should I move?"; "go two feet" to the same question is an answer). A leading
    "no" and a closing "instead" frame a command ("no, turn right instead"), they are not it."""
    t = _unframe(t)
    actions = parse_label(t).actions
    structured = [a for a in actions if a.kind in ("turn", "face", "move", "goto")]
    if len(structured) >= 2 and re.search(r"\b(?:then|and)\b", t):
        return t  # "forward one meter then turn left forty five degrees": a command of its own
    if not _VERB_START.match(t):
        return None
    if not any(a.kind in ("turn", "face", "move", "goto", "photo") for a in actions):
        # words the grammar cannot parse, a verb first and a motion the asked clause has no
        # place for ("maybe back away from it ..." to "Should I send a picture?")
        carried = _KIND_SLOTS.get(question.kind or "", set())
        motion = {"direction", "angle", "distance"} & set(read_reply(t, "none").slots)
        return t if motion and not motion <= carried else None
    asked = "confirmation" if question.proposed is not None else question.slot
    if asked in slots and len(actions) == 1 and asked not in ("image", "confirmation"):
        return None
    return t


def _not_a_place(target: str) -> bool:
    """A "place" made of directions, pointing words and yes or no only ("your right", "the one
    closest to you", "yes please"): where a place is, or an assent, not which place."""
    words = re.findall(r"[a-z']+", target)
    if set(words) & _CLAUSE_WORDS:  # "then go to the right": a command, not a place's name
        return True
    if _only_slot_words(target):  # "forward a bit": which way and how far, not where
        return True
    return all(
        w in _RELATIVE or w in DIRECTION_WORDS or w in COMPASS or w in _ASSENT for w in words
    )


def _other_kind(question, slots: dict) -> bool:
    """The reply names a part the asked clause cannot have and not the asked part ("forty five
    degrees to the right" to "How far should I move?"): it speaks of another action."""
    carried = _KIND_SLOTS.get(question.kind or "", set())
    if not carried or question.slot in slots:
        return False
    return any(s in ("angle", "distance") and s not in carried for s in slots)


def _closed_value(question, t: str, value: str | None, slots: dict) -> str | None:
    """A closed choice's answer: one of its options, or NEITHER ("neither", and also "neither,
    the fridge" or "the kitchen": another place, which stays in ``slots``)."""
    if value in question.options:
        return value
    if re.match(r"^(?:neither|none|no|not\s+(?:either|those))\b", t):
        return NEITHER
    other = slots.get(question.slot)
    # "the tv one" to "the stairwell hallway or the tv hallway?", "the one ahead" to "the
    # doorway ahead or the dark room - hall doorway?": words of one option's name only
    said = other or re.sub(r"^(?:(?:yeah|yes|ok(?:ay)?|um+|uh+|please|i\s+mean)[\s,]+)+", "", t)
    if said:
        words = (
            set(re.findall(r"[a-z0-9']+", said))
            - _DETERMINERS
            - {"one", "please", "go", "between", "and"}
        )
        named = [o for o in question.options if words and words <= set(o.split())]
        if named and not other:
            slots.pop("direction", None)  # "ahead" named the doorway, not a way to move
        if len(named) == 1:
            slots[question.slot] = named[0]
            return named[0]
        if named:  # "the hallway" when both are hallways: which one is still not said
            slots.pop(question.slot, None)
            return None
    return NEITHER if other and other not in question.options else None


_COUPLE = re.compile(
    r"\b(?:a\s+)?couple(?:\s+of)?\s+(?=(?:feet|foot|ft|meters?|metres?|inches|inch|yards?|degrees?)\b)"
)
_OTHER_WAY = re.compile(r"\b(?:the\s+)?(?:other|opposite)\s+(?:way|direction)\b")
_OPPOSITE = {"left": "right", "right": "left", "forward": "back", "back": "forward"}


def _question_way(question) -> str | None:
    """The way an amount question names ("How far should I move forward?"), when it names one."""
    words = re.findall(r"[a-z]+", str(getattr(question, "text", "")).lower())
    for w in words:
        if w in _OPPOSITE:
            return w
    return None


def read_answer(question, text: object) -> Answer:
    """Read a reply to ``question`` (a :class:`~asktoact.policy.questions.Question`). Never
    raises."""
    raw = text if isinstance(text, str) else (None if text is None else str(text))
    if not raw or not raw.strip():
        return Answer(raw, None, status=SILENT)
    t, corrected = after_correction(prepare(raw))
    if _SOCIAL.search(t):
        return Answer(raw, None, status=SOCIAL)
    proposal = (
        _PROPOSAL.search(normalize_text(getattr(question, "text", "")).replace(" ?", "?") + "?")
        if _BARE_YES.match(t)
        else None
    )
    if proposal and not is_yes_no(question) and len(question.options) != 1:
        # "yes" to "Should I turn 30 degrees right?": what was proposed is the answer
        t = prepare(proposal.group("what"))
    slot = "confirmation" if question.proposed is not None else question.slot
    options = () if question.proposed is not None else tuple(question.options)
    closed = bool(getattr(question, "closed", False))
    body = re.sub(r"^(?:neither|none)(?:\s+of\s+(?:them|those))?[\s,]+(?=\w)", "", t)
    # an answer of "a couple" of a unit is read as two of it (a documented choice; "a few"
    # stays vague and is not acted on)
    body = _COUPLE.sub("2 ", body)
    reverse = _OTHER_WAY.search(body) and _question_way(question)
    reply = read_reply(body, slot, options, yes_no=is_yes_no(question))
    slots = dict(reply.slots)
    if reverse:  # "no, the other way" to "How far should I move forward?": the way reversed
        slots = {"direction": _OPPOSITE[reverse]}
        return Answer(raw, None, slots, status=ANSWERED)
    if slots.get("target") and _not_a_place(slots["target"]):
        slots.pop("target")
    if slot != "direction" and _POINTING.search(body):  # "the one to your left": which one,
        slots.pop("direction", None)  # not which way to move
    if reply.cancel:
        cmd = _command(body, question, slots)
        if cmd is None:
            return Answer(raw, None, cancel=True)
        slots = stated_slots(cmd)
    value = slots.get(slot)
    if value is None and len(options) == 1 and yes_no(t) == "yes":  # "Should I go into it?"
        value = slots[slot] = options[0]
    if value is None and not is_yes_no(question):
        value = parse_answer(slot, body)
        if value is not None and slot == "target" and _not_a_place(value):
            value = None
        if value is not None:
            slots[slot] = value
    alternatives = _range(body, slot)
    if alternatives:  # a documented choice: the first value said, the others kept
        value = slots[slot] = alternatives[0]
        slots.pop(AMOUNT, None)
    if closed:  # "neither, the fridge": the value is "neither", the place stays in slots
        value = _closed_value(question, t, value, slots)
        if value is not None and not (value == NEITHER and slots.get(slot)):
            slots[slot] = value
    cmd = _command(body, question, slots)
    if cmd is None and _other_kind(question, slots):
        cmd = body
    if cmd is not None or (corrected and _VERB_START.match(body)):
        return Answer(
            raw,
            value,
            {**stated_slots(body), **slots},
            status=COMMAND,
            command=_unframe(body),
            problem=reply.problem,
        )
    if corrected and value is None and question.slot != "target":
        place = parse_answer("target", body)  # "sorry, I meant the kitchen": another place
        if place and not _not_a_place(place):
            return Answer(
                raw, None, {**slots, "target": place}, status=COMMAND, command=_unframe(body)
            )
    if value is None and not slots and (pick := offered_by_size(t, slot, options)) is not None:
        return Answer(raw, pick, {slot: pick})  # "just a little" to "5 feet or 1 foot?"
    if value is None and not slots:
        status = VAGUE if _VAGUE.search(t) else UNREAD
        return Answer(raw, None, status=status, problem=reply.problem)
    return Answer(
        raw, value, slots, problem=reply.problem, choice=reply.choice, alternatives=alternatives[1:]
    )


_SMALLER = re.compile(
    r"\b(?:slight(?:ly)?|little|small(?:er)?|bit|tad|touch|smidge|less|short(?:er)?|minor"
    r"|not\s+(?:too|that|so|very)\s+(?:far|much|long)|lesser|fewer|least|smallest|shortest)\b"
)
_LARGER = re.compile(
    r"\b(?:lot|big(?:ger)?|large(?:r)?|farther|further|more|long(?:er)?|all\s+the\s+way|greater"
    r"|biggest|largest|longest|most|whole)\b"
)
_UNIT_FEET = {"foot": 1.0, "feet": 1.0, "inch": 1 / 12, "inches": 1 / 12, "meter": 1 / 0.3048,
              "meters": 1 / 0.3048, "degree": 1.0, "degrees": 1.0}  # fmt: skip


def _amount(option: str) -> float | None:
    """An offered amount in one unit per slot ("1.5 feet" -> 1.5, "10 inches" -> 0.83)."""
    m = re.match(r"^\s*([\d.]+)\s+([a-z]+)", str(option))
    if not m or m.group(2) not in _UNIT_FEET:
        return None
    try:
        return float(m.group(1)) * _UNIT_FEET[m.group(2)]
    except ValueError:
        return None


def offered_by_size(text: str, slot: str, options) -> str | None:
    """The offered amount a reply picks by its size alone: the smallest for "just a little",
    "a slight turn", "not too far", the largest for "a lot", "the longer one", "all the way";
    None when the question offered no amounts, the reply says both or neither, or gives a
    number of its own. An open "How far?" is never answered this way (no guess)."""
    if slot not in ("angle", "distance") or len(options) < 2:
        return None
    if re.search(rf"\d|\b(?:{NUMBER_WORD_PATTERN})\b", text):
        return None
    small, large = bool(_SMALLER.search(text)), bool(_LARGER.search(text))
    if small == large:
        return None
    sized = [(a, o) for o in options if (a := _amount(o)) is not None]
    if len(sized) < 2:
        return None
    return (min if small else max)(sized)[1]


def oracle_reply(question, value: str | None) -> Answer:
    """The oracle's answer in the same type: its exact value, no reading needed."""
    if value is None:
        return Answer(None, None, status=SILENT)
    return Answer(value, value, status=ANSWERED)


_PLACE_LIKE = frozenset(DIRECTION_WORDS) | frozenset(COMPASS) | _RELATIVE


def _clause_complete(action, said: dict) -> bool:
    """Whether one action of a reply, as said, needs no question of its own: a turn with its
    way (or "around"), a move with its way and its distance, a goto to a place that is no
    direction word ("move left" reads as a goto to "left"), a face, a photo."""
    if action.kind == "turn":
        return bool(said.get("direction")) or (action.degrees or 0) >= 180
    if action.kind == "move":
        return bool(said.get("direction")) and bool(said.get("distance"))
    if action.kind == "goto":
        words = re.findall(r"[a-z']+", str(action.target or ""))
        return (
            bool(words)
            and not all(w in _PLACE_LIKE for w in words)
            and not _not_a_place(str(action.target))
        )
    return action.kind in ("face", "photo")


def other_part_only(question, answer: Answer, stated: dict | None = None) -> tuple[str, ...] | None:
    """The values a reply gave for parts other than the one asked, when it leaves the asked part
    unknown and is no command the robot can act on whole; None when the reply is not of that
    kind. "two meters" to "How far should I turn?", "90 degrees" to "How far should I move
    forward?", "move left" to "Should I go into it or up to it?", "30 degrees" to "Which way
    should I turn?", "forward" to "Which way should I turn?": each answers another part, so
    the asked one would be a guess. A reply
    that corrects ("I meant ...") or is a whole command ("turn left", "go into the kitchen",
    "move back 2 feet") is not of this kind: it is acted on; nor is a reply that repeats what
    the command stated (``stated``: "two feet" after "go forward two feet")."""
    if question is None or answer.cancel or question.proposed is not None:
        return None
    if question.slot in ("label", "confirmation"):
        return None
    if answer.value is not None:  # an answer, unless the asked clause cannot take it
        ways = _WAYS.get(question.kind or "") if question.slot == "direction" else None
        if ways is None or answer.value in ways or answer.value in COMPASS.values():
            return None
        return None if stated and answer.value in stated.values() else (answer.value,)
    values = tuple(
        dict.fromkeys(
            v for s, v in answer.slots.items() if v and s in _KIND_SLOTS_ALL and v != NEITHER
        )
    )
    if not values or (stated and set(values) <= set(stated.values())):
        return None
    t, corrected = after_correction(prepare(answer.text or ""))
    if corrected:
        return None
    t = _unframe(answer.command or t)
    clauses = [c for c in split_clauses(t) if c.strip()] or [t]
    for clause in clauses:
        acts = [a for a in parse_label(clause).actions if a.kind != "unparsed"]
        said = stated_slots(clause)
        if not acts or not all(_clause_complete(a, said) for a in acts):
            return values
    return None


_KIND_SLOTS_ALL = frozenset().union(*_KIND_SLOTS.values())
_WAYS = {
    "turn": frozenset({"left", "right"}),
    "move": frozenset({"forward", "back", "left", "right"}),
}
"""The ways a clause of each kind can go ("forward" is no way to turn)."""
