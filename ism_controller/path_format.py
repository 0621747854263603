"""The path document of the controller FMUs' string parameter ``path`` (docs/design.md,
"Paths: the string parameter `path`", "Paths: waypoints", "Paths: Dubins", "Paths: closed
paths"): the built-in names, the segments, waypoints and poses forms, their refusals, and the
way back from a :class:`Path` to a segments document.

This is the Python reference of the C parser (fmu_src/lib/path_format.c); both build the same
segments with the same operations in the same order.  JSON itself is read by the standard
library's ``json`` (numbers correctly rounded by ``float``), where the C has its own reader
(fmu_src/lib/json_reader.c); everything after that is here.
"""

from __future__ import annotations

import json
import math
from typing import NamedTuple

from .dubins import DubinsWord, dubins_segments, plan_dubins
from .path_geometry import Path, Segment, wrap_angle

__all__ = ["PathError", "BUILTIN_DOCUMENTS", "DEG", "MAX_SEGMENTS", "MAX_LENGTH",
           "parse_path", "path_document", "format_number", "plan_poses", "DubinsLeg"]

DEG = math.pi / 180.0
MAX_SEGMENTS = 100000
MAX_LENGTH = 1e7
MAX_DEPTH = 16
_LIMIT = 1e6
_JSON_WS = " \t\n\r"

BUILTIN_DOCUMENTS = {
    "paper": '{"start": [0, 4, 180], "segments": [{"arc": [2, 180]}, {"line": 4}, {"arc": [2, -180]}]}',
    "straight": '{"start": [0, 0, 0], "segments": [{"line": 20}]}',
    "circle": '{"start": [0, 0, 0], "segments": [{"arc": [2, 360]}]}',
}

_FORMS = ("segments", "waypoints", "poses")
_KEYS = ("start", "segments", "waypoints", "poses", "radius", "closed")
_FORM_KEYS = {"segments": ("start", "segments", "closed"),
              "waypoints": ("waypoints", "radius", "closed"),
              "poses": ("poses", "radius", "closed")}
_REQUIRED = {"segments": "start", "waypoints": "radius", "poses": "radius"}


class PathError(ValueError):
    """An invalid path string; the message is the one the FMUs log after the prefix
    ``Invalid path parameter:``."""


def format_number(v: float) -> str:
    """Numbers in messages: C's ``%g`` (6 significant digits), the same in both languages."""
    return f"{v:g}"


class _Object(dict):
    """A JSON object that remembers its keys in document order, duplicates included."""

    def __init__(self, pairs):
        super().__init__(pairs)
        self.keys_in_order = [k for k, _ in pairs]


class _NotJson:
    def __init__(self, name):
        self.name = name


def _fail(place: str, what: str):
    raise PathError(f"path: {place}: {what}" if place else f"path: {what}")


_JSON_MESSAGES = (
    ("Expecting value", "expected a value"),
    ("Expecting ',' delimiter", "expected ','"),
    ("Expecting ':' delimiter", "expected ':'"),
    ("Expecting property name enclosed in double quotes", "expected a key in double quotes"),
    ("Extra data", "text after the document"),
    ("Unterminated string", "unterminated string"),
    ("Invalid control character", "control character in a string"),
    ("Invalid \\uXXXX escape", "invalid \\u escape in a string"),
    ("Invalid \\escape", "invalid escape in a string"),
    ("Illegal trailing comma", "trailing comma"),
)


def _scan(text: str, stop: int):
    """Walk the JSON text up to index ``stop`` (only on the error path): the innermost open
    bracket there, and the index of the first NaN/Infinity literal outside strings (or -1)."""
    stack, in_string, escaped, literal = [], False, False, -1
    i = 0
    while i < stop:
        c = text[i]
        if in_string:
            if escaped:
                escaped = False
            elif c == "\\":
                escaped = True
            elif c == '"':
                in_string = False
        elif c == '"':
            in_string = True
        elif c in "{[":
            stack.append(c)
        elif c in "}]" and stack:
            stack.pop()
        elif literal < 0 and (text.startswith("NaN", i) or text.startswith("Infinity", i)
                              or text.startswith("-Infinity", i)):
            literal = i
        i += 1
    return (stack[-1] if stack else ""), literal


