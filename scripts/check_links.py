#!/usr/bin/python3
"""Check the relative links of the repository's Markdown files: every [text](target) whose target is
not a URL must name a file or directory that exists (the part after '#' is not checked), and every
"FILE.md §n" citation of a docs/ page or of scenarios/FORMAT.md, in code, scripts and Markdown, must
name a section the page has (its headings "## §n ..." or, in FORMAT.md, "## n. ...").

Usage: scripts/check_links.py [ROOT]     (default: the repository this script is in)
Reads the files git tracks (outside a checkout, the tree but build*/). Prints one line per broken link or citation and exits 1 if there is any.
"""
import os
import re
import subprocess
import sys

LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
# "docs/models.md §7", "[models.md](models.md) §7", "scenarios/FORMAT.md §4": a page of docs/ or FORMAT.md.
CITATION = re.compile(r"\b([A-Za-z_]+\.md)\)? §(\d+)")
SECTION = re.compile(r"^#+ (?:§(\d+)\b|(\d+)\. )", re.MULTILINE)  # "## §3 ..." (docs/), "## 3. ..." (FORMAT.md)


def tracked_files(root):
    """The files git tracks; outside a checkout, every file below root but build*/ and hidden ones."""
    try:
        out = subprocess.run(["git", "-C", root, "ls-files"], check=True, capture_output=True, text=True).stdout
        return [f for f in out.split("\n") if f]
    except (OSError, subprocess.CalledProcessError):
        found = []
        for folder, dirs, names in os.walk(root):
            dirs[:] = [d for d in dirs if not d.startswith((".", "build"))]
            found += [os.path.relpath(os.path.join(folder, n), root) for n in names]
        return found


def main():
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), ".."))
    files = tracked_files(root)
    sections = {}
    for f in files:
        if (f.startswith("docs/") and f.endswith(".md")) or f == "scenarios/FORMAT.md":
            text = open(os.path.join(root, f), encoding="utf-8").read()
            sections[os.path.basename(f)] = {a or b for a, b in SECTION.findall(text)}
    broken = []
    checked = 0
    for f in files:
        path = os.path.join(root, f)
        if f.startswith("results/") and not f.endswith(".md"):
            continue
        if not f.endswith((".md", ".cpp", ".hpp", ".h", ".py", ".sh", ".txt", ".json", ".cmake")):
            continue
        try:
            text = open(path, encoding="utf-8").read()
        except (UnicodeDecodeError, OSError):
            continue
        if f.endswith(".md"):
            for m in LINK.finditer(text):
                target = m.group(1).split("#")[0]
                if not target or re.match(r"^[a-z]+:", target):
                    continue
                line = text.count("\n", 0, m.start()) + 1
                checked += 1
                if not os.path.exists(os.path.normpath(os.path.join(os.path.dirname(path), target))):
                    broken.append(f"{f}:{line}: link to {m.group(1)}: no such file")
        for m in CITATION.finditer(text):
            page, number = m.group(1), m.group(2)
            line = text.count("\n", 0, m.start()) + 1
            if page not in sections:
                continue  # not a page with numbered sections (README.md, a results page)
            checked += 1
            if number not in sections[page]:
                broken.append(f"{f}:{line}: cites {page} §{number}: the page has no §{number}")
    for b in broken:
        print(b)
    print(f"check_links.py: {len(files)} files, {checked} links and citations, {len(broken)} broken")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
