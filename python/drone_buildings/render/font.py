"""The text drawn on the pictures: a 3 x 5 bitmap font, and the status line both views show.

A bitmap font in numpy keeps the pictures free of a font file or a drawing library, and
draws the same pixels on every machine, so frames can be compared exactly in the tests.
"""

from __future__ import annotations

import numpy as np

TEXT = np.array([20, 20, 20], dtype=np.uint8)
TEXT_BOX = np.array([250, 250, 245], dtype=np.uint8)

# A 3 x 5 bitmap font: each glyph is five rows of three bits, the top row first.
_GLYPHS = {
    "0": "111101101101111",
    "1": "010110010010111",
    "2": "111001111100111",
    "3": "111001111001111",
    "4": "101101111001001",
    "5": "111100111001111",
    "6": "111100111101111",
    "7": "111001010010010",
    "8": "111101111101111",
    "9": "111101111001111",
    ".": "000000000000010",
    "-": "000000111000000",
    ":": "000010000010000",
    "/": "001001010100100",
    " ": "000000000000000",
    "=": "000111000111000",
    "A": "010101111101101",
    "B": "110101110101110",
    "C": "011100100100011",
    "D": "110101101101110",
    "E": "111100110100111",
    "F": "111100110100100",
    "G": "011100101101011",
    "H": "101101111101101",
    "I": "111010010010111",
    "J": "001001001101010",
    "K": "101101110101101",
    "L": "100100100100111",
    "M": "101111111101101",
    "N": "110101101101101",
    "O": "010101101101010",
    "P": "110101110100100",
    "Q": "010101101110011",
    "R": "110101110101101",
    "S": "011100010001110",
    "T": "111010010010010",
    "U": "101101101101111",
    "V": "101101101101010",
    "W": "101101111111101",
    "X": "101101010101101",
    "Y": "101101010010010",
    "Z": "111001010100111",
}
_FONT = {c: np.array([int(b) for b in bits], dtype=bool).reshape(5, 3) for c, bits in _GLYPHS.items()}


def draw_text(
    img: np.ndarray,
    text: str,
    col: int,
    row: int,
    scale: int = 2,
    color: np.ndarray = TEXT,
    box: np.ndarray | None = TEXT_BOX,
) -> None:
    """Writes ``text`` (upper-cased; digits, A-Z and ``.-:/=``) into ``img`` with its top-left
    corner at pixel (``col``, ``row``), each font dot ``scale`` px, on a light box."""
    text = text.upper()
    h, w = img.shape[:2]
    cw = 4 * scale  # 3 dots and a gap
    if box is not None:
        r0, r1 = max(row - scale, 0), min(row + 6 * scale, h)
        c0, c1 = max(col - scale, 0), min(col + cw * len(text) + scale, w)
        if r0 < r1 and c0 < c1:
            img[r0:r1, c0:c1] = (img[r0:r1, c0:c1].astype(np.uint16) + 3 * box.astype(np.uint16)) // 4
    for k, ch in enumerate(text):
        glyph = _FONT.get(ch)
        if glyph is None:
            continue
        dots = np.kron(glyph, np.ones((scale, scale), dtype=bool))
        r0, c0 = row, col + k * cw
        r1, c1 = min(r0 + dots.shape[0], h), min(c0 + dots.shape[1], w)
        if r0 >= h or c0 >= w or r0 < 0 or c0 < 0:
            continue
        img[r0:r1, c0:c1][dots[: r1 - r0, : c1 - c0]] = color


def status_text(time_s: float | None, position: np.ndarray, velocity: np.ndarray | None) -> str:
    """The text line of both views: time (s), altitude (m), speed (m/s)."""
    parts = []
    if time_s is not None:
        parts.append(f"T {time_s:5.1f} S")
    parts.append(f"ALT {float(position[2]):5.1f} M")
    if velocity is not None:
        parts.append(f"SPEED {float(np.linalg.norm(velocity[:3])):4.1f} M/S")
    return "  ".join(parts)