def _load(text: str, offset: int):
    try:
        doc = json.loads(text, object_pairs_hook=_Object, parse_int=float,
                         parse_constant=_NotJson)
    except json.JSONDecodeError as e:
        what = next((ours for theirs, ours in _JSON_MESSAGES if e.msg.startswith(theirs)),
                    e.msg[:1].lower() + e.msg[1:])
        if what == "expected ','":   # the C reader names the closing bracket it would accept
            what = "expected ',' or '}'" if _scan(text, e.pos)[0] == "{" else "expected ',' or ']'"
        raise PathError(f"path: malformed JSON at character {e.pos + offset + 1}: {what}") from None
    except RecursionError:
        raise PathError(f"path: JSON nesting deeper than {MAX_DEPTH}") from None
    # Depth and non-JSON constants (NaN, Infinity, which Python's json accepts), iteratively.
    stack = [(doc, 1)]
    while stack:
        v, depth = stack.pop()
        if isinstance(v, _NotJson):
            at = _scan(text, len(text))[1]
            raise PathError(f"path: malformed JSON at character {at + offset + 1}: "
                            "expected a value")
        if isinstance(v, (dict, list)):
            if depth > MAX_DEPTH:
                raise PathError(f"path: JSON nesting deeper than {MAX_DEPTH}")
            stack.extend((c, depth + 1) for c in (v.values() if isinstance(v, dict) else v))
    return doc


def _keys(obj: _Object, place: str, allowed) -> None:
    seen = set()
    for k in obj.keys_in_order:
        if k in seen:
            _fail(place, f"duplicate key '{k}'")
        seen.add(k)
    for k in obj.keys_in_order:
        if k not in allowed:
            _fail(place, f"unknown key '{k}'")


def _number(v, place: str, what: str) -> float:
    if not isinstance(v, float):
        _fail(place, f"{what}: expected a number")
    return v


def _coordinate(v, place: str, name: str) -> float:
    v = _number(v, place, name)
    if not abs(v) <= _LIMIT:
        _fail(place, f"|{name}| must be <= 1e6, got {format_number(v)}")
    return v


def _positive(v, place: str, name: str) -> float:
    v = _number(v, place, name)
    if not v > 0.0:
        _fail(place, f"{name} must be > 0, got {format_number(v)}")
    if not v <= _LIMIT:
        _fail(place, f"{name} must be <= 1e6, got {format_number(v)}")
    return v


def _tuple(v, n: int, place: str, shape: str) -> list:
    if not isinstance(v, list) or len(v) != n:
        _fail(place, f"expected {shape}")
    return v


def _pose(v, place: str) -> tuple:
    x, y, h = _tuple(v, 3, place, "[x, y, heading_deg]")
    x = _coordinate(x, place, "x")
    y = _coordinate(y, place, "y")
    h = _coordinate(h, place, "heading")
    return (x, y, h * DEG)


def _point(v, place: str) -> tuple:
    x, y = _tuple(v, 2, place, "[x, y]")
    return (_coordinate(x, place, "x"), _coordinate(y, place, "y"))


def _radius(doc, R_low: float | None) -> float:
    r = doc["radius"]
    if isinstance(r, str):
        if r != "R_low":
            _fail("", f"radius must be a number or \"R_low\", got \"{r}\"")
        if R_low is None:
            _fail("", "radius \"R_low\" needs a controller design (no R_low given)")
        if not (math.isfinite(R_low) and R_low > 0.0):
            _fail("", f"radius \"R_low\" = {format_number(R_low)} must be > 0")
        if not R_low <= _LIMIT:
            _fail("", f"radius \"R_low\" = {format_number(R_low)} must be <= 1e6")
        return float(R_low)
    return _positive(r, "", "radius")


class _Chain:
    """Segments appended end to start (docs/design.md, "Paths: segments and chaining")."""

    def __init__(self, x: float, y: float, th: float):
        self.pose = (x, y, th)
        self.start = self.pose
        self.segments = []
        self.s = 0.0

    def add(self, kappa: float, length: float) -> None:
        if len(self.segments) >= MAX_SEGMENTS:
            _fail("", f"more than {MAX_SEGMENTS} segments")
        x, y, th = self.pose
        kind = "line" if kappa == 0.0 else "arc"
        seg = Segment(kind, x, y, th, kappa, length, self.s)
        self.segments.append(seg)
        self.s = self.s + length
        self.pose = seg.end()


