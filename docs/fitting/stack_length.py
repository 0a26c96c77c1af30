"""Lengthen the balls of a lofted stack along their axis, or meet a fit of them halfway.

Run::

    python docs/fitting/stack_length.py IN.json OUT.json --balls waist_103,waist_107 \
        --length 1.25 --across 0.97
    python docs/fitting/stack_length.py IN.json OUT.json --balls waist_103,waist_107 \
        --halfway FITTED.json

Stacked balls that overlap little along their axis sum to a surface that swells and dips
between them, and a gene that widens a segment (the weight, muscle and age ends) deepens
the dips: horizontal bands in shading. ``--length`` multiplies each named ball's radius
along its own y axis, ``--across`` its other two radii. A fit to the mesh afterwards
(``fit_poses.py --keep-length``) takes back most of the change in girth, and with it part
of the smoothing; ``--halfway FITTED.json`` puts each named ball's centre halfway between
IN's and FITTED's and its radii at their geometric mean. Writes the shipped layout.
"""

from __future__ import annotations

import argparse
import json
import sys

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from write_prototype import layout  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("source", help="prototype JSON to start from")
    ap.add_argument("out", help="prototype JSON to write, one ball per line")
    ap.add_argument("--balls", required=True, help="comma-separated metaballs to change")
    ap.add_argument("--length", type=float, default=1.0, help="factor on the y radius")
    ap.add_argument("--across", type=float, default=1.0, help="factor on the x and z radii")
    ap.add_argument("--halfway", help="a fit of the same balls to meet halfway")
    args = ap.parse_args(argv)
    with open(args.source, encoding="utf-8") as f:
        doc = json.load(f)
    other = {}
    if args.halfway:
        with open(args.halfway, encoding="utf-8") as f:
            other = {m["name"]: m for m in json.load(f)["metaballs"]}
    names = set(args.balls.split(","))
    missing = names - {m["name"] for m in doc["metaballs"]}
    if other:
        missing |= names - set(other)
    if missing:
        ap.error(f"--balls: no metaball named {', '.join(sorted(missing))}")
    for m in doc["metaballs"]:
        if m["name"] not in names:
            continue
        if other:
            o = other[m["name"]]
            pairs = zip(m["center"], o["center"], strict=True)
            m["center"] = [round((a + b) / 2, 4) for a, b in pairs]
            pairs = zip(m["radii"], o["radii"], strict=True)
            m["radii"] = [round((a * b) ** 0.5, 4) for a, b in pairs]
        else:
            x, y, z = m["radii"]
            m["radii"] = [round(x * args.across, 4), round(y * args.length, 4),
                          round(z * args.across, 4)]
    with open(args.out, "w", encoding="utf-8") as f:
        f.write(layout(doc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
