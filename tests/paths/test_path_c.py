"""The C path modules (fmu_src/lib/path_geometry.c, json_reader.c, path_format.c, dubins.c)
outside an FMU, through the driver tests/c/path_harness.c: the C parser against the Python
reference (ism_controller.paths) segment by segment, the Dubins words against their goals, and a
fuzz run of the parser.

The driver is compiled with AddressSanitizer and UBSan where gcc has them, so an out-of-bounds
read or an uninitialised use in the parser fails the test instead of passing by luck.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, missing
from fuzz_fmi import SANITIZE_FLAGS
from ism_controller.design import R_low as design_R_low
from ism_controller.paths import PathError, parse_path, plan_dubins, random_path_document

LIB = ROOT / "fmu_src" / "lib"
SOURCES = [ROOT / "tests" / "c" / "path_harness.c", LIB / "path_geometry.c", LIB / "json_reader.c",
           LIB / "path_format.c", LIB / "dubins.c", LIB / "path_follower.c"]
R_LOW = design_R_low(0.8, 0.182, 1.0)  # the paper's design
SANITIZER_ENV = {"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0:exitcode=86",
                 "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1:exitcode=87"}


def _compile(out: Path, flags: list[str]) -> bool:
    cmd = ["gcc", "-std=c99", "-g", "-O1", "-Wall", "-Wextra", "-Werror", *flags, f"-I{LIB}",
           *map(str, SOURCES), "-lm", "-o", str(out)]
    return subprocess.run(cmd, capture_output=True).returncode == 0


_BUILT: dict[str, Path] = {}  # the one driver of the session, for every module that uses it


@pytest.fixture(scope="session")
def harness(tmp_path_factory) -> Path:
    """The driver, compiled once per session however many test modules import this fixture."""
    if "harness" not in _BUILT:
        _BUILT["harness"] = _build_harness(tmp_path_factory)
    return _BUILT["harness"]


def _build_harness(tmp_path_factory) -> Path:
    if shutil.which("gcc") is None:
        missing("gcc is needed to build tests/c/path_harness.c")
    out = tmp_path_factory.mktemp("harness") / "path_harness"
    if _compile(out, list(SANITIZE_FLAGS)):
        # LeakSanitizer needs ptrace, which some containers forbid: keep it only if it runs.
        probe = subprocess.run([str(out), "parse", "1", "summary"], input=b"5\npaper",
                               capture_output=True, env={**os.environ, **SANITIZER_ENV})
        if probe.returncode != 0:
            SANITIZER_ENV["ASAN_OPTIONS"] = "detect_leaks=0:exitcode=86"
        return out
    assert _compile(out, []), "tests/c/path_harness.c does not compile"
    return out


def _run(harness: Path, args: list[str], stdin: bytes, timeout: float = 120.0) -> list[str]:
    proc = subprocess.run([str(harness), *args], input=stdin, capture_output=True,
                          timeout=timeout, env={**os.environ, **SANITIZER_ENV})
    assert proc.returncode == 0, proc.stderr.decode(errors="replace")[-3000:]
    return proc.stdout.decode().splitlines()


def _records(docs: list[str]) -> bytes:
    out = bytearray()
    for d in docs:
        b = d.encode()
        out += f"{len(b)}\n".encode() + b
    return bytes(out)


def c_parse(harness: Path, docs: list[str], R_low: float = math.nan, full: bool = True) -> list:
    """Per document ("ok", n, closed, length, R_hat_min, index, segments) or ("err", message)."""
    lines = iter(_run(harness, ["parse", repr(R_low), "full" if full else "summary"],
                      _records(docs)))
    results = []
    for line in lines:
        if line.startswith("ERR "):
            results.append(("err", line[4:]))
            continue
        tag, n, closed, length, r_min, index = line.split()
        assert tag == "OK"
        segs = [tuple(map(float, next(lines).split())) for _ in range(int(n) if full else 0)]
        results.append(("ok", int(n), closed == "1", float(length), float(r_min), int(index), segs))
    assert len(results) == len(docs)
    return results


def py_parse(doc: str, R_low: float | None = None):
    try:
        p = parse_path(doc, R_low=R_low)
    except PathError as e:
        return ("err", str(e))
    segs = [(s.x0, s.y0, s.th0, s.k, s.length, s.s0) for s in p.segments]
    index = -1 if p.min_radius_segment is None else p.min_radius_segment
    return ("ok", len(segs), p.closed, p.length, p.min_radius, index, segs)


FORMS = [(form, closed) for form in ("segments", "waypoints", "poses") for closed in (False, True)]


@pytest.mark.parametrize("form,closed", FORMS)
def test_c_parser_builds_the_segments_of_the_python_reference(harness, form, closed):
    """Random documents of every form: the same segments (same operations in the same order,
    docs/design.md, Paths), and "R_low" resolved the same way."""
    rng = np.random.default_rng(100 + FORMS.index((form, closed)))
    # (closed polygons of 3 corners often fail in the generator: ask for 4 or more)
    docs = [random_path_document(rng, R_LOW, form=form, closed=closed,
                                 n_segments=int(rng.integers(8 if closed else 3, 30)))
            for _ in range(40)]
    if form != "segments":  # the same documents asking for the tightest radius
        docs += [json.dumps({**json.loads(d), "radius": "R_low"}) for d in docs[:10]]
    got = c_parse(harness, docs, R_low=R_LOW)
    for doc, c in zip(docs, got):
        want = py_parse(doc, R_low=R_LOW)
        if want[0] == "err":  # "R_low" fillets may not fit every leg: then both refuse alike
            assert c == want, doc
            continue
        assert c[0] == "ok", (c, doc)
        assert c[1:3] == want[1:3] and c[5] == want[5], doc
        assert c[3:5] == pytest.approx(want[3:5], rel=1e-12), doc
        # every segment; the segments form bit for bit (the same operations), the other forms
        # to rounding: C's hypot and Python's math.hypot may differ in the last bit
        exact = form == "segments" and not closed
        for cs, ws in zip(c[6], want[6]):
            assert cs == (ws if exact else pytest.approx(ws, rel=1e-12, abs=1e-12)), doc


# Each a document the spec refuses, with (a part of) the message both languages give.
REFUSALS = [
    ('{"start": [0, 0, 0], "segments": [{"line": 1}, {"arc": [-1, 90]}]}',
     "path: segments[1].arc: radius must be > 0, got -1"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1}], "raduis": 2}', "path: unknown key 'raduis'"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1}], "closed": true}',
     "path: closed is true but the path ends 1 m and 0 deg from its start"),
    ('{"waypoints": [[0, 0], [1, 0], [1, 1], [0, 1]], "radius": 0.8}',
     "path: leg 1 (waypoints[1] to waypoints[2]) is 1 m long but its fillets need 1.6 m"),
    ('{"waypoints": [[0, 0], [1, 0], [1, 0]], "radius": 0.5}', "path: waypoints[2]: equals waypoints[1]"),
    ('{"waypoints": [[0, 0], [1, 0], [0, 0]], "radius": 0.5}',
     "path: waypoints[1]: the path turns back on itself there (a 180 deg turn)"),
    ('{"poses": [[0, 0, 0], [0, 0, 360]], "radius": 1}', "path: poses[1]: equals poses[0]"),
    ('{"poses": [[0, 0, 0], [3, 0, 0]], "radius": "R_low"}',
     'path: radius "R_low" needs a controller design (no R_low given)'),
    ('{"poses": [[0, 0, 0], [3, 0, 0]], "radius": "tight"}',
     'path: radius must be a number or "R_low", got "tight"'),
    ('{"start": [0, 0, 0], "poses": [[0, 0, 0], [3, 0, 0]], "radius": 1}',
     "path: key 'start' does not belong to the poses form"),
    ('{"segments": [{"line": 1}], "waypoints": [[0, 0], [1, 0]]}',
     "path: keys 'segments' and 'waypoints' cannot be used together"),
    ('{"segments": [{"line": 1}], "segments": []}', "path: duplicate key 'segments'"),
    ('{"start": [2e6, 0, 0], "segments": [{"line": 1}]}', "path: start: |x| must be <= 1e6, got 2e+06"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1e999}]}',
     "path: segments[0].line: length must be <= 1e6, got inf"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1, "arc": [1, 1]}]}',
     "path: segments[0]: expected exactly one key, 'line' or 'arc'"),
    ('{"start": [0, 0, 0], "segments": [{"arc": [1, 0]}]}', "path: segments[0].arc: angle must be != 0, got 0"),
    ('{"start": [0, 0, 0], "segments": [{"arc": [1e-300, 1e-300]}]}',
     "path: segments[0].arc: radius 1e-300 and angle 1e-300 give no usable arc (too small)"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1}], "closed": 1}', "path: closed: expected true or false"),
    ('{"start": [0, 0], "segments": [{"line": 1}]}', "path: start: expected [x, y, heading_deg]"),
    ('{"start": [0, 0, 0], "segments": [{"line": "1"}]}', "path: segments[0].line: length: expected a number"),
    ('{"radius": 1}', "path: missing key: one of 'segments', 'waypoints', 'poses'"),
    ('{"segments": [{"line": 1}]}', "path: missing key 'start'"),
    ('{"start": [0, 0, 0], "segments": [' + ", ".join(['{"line": 1e6}'] * 11) + "]}",
     "path: length 1.1e+07 m, more than 1e7 m"),
    ("nowhere", "path: unknown path 'nowhere'; known paths: paper, straight, circle, or a JSON "
                "document starting with '{'"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1}]', "path: malformed JSON at character 47: "),
    ('  {"start": [0, 0, 0] "segments": []}', "path: malformed JSON at character 23: "),
    ('{"start": [0, 0, 0], "segments": [{"line": 1.}]}', "path: malformed JSON at character 45: "),
    ('{"start": [0, 0, 0], "segments": [{"line": 1}]} x', "path: malformed JSON at character 49: "),
    ('{"a": ' + "[" * 20 + "]" * 20 + "}", "path: JSON nesting deeper than 16"),
]


def test_refusals_name_the_place_in_both_languages(harness):
    got = c_parse(harness, [doc for doc, _ in REFUSALS], full=False)
    for (doc, message), c in zip(REFUSALS, got):
        want = py_parse(doc)
        assert c[0] == want[0] == "err", (doc, c, want)
        if message.endswith(": "):  # JSON syntax: the wording after the position may differ
            assert c[1].startswith(message) and want[1].startswith(message), (doc, c, want)
        else:
            assert c[1] == want[1] == message, (doc, c, want)


def test_a_100000_segment_document_is_the_limit(harness):
    body = ", ".join(['{"line": 0.01}'] * 100000)
    doc = '{"start": [0, 0, 0], "segments": [' + body + "]}"
    over = '{"start": [0, 0, 0], "segments": [' + body + ', {"line": 0.01}]}'
    ok, refused = c_parse(harness, [doc, over], full=False)
    assert ok[:3] == ("ok", 100000, False) and ok[3] == pytest.approx(1000.0, rel=1e-9)
    assert refused == ("err", "path: more than 100000 segments")


def _dubins_cases(rng, n):
    cases = []
    for _ in range(n):
        start = rng.uniform(-5, 5, 2).tolist() + [float(rng.uniform(-math.pi, math.pi))]
        # about a quarter of the goals within 2 r of the start, where RLR and LRL are feasible
        spread = 1.5 if rng.random() < 0.25 else 8.0
        goal = (np.array(start[:2]) + rng.uniform(-spread, spread, 2)).tolist()
        goal.append(float(rng.uniform(-3 * math.pi, 3 * math.pi)))
        cases.append((start, goal, float(rng.uniform(0.3, 2.0))))
    return cases


def test_every_dubins_word_ends_at_the_goal_and_the_shortest_is_the_reference_word(harness):
    """Each feasible word's pieces, chained by the C segment code, end at the goal (1e-9) and
    equal the Python reference's pieces; the C choice is the Python choice (the minimum)."""
    from ism_controller.paths import dubins_words

    rng = np.random.default_rng(5)
    cases = _dubins_cases(rng, 400)
    stdin = "".join(" ".join(repr(v) for v in (*s, *g, r)) + "\n" for s, g, r in cases).encode()
    lines = iter(_run(harness, ["dubins"], stdin))
    from ism_controller.dubins import WORDS

    feasible = dict.fromkeys(WORDS, 0)
    worst = 0.0
    for start, goal, r in cases:
        words = dubins_words(start, goal, r)
        for ref in words:
            name, ok, t, p, q, x, y, th = next(lines).split()
            assert name == ref.word and (ok == "1") == ref.feasible, (start, goal, r, name)
            if not ref.feasible:
                continue
            feasible[name] += 1
            pieces = (float(t), float(p), float(q))
            assert pieces == pytest.approx(ref.pieces, rel=1e-12, abs=1e-12)
            miss = max(abs(float(x) - goal[0]), abs(float(y) - goal[1]),
                       abs(math.remainder(float(th) - goal[2], 2 * math.pi)))
            worst = max(worst, miss)
        best = next(lines).split()
        assert best == ["best", plan_dubins(start, goal, r).word]
        feasible_totals = [sum(w.pieces) for w in words if w.feasible]
        assert sum(plan_dubins(start, goal, r).pieces) == min(feasible_totals)
    assert worst < 1e-9
    assert min(feasible.values()) > 20  # every word was feasible, and checked, many times


