#!/usr/bin/env python3
"""The longest source files and functions of `src/`, outside tests.

`python3 scripts/longest.py [N]` prints the N (default 15) longest files, counting the lines
outside `#[cfg(test)]` modules (a `tests.rs` file is one), and the N longest functions outside them (from the `fn` line
to its closing brace), with the limits of the house rules (800 lines a file, 150 a function)
marked. A rough reader of Rust: it counts braces outside strings, chars and comments, which
holds for this code base (no raw strings with unbalanced braces in function bodies).
"""

import os
import re
import sys

FILE_LIMIT = 800
FN_LIMIT = 150
FN = re.compile(r"^\s*(pub(\([^)]*\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?fn\s+(\w+)")


def strip(line, state):
    """The line with strings, chars and comments blanked; `state` carries a block comment
    or a string across lines."""
    out, i = [], 0
    while i < len(line):
        c = line[i]
        if state["block"]:
            if line.startswith("*/", i):
                state["block"] -= 1
                i += 2
            elif line.startswith("/*", i):
                state["block"] += 1
                i += 2
            else:
                i += 1
            continue
        if state["string"]:
            if c == "\\":
                i += 2
            elif c == '"':
                state["string"] = False
                i += 1
            else:
                i += 1
            continue
        if line.startswith("//", i):
            break
        if line.startswith("/*", i):
            state["block"] += 1
            i += 2
            continue
        if c == '"':
            state["string"] = True
            i += 1
            continue
        if c == "'":
            # A char literal ('x', '\n', '{'), not a lifetime ('a).
            m = re.match(r"'(\\.|[^\\'])'", line[i:])
            if m:
                i += len(m.group(0))
                continue
        out.append(c)
        i += 1
    return "".join(out)


def scan(path):
    """(lines outside tests, [(function lines, name, first line)])."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    state = {"block": 0, "string": False}
    depth = 0
    test_depth = None  # the depth a test module's body opens at
    pending_cfg_test = False
    outside = 0
    fns = []  # open functions: (name, start line, depth their body opens at)
    done = []
    for n, raw in enumerate(lines, 1):
        code = strip(raw, state)
        in_test = test_depth is not None
        if not in_test:
            outside += 1
            if "#[cfg(test)]" in raw:
                pending_cfg_test = True
            m = FN.match(code)
            if m:
                fns.append([m.group(6), n, None])
        for c in code:
            if c == "{":
                depth += 1
                if pending_cfg_test and test_depth is None:
                    test_depth = depth
                    pending_cfg_test = False
                for f in fns:
                    if f[2] is None:
                        f[2] = depth
            elif c == "}":
                if test_depth is not None and depth == test_depth:
                    test_depth = None
                while fns and fns[-1][2] == depth:
                    name, start, _ = fns.pop()
                    done.append((n - start + 1, name, start))
                depth -= 1
        if code.rstrip().endswith(";"):
            # A declaration without a body (`fn f();` in a trait), or `#[cfg(test)] use`.
            fns = [f for f in fns if f[2] is not None]
            pending_cfg_test = pending_cfg_test and not code.strip()
    return outside, done


def main():
    top = int(sys.argv[1]) if len(sys.argv) > 1 else 15
    files, fns = [], []
    for root, _, names in os.walk("src"):
        for name in names:
            # A module's tests in their own file (`mod tests;` under `#[cfg(test)]`).
            if name.endswith(".rs") and name != "tests.rs":
                path = os.path.join(root, name)
                outside, done = scan(path)
                files.append((outside, path))
                fns.extend((length, f"{path}:{start} {fn}") for length, fn, start in done)
    files.sort(reverse=True)
    fns.sort(reverse=True)
    print(f"Longest files (lines outside #[cfg(test)] modules; limit {FILE_LIMIT}):")
    for outside, path in files[:top]:
        mark = "  over" if outside > FILE_LIMIT else ""
        print(f"{outside:6} {path}{mark}")
    print(f"\nLongest functions outside tests (limit {FN_LIMIT}):")
    for length, what in fns[:top]:
        mark = "  over" if length > FN_LIMIT else ""
        print(f"{length:6} {what}{mark}")
    over = sum(o > FILE_LIMIT for o, _ in files) + sum(l > FN_LIMIT for l, _ in fns)
    print(f"\n{over} over the limits")


if __name__ == "__main__":
    main()
