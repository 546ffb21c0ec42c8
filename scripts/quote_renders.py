#!/usr/bin/python3
"""Copy generated tables from renders/*.md into the docs, between quote markers.

A doc quotes a generated file with

    <!-- quote renders/table1.md -->
    (replaced by the file's content)
    <!-- end quote -->

or one table of it with `<!-- quote renders/stopping_table.md table=-1 -->` (the N-th Markdown
table of the file, 1-based; negative counts from the end). Paths are relative to the repository
root, whichever doc quotes them. The scripts that write renders/ (scripts/table1.sh,
scripts/frontier.sh, scripts/renders.sh) are what make the numbers; this only copies them, so a
retrain needs no hand edit in the docs.

Usage: scripts/quote_renders.py [--check] [FILE.md ...]   (default: README.md docs/*.md)
  --check  change nothing; exit 1 and name every quote that differs from its file.
Only the Python standard library is used.
"""
import glob
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BEGIN = re.compile(r"^<!-- quote (\S+)(?: table=(-?\d+))? -->\s*$")
END = re.compile(r"^<!-- end quote -->\s*$")


def tables(lines):
    """The Markdown tables of a file, each as its list of lines."""
    out, cur = [], []
    for line in lines:
        if line.startswith("|"):
            cur.append(line)
        elif cur:
            out.append(cur)
            cur = []
    if cur:
        out.append(cur)
    return out


def content(path, table):
    full = os.path.join(ROOT, path)
    with open(full, encoding="utf-8") as f:
        lines = f.read().rstrip("\n").split("\n")
    if table is None:
        return lines
    ts = tables(lines)
    n = int(table)
    if n == 0 or abs(n) > len(ts):
        raise ValueError("%s has %d tables, no table=%d" % (path, len(ts), n))
    return ts[n - 1] if n > 0 else ts[n]


def process(doc, check):
    with open(doc, encoding="utf-8") as f:
        lines = f.read().split("\n")
    out, i, changed, stale = [], 0, False, []
    while i < len(lines):
        m = BEGIN.match(lines[i])
        if not m:
            out.append(lines[i])
            i += 1
            continue
        j = i + 1
        while j < len(lines) and not END.match(lines[j]):
            if BEGIN.match(lines[j]):
                raise ValueError("%s:%d: quote inside a quote" % (doc, j + 1))
            j += 1
        if j == len(lines):
            raise ValueError("%s:%d: '<!-- quote %s -->' has no '<!-- end quote -->'"
                             % (doc, i + 1, m.group(1)))
        new = [""] + content(m.group(1), m.group(2)) + [""]
        if lines[i + 1:j] != new:
            changed = True
            stale.append("%s:%d: %s" % (os.path.relpath(doc, ROOT), i + 1, m.group(1)))
        out += [lines[i]] + new + [lines[j]]
        i = j + 1
    if changed and not check:
        tmp = doc + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            f.write("\n".join(out))
        os.replace(tmp, doc)
    return stale


def main(argv):
    check = "--check" in argv
    docs = [a for a in argv if a != "--check"]
    if not docs:
        docs = [os.path.join(ROOT, "README.md")] + sorted(glob.glob(os.path.join(ROOT, "docs", "*.md")))
    stale = []
    try:
        for d in docs:
            stale += process(d, check)
    except (OSError, ValueError) as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    for s in stale:
        print(("stale quote: " if check else "updated: ") + s)
    return 1 if (check and stale) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