def _mutations(rng, docs, n):
    """Random edits of valid documents plus random token soup, ASCII only (so the C byte
    position and the Python character position of a syntax error are the same number)."""
    tokens = ['{', '}', '[', ']', ',', ':', '"', '"line"', '"arc"', '"start"', '"segments"',
              '"waypoints"', '"poses"', '"radius"', '"closed"', '"R_low"', 'true', 'false',
              'null', '0', '-1', '1e999', '1e-400', '-0', '0.5', '1.', '.5', '01', '1e', 'NaN',
              'Infinity', '\\u00e9', '\\ud800', '\\', '\t', '\n', ' ', '"\\u0072adius"']
    out = []
    for _ in range(n):
        kind = rng.random()
        if kind < 0.15:
            out.append("".join(rng.choice(tokens) for _ in range(int(rng.integers(1, 40)))))
            continue
        text = docs[int(rng.integers(len(docs)))]
        for _ in range(int(rng.integers(1, 4))):
            i = int(rng.integers(0, len(text) + 1))
            op = rng.random()
            if op < 0.3:  # delete a span
                text = text[:i] + text[i + int(rng.integers(1, 8)):]
            elif op < 0.6:  # insert a token
                text = text[:i] + str(rng.choice(tokens)) + text[i:]
            elif op < 0.8:  # replace one character
                text = text[:i] + chr(int(rng.integers(32, 127))) + text[i + 1:]
            elif op < 0.9:  # truncate
                text = text[:i]
            else:  # duplicate a span
                j = int(rng.integers(i, len(text) + 1))
                text = text[:j] + text[i:j] + text[j:]
        out.append(text)
    out.append("{" + '"a": [' * 5000)  # deep nesting: bounded recursion, no stack overflow
    out.append('{"start": [0, 0, 0], "segments": [{"line": ' + "9" * 5000 + "}]}")  # long number
    out.append("{" + ", ".join(f'"k{i}": 1' for i in range(20000)) + ', "k0": 2}')  # many keys
    return out