def _segments_form(doc, chain_start) -> _Chain:
    chain = _Chain(*chain_start)
    segs = doc["segments"]
    if not isinstance(segs, list) or not segs:
        _fail("segments", "expected a non-empty array")
    if len(segs) > MAX_SEGMENTS:
        _fail("", f"more than {MAX_SEGMENTS} segments")
    for i, el in enumerate(segs):
        place = f"segments[{i}]"
        if not isinstance(el, dict):
            _fail(place, "expected {\"line\": length} or {\"arc\": [radius, angle_deg]}")
        _keys(el, place, ("line", "arc"))
        if len(el) != 1:
            _fail(place, "expected exactly one key, 'line' or 'arc'")
        if "line" in el:
            chain.add(0.0, _positive(el["line"], place + ".line", "length"))
            continue
        place = place + ".arc"
        radius, angle = _tuple(el["arc"], 2, place, "[radius, angle_deg]")
        radius = _positive(radius, place, "radius")
        angle = _number(angle, place, "angle")
        if angle == 0.0:
            _fail(place, "angle must be != 0, got 0")
        if not abs(angle) <= _LIMIT:
            _fail(place, f"|angle| must be <= 1e6, got {format_number(angle)}")
        a = angle * DEG
        length = radius * abs(a)
        kappa = (1.0 if a > 0 else -1.0) / radius
        if not (length > 0.0 and math.isfinite(kappa)):
            _fail(place, f"radius {format_number(radius)} and angle {format_number(angle)} "
                         "give no usable arc (too small)")
        chain.add(kappa, length)
    return chain


def _leg_name(i: int, n: int) -> str:
    return f"leg {i} (waypoints[{i}] to waypoints[{(i + 1) % n}])"


def _distinct_items(doc, key: str, what: str, parse, same) -> list:
    """``doc[key]``: an array of at least 2 items, each read by ``parse``, no item the ``same``
    as the one before it (the waypoints and poses forms check their lists alike)."""
    items_in = doc[key]
    if not isinstance(items_in, list) or len(items_in) < 2:
        _fail(key, f"expected an array of at least 2 {key} {what}")
    items = [parse(p, f"{key}[{i}]") for i, p in enumerate(items_in)]
    for i in range(1, len(items)):
        if same(items[i], items[i - 1]):
            _fail(f"{key}[{i}]", f"equals {key}[{i - 1}]")
    return items


def _same_point(a, b) -> bool:
    return math.hypot(a[0] - b[0], a[1] - b[1]) <= 1e-9


def _waypoints_form(doc, r: float, closed: bool) -> _Chain:
    pts = _distinct_items(doc, "waypoints", "[x, y]", _point, _same_point)
    if closed:
        if _same_point(pts[-1], pts[0]):
            pts = pts[:-1]
        if len(pts) < 3:
            _fail("waypoints", "a closed path needs at least 3 distinct waypoints")
    n = len(pts)
    n_legs = n if closed else n - 1
    h, leg = [], []
    for i in range(n_legs):
        j = (i + 1) % n
        dx = pts[j][0] - pts[i][0]
        dy = pts[j][1] - pts[i][1]
        h.append(math.atan2(dy, dx))
        leg.append(math.hypot(dx, dy))
    # Turn and tangent length at every corner (t = 0 at the ends of an open path).
    delta = [0.0] * n
    t = [0.0] * n
    corners = range(n) if closed else range(1, n - 1)
    for i in corners:
        d = wrap_angle(h[i] - h[i - 1])   # h[-1] is the closing leg on a closed path
        if abs(d) > math.pi - 1e-9:
            _fail(f"waypoints[{i}]", "the path turns back on itself there (a 180 deg turn)")
        delta[i] = d
        t[i] = r * math.tan(abs(d) / 2.0) if d != 0.0 else 0.0
    for i in range(n_legs):
        j = (i + 1) % n
        if leg[i] - t[i] - t[j] < -1e-9:
            _fail("", f"{_leg_name(i, n)} is {format_number(leg[i])} m long but its fillets need "
                      f"{format_number(t[i] + t[j])} m")
    if closed:
        chain = _Chain(pts[0][0] + t[0] * math.cos(h[0]), pts[0][1] + t[0] * math.sin(h[0]), h[0])
    else:
        chain = _Chain(pts[0][0], pts[0][1], h[0])
    for i in range(n_legs):
        j = (i + 1) % n
        line = leg[i] - t[i] - t[j]
        if line >= 1e-9:
            chain.add(0.0, line)
        if delta[j] != 0.0:
            chain.add((1.0 if delta[j] > 0 else -1.0) / r, r * abs(delta[j]))
    return chain


class DubinsLeg(NamedTuple):
    """One leg of a poses path: from ``poses[start]`` to ``poses[goal]`` by ``word``."""

    start: int
    goal: int
    word: DubinsWord


def _same_pose(a, b) -> bool:
    return math.hypot(a[0] - b[0], a[1] - b[1]) <= 1e-9 and abs(wrap_angle(a[2] - b[2])) <= 1e-9


