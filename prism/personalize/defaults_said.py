"""A bound said relative to the schema's default ("half the default speed limit", "5 cm lower than
the default height limit", "ten degrees stricter on the tilt than the default", "the default
cupboard clearance plus 10 cm", "keep the default max height") as the bound itself, in words the
clause reader reads ("at most 0.125 m/s"). The defaults are the schema's own (``prism.intent.schema``).
"""
from __future__ import annotations

import functools
import re


def _default(model, field: str, scale: float = 1.0) -> float:
    """The schema's default for ``model.field``, in the unit the bound is said in here."""
    return float(model.model_fields[field].default) * scale


@functools.cache
def _items() -> dict:
    """item: (words that name it, the schema's default in the unit said, how the bound is said,
    stricter is lower); the more specific first: "release speed" before "speed", "carry height"
    before "height". (Built on first use: the schema's package imports the reader.)"""
    from prism.intent.schema import GentleRelease, GripperDown, KeepOut, MaxHeight, MinCarryHeight, PlaceOnPad, SpeedLimit, Upright
    return {
        "gentle_release": (r"(?:(?:gentle[- ])?release speed(?: limit)?|release velocity|drop speed|landing speed)",
                           _default(GentleRelease, "max_release_speed_mps"), "release it at under {v} m/s", True),
        "min_carry_height": (r"(?:min(?:imum)? carry height|carry height|lift height|minimum lift|lift)",
                             _default(MinCarryHeight, "min_height_m", 100.0), "carrying it at least {v} cm high", False),
        "keep_out_cupboard": (r"(?:cupboard (?:clearance|distance|keep[- ]?out)(?: radius)?|clearance from the cupboard|distance from "
                              r"the cupboard|keep[- ]?out radius(?: around the cupboard)?)", _default(KeepOut, "radius_m", 100.0),
                              "stay at least {v} cm from the cupboard", False),
        "keep_out_left": (r"(?:left(?:[- ]side)? (?:keep[- ]?out|limit|boundary)(?: boundary)?)", _default(KeepOut, "boundary_m", 100.0),
                          "never more than {v} cm to the left", True),
        "keep_out_right": (r"(?:right(?:[- ]side)? (?:keep[- ]?out|limit|boundary)(?: boundary)?)", _default(KeepOut, "boundary_m", 100.0),
                           "never more than {v} cm to the right", True),
        "speed_limit": (r"(?:(?:hand |arm |end[- ]effector |top |max(?:imum)? )?speed(?: limit| cap)?|speed limit)",
                        _default(SpeedLimit, "max_speed_mps"), "at most {v} m/s", True),
        "tolerance": (r"(?:(?:pad |placement )?tolerance|precision)", _default(PlaceOnPad, "tolerance_m", 100.0),
                      "on the pad within {v} cm", True),
        "max_height": (r"(?:max(?:imum)? height|height (?:limit|cap|ceiling)|height|ceiling)", _default(MaxHeight, "max_height_m", 100.0),
                       "never higher than {v} cm", True),
        "upright": (r"(?:tilt(?: limit| cap)?|upright(?: limit)?|tilt allowance)", _default(Upright, "max_tilt_deg"),
                    "tilt at most {v} degrees", True),
        "gripper_down": (r"(?:gripper(?:[- ]down)?(?: angle| tilt)?(?: limit| rule)|gripper (?:angle|tilt))",
                         _default(GripperDown, "max_angle_deg"), "keeping the gripper within {v} degrees of straight down", True),
    }


# an amount said in one unit, in the unit its bound is said in: distances in cm, speeds in m/s
_UNIT_IN = {"cm": 1.0, "mm": 0.1, "m": 100.0, "m/s": 1.0, "cm/s": 0.01, "mm/s": 0.001}
_NUM = r"(\d+(?:\.\d+)?)"
_UNIT = r"\s*(cm|mm|m/s|cm/s|mm/s|m|centimet(?:re|er)s|degrees?|deg|°)(?:\b|(?<=°))"
_FACTORS = {"half": 0.5, "a half of": 0.5, "a third of": 1 / 3, "one third of": 1 / 3, "a quarter of": 0.25, "twice": 2.0,
            "double": 2.0, "two times": 2.0, "three times": 3.0, "triple": 3.0, "a sixth of": 1 / 6, "a fifth of": 0.2,
            "a tenth of": 0.1}


_FACTOR_WORDS = "|".join(sorted(map(re.escape, _FACTORS), key=len, reverse=True))


def _factor(expr: str) -> float:
    """The multiple of the default an expression says: "half", "two thirds", "4 times", "1.5x", "80%"."""
    expr = expr.lower().strip()
    words = {"two thirds": 2 / 3, "three quarters": 0.75} | _FACTORS
    if expr in words:
        return words[expr]
    number = float(re.match(r"\d+(?:\.\d+)?", expr).group(0))
    return number / 100 if expr.endswith("%") else number


def _fmt(v: float) -> str:
    return f"{v:.4g}"


def _said(item: str, value: float) -> str:
    return _items()[item][2].format(v=_fmt(value))


def _offset(item: str, amount: float, unit: str | None, direction: str) -> float:
    """The signed change of ``item``'s default by ``amount`` ``unit`` in ``direction``."""
    said_in_cm, lower_is_stricter = " cm" in _items()[item][2], _items()[item][3]
    if unit:
        unit = unit.lower().rstrip("s") if unit.lower() not in ("m/s", "cm/s", "mm/s") else unit.lower()
        unit = {"centimetre": "cm", "centimeter": "cm"}.get(unit, unit)
        if said_in_cm and unit in ("cm", "mm", "m") or not said_in_cm and unit in ("m/s", "cm/s", "mm/s"):
            amount *= _UNIT_IN[unit]
    if direction in ("stricter", "tighter"):
        direction = "lower" if lower_is_stricter else "higher"
    elif direction in ("looser", "laxer", "more relaxed"):
        direction = "higher" if lower_is_stricter else "lower"
    return amount if direction in ("higher", "more", "plus", "further", "longer", "faster", "wider") else -amount