@pytest.mark.slow
@pytest.mark.sanitizer
def test_fuzzed_documents_never_crash_and_every_refusal_has_a_message(harness):
    """3000 mutated and random documents (fixed seed) through the sanitized C parser in a
    subprocess with a timeout: no crash, no hang, no sanitizer report; every refusal has a
    message, and C and Python agree on accepting and on the message (up to the wording of a
    JSON syntax error, and Python's own message for NaN/Infinity, which json would accept)."""
    rng = np.random.default_rng(2024)
    seeds = [random_path_document(rng, R_LOW, form=f, closed=c, n_segments=8) for f, c in FORMS]
    seeds += ['{"start": [0, 0, 0], "segments": [{"line": 1}, {"arc": [1, -90]}], "closed": false}',
              '{"waypoints": [[0, 0], [3, 0], [3, 3]], "radius": "R_low", "closed": false}']
    docs = _mutations(rng, seeds, 3000)
    got = c_parse(harness, docs, R_low=R_LOW, full=False)
    for doc, c in zip(docs, got):
        if c[0] == "err":
            assert c[1].startswith("path: ") and len(c[1]) > len("path: "), (doc, c)
        want = py_parse(doc, R_low=R_LOW)
        assert c[0] == want[0], (doc, c, want)
        if want[0] == "err":  # C logs user text in printable ASCII, '?' for each other byte
            want = ("err", "".join(ch if " " <= ch <= "~" else
                                   "?" * len(ch.encode("utf-8", "surrogatepass")) for ch in want[1]))
        if c[0] == "ok":
            assert c[1:3] == want[1:3] and c[5] == want[5], doc
            assert c[3:5] == pytest.approx(want[3:5], rel=1e-12), doc
        elif "NaN" in doc or "Infinity" in doc or "nesting" in want[1] + c[1]:
            pass  # Python's json reads NaN/Infinity and nests deeper before it refuses
        elif want[1].startswith("path: unknown path '"):
            # C logs a name in printable ASCII ('?' for others) and shortens it after 200
            name = "".join(ch if " " <= ch <= "~" else "?" for ch in doc.strip(" \t\n\r"))
            name = name if len(name) <= 200 else name[:200] + "..."  # and shortens it
            assert c[1] == want[1].replace(want[1][20:want[1].rindex("'; known")], name), doc
        elif want[1].startswith("path: malformed JSON at character "):
            prefix = want[1].split(": ")[1]
            assert c[1].split(": ")[1] == prefix, (doc, c, want)
        else:
            assert c[1] == want[1], (doc, c, want)
    assert sum(c[0] == "err" for c in got) > 1000 and sum(c[0] == "ok" for c in got) > 50


