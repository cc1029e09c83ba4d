#!/usr/bin/env python3
"""Independent reference values for tests/noise.rs.

A plain-Python (float64) transcription of Stefan Gustavson's SimplexNoise1234 as openFrameworks
ships it in ofNoise.h (_slang_library_noise1/2/3: grad1/grad2/grad3, Perlin's permutation, scale
0.25 / 40 / 32), written from that C source, not from stormsea's Rust. Lattice indices wrap
with & 255 (SCENE.md). Run it to regenerate the table in tests/noise.rs:

    python3 tests/reference/simplex_ref.py
"""
import math

P = [151,160,137,91,90,15,131,13,201,95,96,53,194,233,7,225,140,36,103,30,69,142,8,99,37,240,21,10,
23,190,6,148,247,120,234,75,0,26,197,62,94,252,219,203,117,35,11,32,57,177,33,88,237,149,56,87,174,
20,125,136,171,168,68,175,74,165,71,134,139,48,27,166,77,146,158,231,83,111,229,122,60,211,133,230,
220,105,92,41,55,46,245,40,244,102,143,54,65,25,63,161,1,216,80,73,209,76,132,187,208,89,18,169,200,
196,135,130,116,188,159,86,164,100,109,198,173,186,3,64,52,217,226,250,124,123,5,202,38,147,118,126,
255,82,85,212,207,206,59,227,47,16,58,17,182,189,28,42,223,183,170,213,119,248,152,2,44,154,163,70,
221,153,101,155,167,43,172,9,129,22,39,253,19,98,108,110,79,113,224,232,178,185,112,104,218,246,97,
228,251,34,242,193,238,210,144,12,191,179,162,241,81,51,145,235,249,14,239,107,49,192,214,31,181,
199,106,157,184,84,204,176,115,121,50,45,127,4,150,254,138,236,205,93,222,114,67,29,24,72,243,141,
128,195,78,66,215,61,156,180]
assert len(P) == 256
perm = P + P

def grad1(h, x):
    h &= 15
    g = 1.0 + (h & 7)
    return -g * x if h & 8 else g * x

def grad2(h, x, y):
    h &= 7
    u, v = (x, y) if h < 4 else (y, x)
    return (-u if h & 1 else u) + (-2.0 * v if h & 2 else 2.0 * v)

def grad3(h, x, y, z):
    h &= 15
    u = x if h < 8 else y
    v = y if h < 4 else (x if h in (12, 14) else z)
    return (-u if h & 1 else u) + (-v if h & 2 else v)

def noise1(x):
    i0 = math.floor(x); x0 = x - i0; x1 = x0 - 1.0
    t0 = (1.0 - x0 * x0) ** 2; t1 = (1.0 - x1 * x1) ** 2
    return 0.25 * (t0 * t0 * grad1(perm[i0 & 255], x0) + t1 * t1 * grad1(perm[(i0 + 1) & 255], x1))

def noise2(x, y):
    F2 = 0.5 * (math.sqrt(3.0) - 1.0); G2 = (3.0 - math.sqrt(3.0)) / 6.0
    s = (x + y) * F2
    i = math.floor(x + s); j = math.floor(y + s)
    t = (i + j) * G2
    x0 = x - (i - t); y0 = y - (j - t)
    i1, j1 = (1, 0) if x0 > y0 else (0, 1)
    pts = [(x0, y0, 0, 0), (x0 - i1 + G2, y0 - j1 + G2, i1, j1), (x0 - 1 + 2 * G2, y0 - 1 + 2 * G2, 1, 1)]
    ii = i & 255; jj = j & 255; n = 0.0
    for (px, py, di, dj) in pts:
        tt = 0.5 - px * px - py * py
        if tt >= 0:
            n += tt ** 4 * grad2(perm[ii + di + perm[jj + dj]], px, py)
    return 40.0 * n

def noise3(x, y, z):
    F3 = 1.0 / 3.0; G3 = 1.0 / 6.0
    s = (x + y + z) * F3
    i = math.floor(x + s); j = math.floor(y + s); k = math.floor(z + s)
    t = (i + j + k) * G3
    x0 = x - (i - t); y0 = y - (j - t); z0 = z - (k - t)
    if x0 >= y0:
        if y0 >= z0:   o1, o2 = (1,0,0), (1,1,0)
        elif x0 >= z0: o1, o2 = (1,0,0), (1,0,1)
        else:          o1, o2 = (0,0,1), (1,0,1)
    else:
        if y0 < z0:    o1, o2 = (0,0,1), (0,1,1)
        elif x0 < z0:  o1, o2 = (0,1,0), (0,1,1)
        else:          o1, o2 = (0,1,0), (1,1,0)
    corners = [(0,0,0), o1, o2, (1,1,1)]
    ii = i & 255; jj = j & 255; kk = k & 255; n = 0.0
    for c, (di, dj, dk) in enumerate(corners):
        px = x0 - di + c * G3; py = y0 - dj + c * G3; pz = z0 - dk + c * G3
        tt = 0.6 - px * px - py * py - pz * pz
        if tt >= 0:
            n += tt ** 4 * grad3(perm[ii + di + perm[jj + dj + perm[kk + dk]]], px, py, pz)
    return 32.0 * n

if __name__ == "__main__":
    pts1 = [0.0, 0.1, 0.25, 0.4, 1.3, 2.71, -0.6, -7.45, 12.5, 300.2]
    pts2 = [(0.0, 0.0), (0.1, 0.2), (0.5, 0.3), (1.25, -0.75), (-3.3, 2.2), (7.9, 13.1),
            (-10.0, -10.0), (0.03, 9.99), (-4.9, 0.02), (255.5, 256.5)]
    pts3 = [(0.0, 0.0, 0.0), (0.1, 0.2, 0.3), (0.5, -0.5, 0.25), (1.5, 2.5, -3.5), (-2.2, 7.7, 0.0),
            (10.1, -0.2, 0.0), (-9.9, 5.5, 0.5), (3.14, 2.72, 1.41), (0.9, 0.9, 0.9), (100.5, -50.25, 0.125)]
    for x in pts1: print(f"    ({x}, {noise1(x):.9f}),")
    print()
    for (x, y) in pts2: print(f"    ({x}, {y}, {noise2(x, y):.9f}),")
    print()
    for (x, y, z) in pts3: print(f"    ({x}, {y}, {z}, {noise3(x, y, z):.9f}),")
