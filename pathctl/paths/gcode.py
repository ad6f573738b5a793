"""G-code tool paths (the RS-274 subset that CAM writes for 3-axis work) as exact :class:`Segments`.

Read: G0 and G1 moves, G2 and G3 arcs by their centre (I, J, K; incremental as G91.1, or absolute
after G90.1) or their radius (R; negative for more than half a turn), helical arcs (the axis normal
to the plane moving with the arc), full circles, the planes G17 (XY), G18 (ZX), G19 (YZ), units G20
(inch) and G21 (mm), G90 and G91 (absolute and incremental positions), F (the feed, per minute, kept
per piece in m/s), comments in parentheses or after a semicolon, line numbers (N) and program
numbers (O). A full circle may be written without its end point (``G2 I5``, LinuxCNC's reading);
P on an arc is its number of turns (a whole number from 1). Words that only set up a machine (M,
S, T, H, D, G4 dwell, G43 tool length, G54-G59 work offsets, G40, G49, G80, G94, G61, G64, and the
P of a dwell, a G64 or an M code) are passed over; M2 and M30 end the program (what follows is not
read). Anything else is refused with its line and the word: canned cycles, cutter compensation,
rotary and extra axes (A, B, C, U, V, W, E), a number with an exponent (``X2e1``: RS-274 has
none), a feed that is not positive, a zero-radius arc, a change of work offset after the first
move, a word that is not a letter and a number.

``rapids`` says what G0 becomes: "skip" (default: a rapid only positions the tool, and one that
would leave a gap in the path is refused), "follow" (a straight piece like G1) or "refuse".
Corners (two moves that meet at an angle) cannot be followed by a frame: ``corner_radius`` > 0
(m) blends each corner between two lines by an arc of that radius tangent to both, and a corner
where an arc meets (a helix entered from a level move) by a G2 bridge over that distance on either
side; with ``corner_radius`` = 0 a corner is refused with its line.

Coordinates come out in metres. Arc end points that miss the circle by more than 0.002 mm, or
0.1 % of the radius, are refused; within that, the arc ends on its circle at the given end's angle.
I chose no third-party parser: gcodeparser reads the 3-D printer dialect (";" comments only, no
modal moves, and it passes over what it cannot read), and pygcode has had no release since 2018.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from pathctl.config import REQUIRED, Choice, Text, setting
from pathctl.exceptions import InvalidParameterError
from pathctl.paths.segments import TANGENT_TOL, ImportConfig, Piece, Segments, bridge, cross_vectors
from pathctl.paths.source import source_text

#: What G0 becomes.
RAPIDS = ("skip", "follow", "refuse")

_WORD = re.compile(r"\s*([A-Za-z])\s*([-+]?(?:\d+\.?\d*|\.\d+))")
_COMMENT = re.compile(r"\([^)]*\)")
#: Plane: (first axis, second axis, normal axis) as coordinate indices, and the centre words.
_PLANES = {17: ((0, 1, 2), "IJ"), 18: ((2, 0, 1), "KI"), 19: ((1, 2, 0), "JK")}
_PASSED = {4, 40, 43, 49, 54, 55, 56, 57, 58, 59, 61, 64, 80, 94}
_AXES = "XYZ"
#: The most moves a program may hold: each is a piece of the path and of its frame table (1e5
#: lines did not finish in 120 s); a longer program is refused at the move past it.
MAX_MOVES = 50_000
#: The words read (G, the axes, the centre, R, F, P) and passed over (line and program numbers,
#: M, S, T, H, D, L, Q: machine set-up and a canned cycle's words, refused with their G)
_LETTERS = set("GXYZIJKRFP" + "NOMSTHDLQ")
#: An O-word that opens or closes a block of LinuxCNC's programming language.
_FLOW = re.compile(
    r"\s*[Oo]\s*\S+\s+(sub|endsub|call|do|while|endwhile|if|elseif|else|endif|repeat|endrepeat"
    r"|return|break|continue)\b",
    re.IGNORECASE,
)
#: G-codes refused by name: what each stands for.
_REFUSED: tuple[tuple[tuple[float, ...], str], ...] = (
    ((41, 42, 41.1, 42.1), "cutter radius compensation"),
    (tuple(float(c) for c in range(73, 90) if c not in (75, 78, 79, 80)), "a canned cycle"),
    ((28, 28.1, 30, 30.1), "a move to a stored home position"),
    ((53,), "a move in machine coordinates"),
    ((92, 92.1, 92.2, 92.3), "a coordinate system offset"),
    ((38.2, 38.3, 38.4, 38.5), "probing"),
    ((33, 33.1, 76), "threading"),
    ((5, 5.1, 5.2, 5.3), "a spline"),
    ((10,), "setting offsets"),
)
#: An exponent right after a number ("X2e1"): RS-274 has none, and it was read as X2 and E1
_EXPONENT = re.compile(r"[eE][-+]?\d")
#: M codes after which nothing more is read (M2, M30: the program's end; LinuxCNC stops there)
_ENDS = {2, 30}
#: G codes whose P on the same line is theirs (a dwell, a blending tolerance), not an arc's turns
_OWN_P = {4, 64}
_OFFSETS = "IJK"


@dataclass(frozen=True)
class GcodeConfig(ImportConfig):
    """A G-code program's tool path (:func:`read_gcode`) placed by a work frame."""

    what = "a G-code path"
    file: str = setting(
        REQUIRED, doc="the program (relative to the scenario's folder)", check=Text()
    )
    rapids: str = setting(
        "skip",
        doc='G0 moves: "skip" (positioning only), "follow" or "refuse"',
        check=Choice(RAPIDS),
    )
    corners: str = setting(
        "blend",
        doc='"blend" (by corner_radius; refused when it is 0) or "stop": keep them, and the'
        " trapezoid pace comes to rest at each (an exact stop)",
        check=Choice(("blend", "stop")),
    )

    def build(self) -> Segments:
        """The program's path in the world (``corner_radius`` is the world's, m: the program is
        blended at corner_radius / scale, then placed)."""
        path = read_gcode(
            Path(self.file),
            rapids=self.rapids,
            corners=self.corners,
            corner_radius=self.corner_radius / self.scale,
        )
        return self.place(path)


