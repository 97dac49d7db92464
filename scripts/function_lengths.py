#!/usr/bin/python3
"""List the longest functions of the C++ and Python sources, for a maintainer's read of the tree.

Usage: scripts/function_lengths.py [--min N] [DIR...]   (default: core methods scenarios bench python,
       functions of 80 lines or more). Prints "lines  file:first-last  name", longest first.

C++: comments, strings and character literals are blanked, then braces are matched; a brace at
namespace or class scope whose header (the text since the previous ';', '{' or '}') holds a '(' and
is not a class, struct, enum, namespace or an initialiser ('= {') opens a function, which lasts to its
matching brace (lambdas and local classes count as part of it). Python: a def lasts to the last
line indented deeper than it. Lines are counted from the header's line to the closing line.
"""
import argparse
import os
import re
import sys

CPP_ENDINGS = (".cpp", ".hpp", ".h", ".cc")
DEFAULT_DIRS = ["core", "methods", "scenarios", "bench", "python"]


def blank_cpp(text):
    """The text with comments and string/char literals replaced by spaces (newlines kept)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == "R" and text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            m = re.match(r'R"([^(]*)\(', text[i:])
            if not m:
                out.append(c)
                i += 1
                continue
            end = text.find(")" + m.group(1) + '"', i)
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'":
            if c == "'" and i > 0 and text[i - 1].isalnum() and i + 1 < n and text[i + 1].isalnum():
                out.append(c)  # digit separator 1'000
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(c + " " * (j - i - 2) + c if j - i >= 2 else c)
            i = j
        else:
            out.append(c)
            i += 1
    return "".join(out)


NON_FUNCTION = re.compile(r"\b(namespace|class|struct|union|enum)\b")


def cpp_functions(path):
    text = blank_cpp(open(path, encoding="utf-8", errors="replace").read())
    line_of = [0] * (len(text) + 1)
    line = 1
    for k, ch in enumerate(text):
        line_of[k] = line
        if ch == "\n":
            line += 1
    stack = []  # each entry: "function", "scope" or "other"
    header_start = 0
    found = []
    for k, ch in enumerate(text):
        if ch == "{":
            inside_function = any(kind == "function" for kind, *_ in stack)
            header = text[header_start:k]
            if inside_function:
                stack.append(("other",))
            else:
                head = header.strip()
                is_function = ("(" in head and not NON_FUNCTION.search(head.split("(")[0])
                               and not re.search(r"=\s*$", head) and not head.startswith("extern"))
                if is_function:
                    name_match = re.search(r"([~\w:<>]+)\s*\(", head)
                    name = name_match.group(1) if name_match else "?"
                    first = line_of[header_start + len(header) - len(header.lstrip())]
                    stack.append(("function", name, first))
                else:
                    stack.append(("scope",))
            header_start = k + 1
        elif ch == "}":
            if stack:
                entry = stack.pop()
                if entry[0] == "function":
                    found.append((line_of[k] - entry[2] + 1, entry[2], line_of[k], entry[1]))
            header_start = k + 1
        elif ch == ";":
            header_start = k + 1
        elif ch == "#" and (k == 0 or text[k - 1] == "\n"):
            pass
    return found


def python_functions(path):
    lines = open(path, encoding="utf-8", errors="replace").read().split("\n")
    found = []
    for i, text in enumerate(lines):
        m = re.match(r"(\s*)(async\s+)?def\s+(\w+)", text)
        if not m:
            continue
        indent = len(m.group(1))
        last = i
        for j in range(i + 1, len(lines)):
            stripped = lines[j].strip()
            if not stripped or stripped.startswith("#"):
                continue
            if len(lines[j]) - len(lines[j].lstrip()) <= indent:
                break
            last = j
        found.append((last - i + 1, i + 1, last + 1, m.group(3)))
    return found


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--min", type=int, default=80, help="smallest length listed (lines)")
    parser.add_argument("dirs", nargs="*", default=DEFAULT_DIRS)
    args = parser.parse_args()
    rows = []
    for top in args.dirs:
        if not os.path.exists(top):
            sys.exit(f"function_lengths.py: {top}: no such file or directory")
        walk = [(os.path.dirname(top), [], [os.path.basename(top)])] if os.path.isfile(top) else os.walk(top)
        for folder, dirs, files in walk:
            dirs[:] = sorted(d for d in dirs if d not in ("build", "__pycache__", ".git"))
            for name in sorted(files):
                path = os.path.join(folder, name)
                if name.endswith(CPP_ENDINGS):
                    functions = cpp_functions(path)
                elif name.endswith(".py"):
                    functions = python_functions(path)
                else:
                    continue
                rows += [(length, path, first, last, fn) for length, first, last, fn in functions]
    rows.sort(key=lambda r: (-r[0], r[1], r[2]))
    for length, path, first, last, fn in rows:
        if length >= args.min:
            print(f"{length:5d}  {path}:{first}-{last}  {fn}")


if __name__ == "__main__":
    main()
