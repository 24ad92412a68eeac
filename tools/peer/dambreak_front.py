#!/usr/bin/env python3
"""dambreak_front.py CASE NX NY: surge front and residual column of an
interFoam dam-break run (dambreak-openfoam.sh), against the Martin & Moyce
data of tests/test_validation_water_dambreak.c (read from that file, so the
data live in one place).

Front: the farthest leading face of a cell with alpha >= 0.5 in any row.
Height: the liquid in the first column of cells, sum(alpha) dy, against
the back wall (thaw's test: the particles closer than dx to it)."""
import gzip
import math
import os
import re
import sys

A, G = 0.05715, 9.80665


def test_arrays():
    src = open(os.path.join(os.path.dirname(__file__), "..", "..", "tests",
                            "test_validation_water_dambreak.c")).read()
    out = {}
    for name in ("t_data", "z_data", "t_fig", "z_fig", "tau_h", "h_data"):
        body = re.search(r"\b%s\[\] = \{([^}]*)\}" % name, src).group(1)
        out[name] = [float(x) for x in body.replace("\n", " ").split(",")]
    return out


def alpha(path, cells):
    s = (gzip.open(path + ".gz", "rt") if os.path.exists(path + ".gz") else open(path)).read()
    s = s[s.index("internalField"):]
    if "nonuniform" not in s.split("\n", 1)[0]:
        return None  # a uniform field: no water yet
    lp = s.index("(")
    v = [float(x) for x in s[lp + 1:s.index(")", lp)].split()]
    assert len(v) == cells, path
    return v


def history(case, nx, ny):
    dx, dy = 16 * A / nx, 2.5 * A / ny
    scale = math.sqrt(2 * G / A)
    rows = []
    times = [t for t in os.listdir(case) if re.fullmatch(r"[0-9.e-]+", t) and float(t) > 0]
    for t in sorted(times, key=float):
        v = alpha(os.path.join(case, t, "alpha.water"), nx * ny)
        if v is None:
            continue
        front = max(((i + 1) * dx for j in range(ny) for i in range(nx)
                     if v[j * nx + i] >= 0.5), default=0.0)
        h = sum(v[j * nx] for j in range(ny)) * dy
        rows.append((float(t) * scale, front / A, h / (2 * A)))
    return rows


def at(rows, t, k):
    for a, b in zip(rows, rows[1:]):
        if a[0] <= t <= b[0]:
            return a[k] + (t - a[0]) / (b[0] - a[0]) * (b[k] - a[k])
    return float("nan")


def report(rows):
    d = test_arrays()
    for name, ts, zs, k, tscale in (("table", d["t_data"], d["z_data"], 1, 1.0),
                                    ("Fig. 3", d["t_fig"], d["z_fig"], 1, 1.0),
                                    ("height", d["tau_h"], d["h_data"], 2, math.sqrt(2.0))):
        got = [at(rows, t * tscale, k) for t in ts]
        err = [(g - z) / z for g, z in zip(got, zs)]
        print("%-7s %s" % (name, " ".join("%.3f" % g for g in got)))
        print("%-7s %s" % ("error", " ".join("%+.1f%%" % (100 * e) for e in err)))
        print("%-7s mean %+.1f %%, worst %.1f %%" % ("", 100 * sum(err) / len(err),
                                                      100 * max(abs(e) for e in err)))


def main():
    case, nx, ny = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    rows = history(case, nx, ny)
    for r in rows:
        print("T %.4f Z %.4f H %.4f" % r)
    report(rows)


if __name__ == "__main__":
    main()