def _fail(line: int, text: str) -> NoReturn:
    raise InvalidParameterError(f"G-code line {line}: {text}")


#: The largest coordinate, centre or radius a word may give (program units).
MAX_WORD = 1e7

#: The most characters of an unreadable word an error shows: enough to find it in the program,
#: never a file's content (a scenario naming another file as its program).
EXCERPT = 12


def _excerpt(word: str) -> str:
    """``word`` as an error shows it: quoted and escaped, cut to :data:`EXCERPT` characters."""
    return repr(word[:EXCERPT]) + ("…" if len(word) > EXCERPT else "")


def _words(text: str, line: int) -> list[tuple[str, float]]:
    """The (letter, number) words of one line, comments removed; anything else refused (the
    programming features of LinuxCNC's dialect by name)."""
    text = _COMMENT.sub(" ", text).split(";", 1)[0].strip()
    if text.startswith("%") or not text:
        return []
    flow = _FLOW.match(text)
    if flow:
        _fail(
            line,
            f"an O-word {flow.group(1).lower()} (subroutines, loops and conditionals) is not"
            " interpreted: expand it (post the program without subroutines)",
        )
    if "#" in text or "[" in text:
        _fail(
            line,
            "#parameters and [expressions] are not interpreted: write the numbers out (post the"
            " program without macros)",
        )
    out, pos = [], 0
    while pos < len(text):
        m = _WORD.match(text, pos)
        if m is None:
            rest = text[pos:].strip()
            if not rest:
                break
            _fail(
                line, f"cannot read {_excerpt(rest.split()[0])} (words are a letter and a number)"
            )
        letter, number = m.group(1).upper(), m.group(2)
        if _EXPONENT.match(text, m.end()):
            word = letter + number + text[m.end() :].split()[0]
            _fail(line, f"{_excerpt(word)}: G-code numbers have no exponent; write it out")
        if letter not in _LETTERS:
            _fail(
                line,
                f"{letter}{number} is not read: the axes are X, Y, Z (no rotary or extra axes A,"
                " B, C, U, V, W, and no extruder E)",
            )
        value = float(number)
        if letter in "XYZIJKR" and not abs(value) <= MAX_WORD:
            _fail(
                line,
                f"{_excerpt(letter + number)} is past {MAX_WORD:.0e} program units (10 km in mm):"
                " a number that overflows",
            )
        out.append((letter, value))
        pos = m.end()
    return out