def test_numbers_do_not_depend_on_the_importers_locale(harness, tmp_path):
    """An importer may set LC_NUMERIC to a locale whose decimal point is ',' (strtod would then
    read "1.5" as 1): the parser gives the same path as in the C locale."""
    if shutil.which("localedef") is None:
        pytest.skip("localedef is needed to build a locale with a decimal comma")
    made = subprocess.run(["localedef", "-i", "de_DE", "-f", "UTF-8", str(tmp_path / "de_DE.UTF-8")],
                          capture_output=True)
    if not (tmp_path / "de_DE.UTF-8").is_dir():
        pytest.skip(f"cannot build the de_DE locale: {made.stderr.decode()[-200:]}")
    rng = np.random.default_rng(12)
    docs = [random_path_document(rng, R_LOW, form=f, closed=c, n_segments=12) for f, c in FORMS]
    stdin = _records(docs)
    env = {**os.environ, **SANITIZER_ENV, "LOCPATH": str(tmp_path),
           "PATH_HARNESS_LOCALE": "de_DE.UTF-8"}
    proc = subprocess.run([str(harness), "parse", "nan", "full"], input=stdin,
                          capture_output=True, timeout=60, env=env)
    assert proc.returncode == 0 and "decimal point ','" in proc.stderr.decode()
    plain = _run(harness, ["parse", "nan", "full"], stdin)
    # the harness prints with the locale's decimal point too
    assert proc.stdout.decode().replace(",", ".").splitlines() == plain
    assert all(line.startswith("OK") for line in plain if line[:2] in ("OK", "ER"))
