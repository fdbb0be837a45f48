#!/usr/bin/env python3
"""Functions longer than a limit in C++ sources (a rough reading: a function
is a definition that starts at column 0 or after the indentation of a class
and ends at the brace that closes it; lambdas count with their function).

    scripts/long_functions.py [--limit 60] DIR...

Prints `file:line length name` for each, longest first, and the count.
"""
import argparse
import pathlib
import re

HEAD = re.compile(r"^(?P<indent>\s*)(?!(?:namespace|struct|class|enum|union|extern|if|for|while|switch|else|do|return)\b)"
                  r"[A-Za-z_][\w:<>,\s\*&~\[\]]*?\b(?P<name>[A-Za-z_~][\w:]*|operator\S+)\s*\(")


def functions(path):
    lines = path.read_text(errors="replace").splitlines()
    i = 0
    while i < len(lines):
        m = HEAD.match(lines[i])
        if not m or lines[i].rstrip().endswith(";") or len(m.group("indent")) > 2:
            i += 1
            continue
        # the signature ends at the first '{' before any ';'
        j, sig = i, ""
        while j < len(lines):
            sig += lines[j]
            if "{" in lines[j] or ";" in lines[j]:
                break
            j += 1
        if j >= len(lines) or "{" not in lines[j] or (";" in lines[j].split("{")[0]):
            i = j + 1
            continue
        depth, k = 0, j
        while k < len(lines):
            code = re.sub(r'"(?:\\.|[^"\\])*"|\'(?:\\.|[^\'\\])*\'|//.*', "", lines[k])
            depth += code.count("{") - code.count("}")
            if depth <= 0 and "}" in code:
                break
            k += 1
        yield i + 1, k - i + 1, m.group("name")
        i = k + 1


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dirs", nargs="+")
    p.add_argument("--limit", type=int, default=60)
    args = p.parse_args()
    found = []
    for d in args.dirs:
        for f in sorted(pathlib.Path(d).rglob("*.cc")) + sorted(pathlib.Path(d).rglob("*.h")):
            for line, length, name in functions(f):
                if length > args.limit:
                    found.append((length, f"{f}:{line}", name))
    for length, where, name in sorted(found, reverse=True):
        print(f"{where} {length} {name}")
    print(f"{len(found)} function(s) over {args.limit} lines")


if __name__ == "__main__":
    main()