def read_gcode(
    source: str | Path,
    *,
    rapids: str = GcodeConfig.rapids,
    corners: str = GcodeConfig.corners,
    corner_radius: float = GcodeConfig.corner_radius,
    start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    **deprecated: Any,
) -> Segments:
    """The tool path of a G-code program, in the program's coordinates (m; place it with a
    :class:`~pathctl.paths.segments.WorkFrame`), see the module's docstring. ``source``: a file
    or the program's text (:func:`~pathctl.paths.source.source_text`); the keywords are
    :class:`GcodeConfig`'s (``corners = "stop"`` keeps the corners, an exact stop); ``start`` is
    where the tool is before the first move (m)."""
    if "stop_at_corners" in deprecated:
        warnings.warn(
            'read_gcode(stop_at_corners=True) is deprecated: give corners="stop" (read until'
            " the next release)",
            DeprecationWarning,
            stacklevel=2,
        )
        corners = "stop" if deprecated.pop("stop_at_corners") else corners
    if deprecated:
        raise InvalidParameterError(
            f"read_gcode has no setting {', '.join(sorted(deprecated))}; its settings: rapids,"
            " corners, corner_radius, start"
        )
    GcodeConfig.check("rapids", rapids)
    GcodeConfig.check("corners", corners)
    GcodeConfig.check("corner_radius", corner_radius)
    stop_at_corners = corners == "stop"
    text, name = source_text(source, "G-code")
    try:
        pos = np.array(start, dtype=float)
        unit, absolute, absolute_centre, plane, motion, feed = 1e-3, True, False, 17, None, None
        offset: float | None = None  # the work offset (G54-G59) in use
        pieces: list[Piece] = []
        for number, raw in enumerate(text.splitlines(), start=1):
            words = _words(raw, number)
            if not words:
                continue
            gs = [v for k, v in words if k == "G"]
            ms = [v for k, v in words if k == "M"]
            values = {k: v for k, v in words if k not in "GM"}
            if "P" in values and (ms or any(round(g) in _OWN_P for g in gs)):
                values.pop("P")  # a dwell's, a blending tolerance's or an M code's P: not turns
            for g in gs:
                code = round(g, 1)
                if code in (0, 1, 2, 3):
                    motion = int(code)
                elif code in (17, 18, 19):
                    plane = int(code)
                elif code in (20, 21):
                    unit = 0.0254 if code == 20 else 1e-3
                elif code in (90, 91):
                    absolute = code == 90
                elif code in (90.1, 91.1):
                    absolute_centre = code == 90.1
                elif code not in _PASSED:
                    what = next((w for codes, w in _REFUSED if code in codes), None)
                    named = f" ({what})" if what else ""
                    _fail(
                        number,
                        f"G{g:g}{named} is not read: write the moves it stands for out (see"
                        " pathctl.paths.gcode for what is read)",
                    )
                elif 54 <= code <= 59.3:  # a work offset: its values are the machine's, not here
                    if pieces and offset != code:
                        _fail(
                            number,
                            f"G{g:g} changes the work offset after the first move, by an amount"
                            " the program does not give: split the program at it",
                        )
                    offset = code
            if "F" in values:
                if not values["F"] > 0:
                    _fail(number, f"F{values['F']:g}: a feed is a positive rate (per minute)")
                feed = values["F"] * unit / 60.0
            # an arc's line: an end point, or (a full circle, "G2 I5") only its centre or turns
            arc = motion in (2, 3) and any(w in values for w in (*_PLANES[plane][1], "P"))
            if not any(a in values for a in _AXES) and not arc:
                if any(round(m) in _ENDS for m in ms):
                    break  # M2, M30: the program ends; what follows is not read
                continue
            if motion is None:
                _fail(number, "a move before any G0, G1, G2 or G3")
            target = pos.copy()
            for i, a in enumerate(_AXES):
                if a in values:
                    target[i] = values[a] * unit + (0.0 if absolute else pos[i])
            if motion == 0:
                if rapids == "refuse" and pieces:
                    _fail(number, "a rapid move (G0) in the path, and rapids = 'refuse'")
                if rapids == "follow" and np.linalg.norm(target - pos) > 0:
                    pieces.append(replace(Piece.line_from(pos, target, None, number), rapid=True))
                elif rapids == "skip" and pieces and np.linalg.norm(target - pos) > 1e-12:
                    _fail(
                        number,
                        "a rapid move (G0) between cuts would leave a gap in the path: give"
                        " rapids = 'follow', or split the program",
                    )
            elif motion == 1:
                if np.linalg.norm(target - pos) > 1e-12:
                    pieces.append(Piece.line_from(pos, target, feed, number))
            else:
                pieces.append(
                    _arc(pos, target, values, motion, plane, unit, absolute_centre, feed, number)
                )
            pos = pieces[-1].end() if pieces and motion != 0 else target
            if len(pieces) > MAX_MOVES:
                _fail(number, f"the program has more than {MAX_MOVES} moves: split it")
            if any(round(m) in _ENDS for m in ms):
                break  # M2, M30 after a move on their line: the program ends there
        if not pieces:
            raise InvalidParameterError("the G-code program has no cutting move (G1, G2, G3)")
        if stop_at_corners:  # kept: a C0 path that a rest-to-rest pace stops on at each corner
            return Segments(pieces)
        return Segments(blend_corners(pieces, corner_radius, "G-code lines"))
    except InvalidParameterError as exc:  # which program: the file's name, or "the G-code text"
        raise InvalidParameterError(f"{name}: {exc}") from None


