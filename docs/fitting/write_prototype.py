"""Write a prototype document in the shipped layout: one metaball a line.

Run::

    python docs/fitting/write_prototype.py IN.json humevo/data/detailed-prototype.json

The header (format, description, sources, segments, axes, blend) is indented JSON; each
metaball is one line with its keys in a fixed order, so that the file stays readable and
a hand edit shows as a one-line diff.
"""

from __future__ import annotations

import json
import sys

KEYS = ("name", "segment", "group", "mirror", "center", "radii", "rotation_deg", "strength",
        "exponent")


def ball_line(ball: dict) -> str:
    """One metaball as a JSON line, known keys first."""
    out = {k: ball[k] for k in KEYS if k in ball}
    out.update({k: v for k, v in ball.items() if k not in KEYS})
    return json.dumps(out)


def layout(doc: dict) -> str:
    """The document as text: indented header, one line a metaball."""
    doc = dict(doc)
    balls = doc.pop("metaballs")
    head = json.dumps(doc, indent=2)
    text = (head[:-2] + ',\n  "metaballs": [\n'
            + ",\n".join("    " + ball_line(b) for b in balls) + "\n  ]\n}\n")
    json.loads(text)  # still one JSON document
    return text


def edit_file(argv, edit, name: str) -> int:
    """The command line of an edit script: ``name IN.json OUT.json`` applies ``edit`` (a
    function of the prototype document) and writes the result one ball per line."""
    if len(argv) != 3:
        print(f"usage: {name} IN.json OUT.json", file=sys.stderr)
        return 2
    with open(argv[1], encoding="utf-8") as f:
        doc = edit(json.load(f))
    with open(argv[2], "w", encoding="utf-8") as f:
        f.write(layout(doc))
    print(argv[2], len(doc["metaballs"]), "metaball entries")
    return 0


def main(argv):
    return edit_file(argv, lambda doc: doc, "write_prototype.py")


if __name__ == "__main__":
    sys.exit(main(sys.argv))