def plan_poses(poses, r: float, closed: bool = False):
    """The poses form's construction: (chain, legs) for poses (x, y, heading in rad).

    Each leg is planned from the end pose of the path so far (not the pose as written), so
    rounding does not accumulate; a closed path plans back to the first pose (a last pose equal
    to the first is dropped)."""
    goals = list(range(1, len(poses)))
    if closed:
        if _same_pose(poses[-1], poses[0]):
            goals = goals[:-1]
        goals.append(0)
    chain = _Chain(*poses[0])
    legs = []
    start = 0
    for g in goals:
        word = plan_dubins(chain.pose, poses[g], r)
        legs.append(DubinsLeg(start, g, word))
        for kappa, length in dubins_segments(word, r):
            chain.add(kappa, length)
        start = g
    return chain, legs


def _poses_form(doc, r: float, closed: bool) -> _Chain:
    poses = _distinct_items(doc, "poses", "[x, y, heading_deg]", _pose, _same_pose)
    chain, _ = plan_poses(poses, r, closed)
    if not chain.segments:  # only if every leg has zero length, which the checks above exclude
        _fail("poses", "the poses give an empty path")
    return chain


def parse_path(text: str, R_low: float | None = None) -> Path:
    """Parse the ``path`` parameter string: a built-in name or a JSON document.

    ``R_low`` is the value of ``"radius": "R_low"`` (eq. 10 for IsmController, R for the other
    controllers).  Raises :class:`PathError` with the FMUs' message otherwise.

    Parameters
    ----------
    text : str
        A built-in name (``paper``, ``straight``, ``circle``) or a JSON path document.
    R_low : float, optional
        The radius ``"radius": "R_low"`` stands for [m].

    Returns
    -------
    Path
        The path, with its segments and arc-length geometry.

    Raises
    ------
    PathError
        For a document the FMUs refuse, with their message.
    """
    if not isinstance(text, str):
        raise PathError(f"path: expected a string, got {type(text).__name__}")
    body = text.strip(_JSON_WS)
    if not body.startswith("{"):
        if body in BUILTIN_DOCUMENTS:
            return parse_path(BUILTIN_DOCUMENTS[body])
        raise PathError(f"path: unknown path '{body}'; known paths: "
                        f"{', '.join(BUILTIN_DOCUMENTS)}, or a JSON document starting with '{{'")
    doc = _load(body, len(text) - len(text.lstrip(_JSON_WS)))
    if not isinstance(doc, dict):
        _fail("", "the document must be a JSON object")
    _keys(doc, "", _KEYS)
    forms = [f for f in _FORMS if f in doc]
    if not forms:
        _fail("", "missing key: one of 'segments', 'waypoints', 'poses'")
    if len(forms) > 1:
        _fail("", f"keys '{forms[0]}' and '{forms[1]}' cannot be used together")
    form = forms[0]
    for k in doc.keys_in_order:
        if k not in _FORM_KEYS[form]:
            _fail("", f"key '{k}' does not belong to the {form} form")
    if _REQUIRED[form] not in doc:
        _fail("", f"missing key '{_REQUIRED[form]}'")
    closed = doc.get("closed", False)
    if not isinstance(closed, bool):
        _fail("closed", "expected true or false")
    if form == "segments":
        chain = _segments_form(doc, _pose(doc["start"], "start"))
    elif form == "waypoints":
        chain = _waypoints_form(doc, _radius(doc, R_low), closed)
    else:
        chain = _poses_form(doc, _radius(doc, R_low), closed)
    if not chain.s <= MAX_LENGTH:
        _fail("", f"length {format_number(chain.s)} m, more than 1e7 m")
    if closed:
        x0, y0, th0 = chain.start
        x1, y1, th1 = chain.pose
        miss = math.hypot(x1 - x0, y1 - y0)
        turn = abs(wrap_angle(th1 - th0))
        if not (miss <= 1e-6 and turn <= 1e-6):
            _fail("", f"closed is true but the path ends {format_number(miss)} m and "
                      f"{format_number(turn / DEG)} deg from its start")
    return Path(chain.segments, closed=closed)


def path_document(path: Path) -> str:
    """``path`` as a segments-form document (start pose, lines, arcs, ``closed``)."""
    s0 = path.segments[0]
    segs = []
    for seg in path.segments:
        if seg.kind == "line":
            segs.append({"line": seg.length})
        else:
            segs.append({"arc": [seg.radius, math.copysign(seg.length / seg.radius, seg.k) / DEG]})
    doc = {"start": [s0.x0, s0.y0, s0.th0 / DEG], "segments": segs}
    if path.closed:
        doc["closed"] = True
    return json.dumps(doc)
