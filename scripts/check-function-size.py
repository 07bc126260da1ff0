#!/usr/bin/python3
"""Checks that no function (or lambda outside a function) in src/, apps/ and
python/ (the bindings) is longer than a limit, and no source file in src/ or
python/ longer than another.

A function is a brace block opened right after a parameter list: `) {`,
`) const {`, `) override {`, `) -> T {`, a constructor's initialiser list
ending in `)`. Only the outermost such block counts (a lambda inside a
function is part of the function); its length is the lines from its opening
brace to its closing one. Comments, string and character literals
(raw strings too) and preprocessor lines are skipped.

Usage: scripts/check-function-size.py [SOURCE_ROOT] [--max-function N] [--max-file N]
(defaults 100 and 600); exit 1 listing each offender, longest first.
"""
import argparse
import pathlib
import re
import sys

FUNCTION_TAIL = re.compile(
    r"\)\s*(?:const\s*|override\s*|final\s*|noexcept\s*|mutable\s*)*"
    r"(?:->\s*[\w:<>,\s\*&]+)?$")


def strip(text: str) -> str:
    """The source with comments, literals and preprocessor lines blanked
    (newlines kept, so that offsets keep their line numbers)."""
    out = []
    i, n = 0, len(text)
    at_line_start = True
    while i < n:
        c = text[i]
        if at_line_start and c == "#":
            # A preprocessor line, with its continuations.
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append(" \n")
                    i += 2
                    continue
                out.append(" ")
                i += 1
            continue
        if c == "\n":
            at_line_start = True
            out.append(c)
            i += 1
            continue
        if not c.isspace():
            at_line_start = False
        if text.startswith("//", i):
            while i < n and text[i] != "\n":
                out.append(" ")
                i += 1
        elif text.startswith("/*", i):
            end = text.find("*/", i + 2)
            end = n if end < 0 else end + 2
            out.append(re.sub(r"[^\n]", " ", text[i:end]))
            i = end
        elif c == '"' and i > 0 and text[i - 1] == "R":
            open_paren = text.find("(", i)
            delim = text[i + 1:open_paren]
            end = text.find(")" + delim + '"', open_paren)
            end = n if end < 0 else end + len(delim) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:end]))
            i = end
        elif c in "\"'":
            if c == "'" and i > 0 and text[i - 1].isalnum():  # a digit separator: 1'000
                out.append(" ")
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(re.sub(r"[^\n]", " ", text[i:j + 1]))
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(text: str):
    """(first line, line count) of every outermost function-like block."""
    s = strip(text)
    stack = []  # (is_function, offset of '{')
    found = []
    for i, c in enumerate(s):
        if c == "{":
            inside = any(f for f, _ in stack)
            is_function = not inside and FUNCTION_TAIL.search(s[max(0, i - 300):i].rstrip()) is not None
            stack.append((is_function, i))
        elif c == "}" and stack:
            is_function, start = stack.pop()
            if is_function:
                first = s.count("\n", 0, start) + 1
                last = s.count("\n", 0, i) + 1
                found.append((first, last - first + 1))
    return found


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("root", nargs="?", default=str(pathlib.Path(__file__).resolve().parents[1]))
    p.add_argument("--max-function", type=int, default=100)
    p.add_argument("--max-file", type=int, default=600)
    a = p.parse_args()
    root = pathlib.Path(a.root)
    problems = []
    for folder in ("src", "apps", "python"):
        for path in sorted((root / folder).rglob("*")):
            if path.suffix not in (".h", ".cpp"):
                continue
            text = path.read_text()
            rel = path.relative_to(root)
            lines = text.count("\n")
            if folder != "apps" and lines > a.max_file:
                problems.append((lines, f"{rel}: {lines} lines (at most {a.max_file} per file in {folder}/)"))
            for first, count in functions(text):
                if count > a.max_function:
                    problems.append((count, f"{rel}:{first}: a function of {count} lines (at most {a.max_function})"))
    for _, message in sorted(problems, reverse=True):
        print(message)
    print(f"check-function-size: {len(problems)} function(s) or file(s) over the limits")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
