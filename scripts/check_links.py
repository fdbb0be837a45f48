#!/usr/bin/env python3
"""Every relative link in README.md and the user guide leads somewhere.

For each Markdown file given (or every *.md in a folder given), each inline link
[text](target) that is not a web address must name a file or folder that exists,
relative to the linking file, and a #fragment must name a heading of the target
page: as the user guide's site names them (Python-Markdown's toc, which mkdocs
uses) for links from docs/, as GitHub names them for links from README.md.
Links inside code spans and fenced code are not links. Prints each broken link
with its file and line and exits 1; with --expect-broken N (the test's negative
control) exits 0 exactly when N links are broken.

Usage: scripts/check_links.py README.md docs [--expect-broken N]
"""
import argparse
import os
import re
import sys
import unicodedata

LINK = re.compile(r"(?<!!)\[(?:[^\]\[]|\[[^\]]*\])*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
IMAGE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)\)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")


def site_slug(text):
    """A heading's id on the mkdocs site (Python-Markdown toc's slugify)."""
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def github_slug(text):
    """A heading's id on GitHub: lower case, punctuation dropped, blanks to '-'."""
    text = re.sub(r"[^\w\- ]", "", text.lower(), flags=re.UNICODE)
    return text.replace(" ", "-")


def plain(heading):
    """A heading's text as rendered: code marks, emphasis and link targets dropped."""
    heading = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)
    return heading.replace("`", "").replace("**", "").replace("*", "")


def lines_outside_code(path):
    """(line number, text) of the lines outside fenced code, code spans blanked."""
    fenced = False
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            if line.lstrip().startswith("```"):
                fenced = not fenced
                continue
            if not fenced:
                yield number, re.sub(r"`[^`]*`", "``", line)


def anchors(path, slug):
    """The ids of a page's headings (a repeated heading gets _1, _2 … on the site; -1 on GitHub)."""
    seen, ids = {}, set()
    fenced = False
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.lstrip().startswith("```"):
                fenced = not fenced
            m = None if fenced else HEADING.match(line)
            if m:
                base = slug(plain(m.group(2)))
                n = seen.get(base, 0)
                seen[base] = n + 1
                ids.add(base if n == 0 else (f"{base}_{n}" if slug is site_slug else f"{base}-{n}"))
    return ids


def broken_links(path, root_docs):
    """Every broken link of one Markdown file, as 'file:line: message'."""
    slug = site_slug if os.path.abspath(path).startswith(root_docs) else github_slug
    found = []
    for number, line in lines_outside_code(path):
        for m in list(LINK.finditer(line)) + list(IMAGE.finditer(line)):
            target = m.group(1)
            if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
                continue
            file_part, _, fragment = target.partition("#")
            resolved = os.path.normpath(os.path.join(os.path.dirname(path), file_part)) if file_part else path
            if not os.path.exists(resolved):
                found.append(f"{path}:{number}: '{target}': no file {resolved}")
            elif fragment and resolved.endswith(".md") and fragment not in anchors(resolved, slug):
                found.append(f"{path}:{number}: '{target}': {resolved} has no heading '#{fragment}'")
    return found


def markdown_files(paths):
    for p in paths:
        if os.path.isdir(p):
            for name in sorted(os.listdir(p)):
                if name.endswith(".md"):
                    yield os.path.join(p, name)
        elif os.path.isfile(p):
            yield p
        else:
            sys.exit(f"check_links: no file or folder {p}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("paths", nargs="+", help="Markdown files, or folders of them")
    parser.add_argument("--docs", default=None, help="the user guide's folder (default: a folder among the paths)")
    parser.add_argument("--expect-broken", type=int, default=None, metavar="N")
    a = parser.parse_args()
    docs = a.docs or next((p for p in a.paths if os.path.isdir(p)), "docs")
    root_docs = os.path.abspath(docs) + os.sep
    files = list(markdown_files(a.paths))
    broken = [b for f in files for b in broken_links(f, root_docs)]
    for b in broken:
        print(b, file=sys.stderr)
    if a.expect_broken is not None:
        ok = len(broken) == a.expect_broken
        print(f"check_links: {len(broken)} broken links, {a.expect_broken} expected: {'ok' if ok else 'WRONG'}")
        sys.exit(0 if ok else 1)
    print(f"check_links: {len(files)} files, {len(broken)} broken links")
    sys.exit(1 if broken else 0)


if __name__ == "__main__":
    main()