def defaults_as_numbers(text: str) -> str:
    if "default" not in text.lower():
        return text
    factor_words = _FACTOR_WORDS
    for item, (words, default, _, _) in _items().items():
        # "half the default speed limit", "a third of the default speed limit"
        text = re.sub(rf"\b({factor_words})\s+(?:of\s+)?(?:the|our|your)\s+default\s+{words}\b",
                      lambda m: _said(item, default * _FACTORS[m.group(1).lower()]), text, flags=re.IGNORECASE)
        # "50% higher than the default minimum carry height"
        text = re.sub(rf"\b{_NUM}\s*%\s+(higher|lower|more|less|faster|slower)\s+than\s+(?:the\s+)?default\s+{words}\b",
                      lambda m: _said(item, default * (1 + _offset(item, float(m.group(1)) / 100, None, m.group(2).lower()))),
                      text, flags=re.IGNORECASE)
        # "5 cm lower than the default height limit", "ten degrees stricter on the tilt than the default"
        text = re.sub(rf"\b{_NUM}{_UNIT}\s+(higher|lower|more|less|stricter|tighter|looser|further|faster|slower)\s+"
                      rf"(?:(?:on|for)\s+the\s+{words}\s+than\s+the\s+default\b|than\s+(?:the\s+)?default\s+{words}\b)",
                      lambda m: _said(item, default + _offset(item, float(m.group(1)), m.group(2), m.group(3).lower())),
                      text, flags=re.IGNORECASE)
        # "the default cupboard clearance plus 10 cm"
        text = re.sub(rf"\b(?:the\s+)?default\s+{words}\s+(plus|minus)\s+{_NUM}{_UNIT}",
                      lambda m: _said(item, default + _offset(item, float(m.group(2)), m.group(3),
                                                              "plus" if m.group(1).lower() == "plus" else "minus")),
                      text, flags=re.IGNORECASE)
        # "higher than the default minimum carry height - double it"
        text = re.sub(rf"\b(?:\w+\s+than\s+)?(?:the\s+)?default\s+{words}\s*(?:-|–|,)\s*(double|triple|halve)\s+it\b",
                      lambda m: _said(item, default * {"double": 2.0, "triple": 3.0, "halve": 0.5}[m.group(1).lower()]),
                      text, flags=re.IGNORECASE)
        # "the default tolerance halved"
        text = re.sub(rf"\b(?:the\s+)?default\s+{words}\s+(halved|doubled|tripled)\b",
                      lambda m: _said(item, default * {"halved": 0.5, "doubled": 2.0, "tripled": 3.0}[m.group(1).lower()]),
                      text, flags=re.IGNORECASE)
        # the item, then its value against the default: "tolerance twice the default", "tilt limit two
        # thirds of the default", "speed 80% of the default", "speed cap 4 times the default", "tilt 1.5x
        # the default", "gripper angle limit 5 degrees tighter than the default", "minimum carry height
        # 3 cm under the default", "speed the default plus 0.05 m/s", "max height at the default"
        text = re.sub(rf"\b(?:the\s+)?{words}\s+(?:limit\s+|cap\s+)?(?:at\s+|of\s+|set\s+to\s+|to\s+|is\s+|=\s*)?"
                      rf"(?P<expr>{factor_words}|two thirds|three quarters|{_NUM}\s*(?:x|times|%))\s+(?:of\s+)?the\s+default\b(?:\s+(?:{words}|boundary|limit|value))?",
                      lambda m: _said(item, default * _factor(m.group("expr"))), text, flags=re.IGNORECASE)
        text = re.sub(rf"\b(?:the\s+)?{words}\s+(?:limit\s+|cap\s+)?{_NUM}{_UNIT}\s+(tighter|stricter|looser|lower|higher|more|less|"
                      rf"under|over|below|above|further out|further)\s+(?:than\s+)?the\s+default\b(?:\s+{words})?",
                      lambda m: _said(item, default + _offset(item, float(m.group(1)), m.group(2), {"under": "lower", "below": "lower",
                                      "over": "higher", "above": "higher", "further out": "further"}.get(m.group(3).lower(),
                                                                                                       m.group(3).lower()))),
                      text, flags=re.IGNORECASE)
        text = re.sub(rf"\b(?:the\s+)?{words}\s+(?:limit\s+|cap\s+)?(?:at\s+|is\s+)?the\s+default(?:\s+\w+)?\s+(plus|minus)\s+{_NUM}{_UNIT}",
                      lambda m: _said(item, default + _offset(item, float(m.group(2)), m.group(3), m.group(1).lower())),
                      text, flags=re.IGNORECASE)
        text = re.sub(rf"\b(?:the\s+)?{words}\s+(?:limit\s+|cap\s+)?(?:at|of|is|to)\s+(?:the|its)\s+default\b(?!\s+(?:plus|minus))(?:\s+{words})?",
                      lambda m: _said(item, default), text, flags=re.IGNORECASE)
        # "keep the default max height", "use the default tolerance": the default itself
        text = re.sub(rf"\b(?:keep|use|with|at)\s+(?:the\s+)?default\s+{words}\b", lambda m: _said(item, default),
                      text, flags=re.IGNORECASE)
    return text