def _arc(
    pos: np.ndarray,
    target: np.ndarray,
    values: dict[str, float],
    motion: int,
    plane: int,
    unit: float,
    absolute_centre: bool,
    feed: float | None,
    line: int,
) -> Piece:
    """The helical arc of a G2 (clockwise) or G3 move in ``plane``."""
    (a, b, n), centre_words = _PLANES[plane]
    p = np.array([pos[a], pos[b]])
    q = np.array([target[a], target[b]])
    ccw = motion == 3
    if "R" in values:
        r = values["R"] * unit
        chord = q - p
        d = float(np.linalg.norm(chord))
        if d < 1e-12:
            _fail(
                line, "an R arc needs distinct start and end points (a full circle takes I, J, K)"
            )
        if d > 2 * abs(r) * (1 + 1e-9) + 2e-6:
            _fail(line, f"R = {values['R']:g} is less than half the chord ({d / unit / 2:g})")
        h = math.sqrt(max(r * r - d * d / 4, 0.0))
        left = np.array([-chord[1], chord[0]]) / d
        side = 1.0 if (r > 0) == ccw else -1.0  # the centre's side of the chord
        c = 0.5 * (p + q) + side * h * left
    else:
        offsets = [values.get(w, 0.0) * unit for w in centre_words]
        if not any(w in values for w in centre_words):
            _fail(line, f"G{motion} needs its centre ({'/'.join(centre_words)}) or R")
        c = np.array(offsets) + (0.0 if absolute_centre else p)
    radius = float(np.linalg.norm(p - c))
    miss = abs(float(np.linalg.norm(q - c)) - radius)
    if radius < 1e-12:
        _fail(line, f"G{motion}'s centre is its start point: an arc of zero radius")
    if miss > max(2e-6, 1e-3 * radius):
        _fail(line, f"the arc's end misses its circle by {miss / unit:.4g} (program units)")
    theta0 = math.atan2(p[1] - c[1], p[0] - c[0])
    theta1 = math.atan2(q[1] - c[1], q[0] - c[0])
    sweep = (theta1 - theta0) % (2 * math.pi) if ccw else -((theta0 - theta1) % (2 * math.pi))
    if float(np.linalg.norm(q - p)) < 1e-9:  # the same point in the plane: a full turn
        sweep = 2 * math.pi if ccw else -2 * math.pi
    turns = values.get("P", 1.0)
    if turns != int(turns) or turns < 1:
        _fail(line, f"P{turns:g}: an arc's P is its number of turns, a whole number from 1")
    turns = int(turns)
    sweep += math.copysign(2 * math.pi * (turns - 1), sweep)
    axes = np.eye(3)
    normal = axes[n]  # (e1, e2, n) right-handed in each plane: X Y Z, Z X Y, Y Z X
    centre = np.zeros(3)
    centre[a], centre[b], centre[n] = c[0], c[1], pos[n]
    rise = float(target[n] - pos[n])
    length = math.hypot(radius * sweep, rise)
    return Piece(
        pos.copy(), length, None, centre, normal, axes[a], radius, theta0, sweep, rise, feed, line
    )


