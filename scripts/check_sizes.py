#!/usr/bin/env python3
"""Holds the code to the sizes a reader can take in: no C++ source file over
MAX_FILE_LINES lines and no function body over MAX_FUNCTION_LINES lines.

usage: check_sizes.py [DIR...]   (default: core server cli bench tests fuzz)

Functions are found by a brace-matching scan of the text with comments and
string literals removed: a `{` at namespace or class scope whose preceding
text ends like a function signature opens a function, and its body runs to
the matching `}` (lambdas and local classes inside count as part of it).
Exits 1 and lists the offenders when any limit is exceeded.
"""
import os
import re
import sys

MAX_FILE_LINES = 800  # a file a reader can hold
MAX_FUNCTION_LINES = 120  # about two screens
SUFFIXES = (".cpp", ".h", ".hpp", ".cc")
CONTROL = re.compile(r"\b(if|for|while|switch|catch|do|else|return)\s*$")
SIGNATURE_END = re.compile(
    r"\)\s*(const|noexcept(\([^()]*\))?|override|final|mutable|&|&&|\s|->\s*[\w:<>,\s*&]+)*$")
SCOPE_OPENER = re.compile(r"\b(namespace|class|struct|union|enum)\b[^;{()]*$|extern\s+\"C\"\s*$")


def strip(text):
    """Comments and string/char literals blanked, newlines kept."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("\n" * text.count("\n", i, j))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = text.find(")" + (m.group(1) if m else "") + '"', i)
            end = n if end < 0 else end + len(m.group(1) if m else "") + 2
            out.append('""' + "\n" * text.count("\n", i, end))
            i = end
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(text):
    """(first line, line count) of each function body at namespace/class scope."""
    code = strip(text)
    stack = []  # per open brace: "scope", "function" or "block"
    start = 0  # where the text before the next brace begins
    found = []
    line = 1
    fn_start = None
    for i, c in enumerate(code):
        if c == "\n":
            line += 1
        elif c in ";":
            if not stack or stack[-1] == "scope":
                start = i + 1
        elif c == "{":
            head = code[start:i].strip()
            in_function = any(kind == "function" for kind in stack)
            if in_function:
                kind = "block"
            elif SCOPE_OPENER.search(head) or not head or head.endswith("="):
                kind = "scope" if not head.endswith("=") else "block"
            elif SIGNATURE_END.search(head) and not CONTROL.search(head.split("(")[0]):
                kind = "function"
                fn_start = line
            elif re.search(r"\)\s*:\s*.*$", head, re.S) or re.search(r"\}\s*$", head):
                kind = "function"  # constructor with an initializer list
                fn_start = line
            else:
                kind = "block"
            stack.append(kind)
            start = i + 1
        elif c == "}":
            kind = stack.pop() if stack else "scope"
            if kind == "function":
                found.append((fn_start, line - fn_start + 1))
            if not stack or stack[-1] == "scope":
                start = i + 1
    return found


def main(dirs):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    problems = []
    for d in dirs or ["core", "server", "cli", "bench", "tests", "fuzz"]:
        for base, _, files in os.walk(os.path.join(root, d)):
            for f in sorted(files):
                if not f.endswith(SUFFIXES):
                    continue
                path = os.path.join(base, f)
                rel = os.path.relpath(path, root)
                text = open(path, encoding="utf-8", errors="replace").read()
                lines = text.count("\n") + 1
                if lines > MAX_FILE_LINES:
                    problems.append(f"{rel}: {lines} lines (at most {MAX_FILE_LINES})")
                for first, count in functions(text):
                    if count > MAX_FUNCTION_LINES:
                        problems.append(f"{rel}:{first}: a function of {count} lines "
                                        f"(at most {MAX_FUNCTION_LINES})")
    for p in problems:
        print(p)
    print(f"check_sizes: {len(problems)} over the limits")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
