"""Antialiased lines drawn in numpy: the top view's trail, planned path, rays and heading, and
its scale bar's ticks."""

from __future__ import annotations

import numpy as np


def aa_polyline(img: np.ndarray, px: np.ndarray, color: np.ndarray, alpha: float = 1.0) -> None:
    """An antialiased polyline through the pixel points ``px`` ((N, 2) col, row; pixel (i, j)
    is the square [i, i + 1) x [j, j + 1)): Xiaolin Wu's lines, each step along the major axis
    covering the two pixels nearest the line with weights that sum to one, blended into ``img``
    (the largest cover wins where segments meet)."""
    px = np.asarray(px, dtype=np.float64) - 0.5  # pixel centres at integers
    if len(px) < 2:
        return
    h, w = img.shape[:2]
    a, d = px[:-1], np.diff(px, axis=0)
    keep = np.isfinite(a).all(axis=1) & np.isfinite(d).all(axis=1)
    a, d = a[keep], d[keep]
    if len(a) == 0:
        return
    # every segment at once: sample k of segment i at t = k / (n_i - 1) along it
    steep = np.abs(d[:, 1]) > np.abs(d[:, 0])
    major = np.where(steep, d[:, 1], d[:, 0])
    minor = np.where(steep, d[:, 0], d[:, 1])
    a_major = np.where(steep, a[:, 1], a[:, 0])
    a_minor = np.where(steep, a[:, 0], a[:, 1])
    # (a segment far longer than the picture is sampled no finer than 4 (w + h) steps)
    n = np.minimum(np.ceil(np.abs(major)), 4 * (w + h)).astype(np.int64) + 1
    seg = np.repeat(np.arange(len(a)), n)
    k = np.arange(len(seg)) - np.repeat(np.cumsum(n) - n, n)
    t = k / np.maximum(n[seg] - 1, 1)
    m0 = np.round(a_major[seg] + t * major[seg])
    slope = np.divide(minor, major, out=np.zeros_like(minor), where=major != 0)
    q = a_minor[seg] + (m0 - a_major[seg]) * slope[seg]
    lo = np.floor(q)
    f = q - lo
    st = steep[seg]
    mi = np.concatenate([lo, lo + 1.0])
    mm = np.concatenate([m0, m0])
    s2 = np.concatenate([st, st])
    r = np.where(s2, mm, mi).astype(np.int64)
    c = np.where(s2, mi, mm).astype(np.int64)
    k = np.concatenate([1.0 - f, f]) * alpha
    ok = (r >= 0) & (r < h) & (c >= 0) & (c < w) & (k > 0)
    r, c, k = r[ok], c[ok], k[ok]
    if len(r) == 0:
        return
    r0, r1, c0, c1 = r.min(), r.max() + 1, c.min(), c.max() + 1
    cov = np.zeros((r1 - r0, c1 - c0), dtype=np.float32)
    np.maximum.at(cov, (r - r0, c - c0), k.astype(np.float32))
    region = img[r0:r1, c0:c1].astype(np.float32)
    region += (color.astype(np.float32) - region) * cov[..., None]
    img[r0:r1, c0:c1] = np.round(region).astype(np.uint8)