def blend_corners(pieces: list[Any], radius: float, where_word: str = "lines") -> list[Any]:
    """The pieces with their corners blended, or the first corner refused (``radius`` = 0): between
    two lines by the arc of ``radius`` (m) tangent to both (G1); where an arc meets, by cutting
    ``radius`` (at most half of either piece) off both sides and joining them with a G2 bridge
    (:func:`~pathctl.paths.segments.bridge`)."""
    out = [pieces[0]]
    for nxt in pieces[1:]:
        prev = out[-1]
        t0 = prev.jet(np.array([prev.length]), 1)[1, 0]
        t1 = nxt.jet(np.array([0.0]), 1)[1, 0]
        turn = math.atan2(float(np.linalg.norm(cross_vectors(t0, t1))), float(t0 @ t1))
        if turn <= TANGENT_TOL:
            out.append(nxt)
            continue
        where = (
            f"a corner of {math.degrees(turn):.3g}° between {where_word} {prev.line} and {nxt.line}"
        )
        if radius <= 0:
            raise InvalidParameterError(
                f"{where}; blend the corners (corner_radius > 0) or remove them"
            )
        if turn > math.pi - 1e-6:
            raise InvalidParameterError(f"{where} turns back on itself; it cannot be blended")
        if prev.direction is None or nxt.direction is None:  # an arc: a G2 bridge
            cut = min(radius, 0.5 * prev.length, 0.5 * nxt.length)
            out.pop()
            head, tail = prev.trimmed(0.0, cut), nxt.trimmed(cut, 0.0)
            out += [head, bridge(head, tail, nxt.line), tail]
            continue
        cut = radius * math.tan(turn / 2)
        if cut > prev.length or cut > nxt.length:
            raise InvalidParameterError(f"corner_radius {radius:g} m is too large for {where}")
        corner = prev.start + prev.length * prev.direction
        a = corner - cut * t0
        normal = t1 - (t1 @ t0) * t0
        normal /= np.linalg.norm(normal)
        axis = cross_vectors(t0, normal)  # the arc turns counter-clockwise about t0 × normal
        centre = a + radius * normal
        e1 = -normal
        out.pop()
        if prev.length - cut > 1e-12:
            out.append(
                replace(Piece.line_from(prev.start, a, prev.feed, prev.line), rapid=prev.rapid)
            )
        feed = prev.feed if nxt.rapid else nxt.feed  # a blend into or out of a rapid: the cut's
        out.append(
            Piece(
                a,
                radius * turn,
                None,
                centre,
                axis,
                e1,
                radius,
                0.0,
                turn,
                0.0,
                feed,
                nxt.line,
                prev.rapid and nxt.rapid,
            )  # fmt: skip
        )
        b = corner + cut * t1
        rest = nxt.length - cut
        if rest > 1e-12:
            line = Piece.line_from(b, b + rest * nxt.direction, nxt.feed, nxt.line)
            out.append(replace(line, rapid=nxt.rapid))
    return out


def read_gcode_file(path: str | Path, **options: Any) -> Segments:
    """Deprecated: :func:`read_gcode` takes a file as it takes text (read until the next
    release)."""
    warnings.warn(
        "read_gcode_file(path) is deprecated: read_gcode(Path(path)) reads a file",
        DeprecationWarning,
        stacklevel=2,
    )
    return read_gcode(Path(path), **options)
