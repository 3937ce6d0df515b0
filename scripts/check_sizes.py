#!/usr/bin/env python3
"""Reports C++ source files over a line limit and functions over a length limit.

usage: check_sizes.py [--file-lines N] [--function-lines N] PATH...
PATHs are files or directories (searched for .h, .hpp, .cpp). Exit status 1
if anything is over its limit. Functions are found by their braces: a block
whose head ends in a parameter list (and qualifiers or an initializer list)
and is not a control statement; lambdas count toward the enclosing function.
"""
import argparse
import pathlib
import re
import sys

CONTROL = re.compile(r"^\s*(if|for|while|switch|catch|else\s+if)\b")
FUNCTION_HEAD = re.compile(
    r"\)\s*(const)?\s*(noexcept)?\s*(override)?\s*(final)?\s*(->\s*[\w:<>,\s*&]+)?\s*$|\)\s*:\s*[\w:]+[({].*$",
    re.S)


def strip(text):
    """Blanks comments, strings and character literals, keeping newlines."""
    out, i, n = [], 0, len(text)
    while i < n:
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("\n" * text.count("\n", i, j))
            i = j
        elif text[i] in "\"'":
            q, j = text[i], i + 1
            while j < n and text[j] != q:
                j += 2 if text[j] == "\\" else 1
            out.append(q + q)
            i = j + 1
        else:
            out.append(text[i])
            i += 1
    return "".join(out)


def functions(text):
    """Yields (name, first line, line count) of each outermost function body."""
    code = strip(text)
    stack, head_start, line = [], 0, 1
    for i, ch in enumerate(code):
        if ch == "\n":
            line += 1
        elif ch == "{":
            head = code[head_start:i]
            in_function = any(kind == "function" for kind, _, _ in stack)
            is_function = (not in_function and FUNCTION_HEAD.search(head.strip() + " ")
                           and not CONTROL.search(head.strip().split("\n")[-1]))
            bare = re.sub(r"__attribute__\(\(.*?\)\)", "", head).strip()
            name = bare.split("(")[0].split()[-1] if is_function and bare else ""
            stack.append(("function" if is_function else "block", line, name))
            head_start = i + 1
        elif ch == "}":
            if stack:
                kind, start, name = stack.pop()
                if kind == "function":
                    yield name, start, line - start + 1
            head_start = i + 1
        elif ch == ";":
            head_start = i + 1


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--file-lines", type=int, default=800)
    parser.add_argument("--function-lines", type=int, default=120)
    parser.add_argument("paths", nargs="+")
    args = parser.parse_args()
    files = []
    for p in map(pathlib.Path, args.paths):
        files += sorted(q for q in p.rglob("*") if q.suffix in (".h", ".hpp", ".cpp")) if p.is_dir() else [p]
    over = 0
    for f in files:
        text = f.read_text()
        lines = text.count("\n")
        if lines > args.file_lines:
            print(f"{f}: {lines} lines (limit {args.file_lines})")
            over += 1
        for name, start, length in functions(text):
            if length > args.function_lines:
                print(f"{f}:{start}: function {name} {length} lines (limit {args.function_lines})")
                over += 1
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
