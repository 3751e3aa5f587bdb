#!/usr/bin/env python3
"""The code's shape, as ARCHITECTURE.md ("Rules of the code") asks for it.

Prints, for every crate of the workspace:
  - import circles between files: file A names an item of file B (a `use`, or a path
    `crate::…`, `super::…` in the code) and B, directly or through others, names one of A;
    `mod x;` declarations are not imports;
  - files over a line limit (300 lines in crates/app, the command-line program);
  - functions over 150 lines (the renderer's per-pixel loops in crates/sensor aside).

Exits 1 when it finds any of them. Run from the repository: `python3 tools/structure.py`.
"""

import os
import re
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
FILE_LIMITS = {"crates/app": 300}
FUNCTION_LIMIT = 150
# The renderer's hot paths, written as single loops on purpose.
FUNCTION_EXEMPT = ("crates/sensor/src/",)


def strip(text):
    """The code without comments, string and char literals (same line numbers)."""
    out, i, n = [], 0, len(text)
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
        elif c == "r" and re.match(r'r#*"', text[i:]) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            m = re.match(r'r(#*)"', text[i:])
            end = '"' + m.group(1)
            j = text.find(end, i + len(m.group(0)))
            j = n if j < 0 else j + len(end)
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j + 1
        elif c == "'" and re.match(r"'(\\.|[^\\'])'", text[i:i + 4] + " "):
            m = re.match(r"'(\\.[^']*|[^\\'])'", text[i:])
            out.append("' '")
            i += len(m.group(0)) if m else 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def module_tree(src, root_file):
    """{module path (tuple): file} of the crate whose root is `root_file`."""
    tree = {(): root_file}
    todo = [((), root_file)]
    while todo:
        path, file = todo.pop()
        code = strip(open(file, encoding="utf-8").read())
        here = os.path.dirname(file)
        base = os.path.basename(file)
        if base in ("lib.rs", "main.rs", "mod.rs"):
            folder = here
        else:
            folder = os.path.join(here, base[:-3])
        for m in re.finditer(r"^\s*(?:pub(?:\([^)]*\))?\s+)?mod\s+(\w+)\s*;", code, re.M):
            name = m.group(1)
            for candidate in (os.path.join(folder, name + ".rs"), os.path.join(folder, name, "mod.rs")):
                if os.path.exists(candidate):
                    tree[path + (name,)] = candidate
                    todo.append((path + (name,), candidate))
                    break
    return tree


def block_end(code, brace):
    """The index of the `}` that closes the `{` at index `brace`."""
    depth, i = 0, brace
    while i < len(code):
        depth += code[i] == "{"
        depth -= code[i] == "}"
        if depth == 0:
            break
        i += 1
    return i


def inline_modules(code):
    """The spans of `mod name { … }` blocks (a test module, say)."""
    return [(m.start(), block_end(code, m.end() - 1)) for m in re.finditer(r"\bmod\s+\w+\s*\{", code)]


def use_paths(code):
    """Every path a file names: its `use` items, expanded, and inline crate/super paths;
    each with how many inline modules deep it is named."""
    spans = inline_modules(code)
    depth = lambda at: sum(1 for a, b in spans if a < at < b)
    paths = []
    for m in re.finditer(r"\buse\s+([^;]+);", code):
        paths.extend((p, depth(m.start())) for p in expand(re.sub(r"\s+", "", m.group(1))))
    stripped = re.sub(r"\buse\s+[^;]+;", lambda m: " " * len(m.group(0)), code)
    for m in re.finditer(r"(?<![\w:])(\w+(?:::\w+)+)", stripped):
        paths.append((m.group(1), depth(m.start())))
    return paths


def expand(tree):
    """`a::{b,c::{d}}` as [a::b, a::c::d]."""
    depth, start = 0, None
    for i, c in enumerate(tree):
        if c == "{" and depth == 0:
            start = i
        depth += c == "{"
        depth -= c == "}"
    if start is None:
        return [tree.split(" as ")[0]]
    prefix, inner = tree[:start], tree[start + 1:-1]
    parts, depth, last = [], 0, 0
    for i, c in enumerate(inner + ","):
        if c in "{":
            depth += 1
        elif c == "}":
            depth -= 1
        elif c == "," and depth == 0:
            if inner[last:i]:
                parts.append(inner[last:i])
            last = i + 1
    out = []
    for part in parts:
        out.extend(prefix + p for p in expand(part))
    return out


def reexports(tree):
    """Per module, the items it re-exports (`pub use x::Item;`): name -> the use path."""
    found = {}
    for module, file in tree.items():
        code = strip(open(file, encoding="utf-8").read())
        items = {}
        for m in re.finditer(r"\bpub(?:\([^)]*\))?\s+use\s+([^;]+);", code):
            for path in expand(re.sub(r"\s+", "", m.group(1))):
                name = path.split("::")[-1]
                items[name] = path
        found[module] = items
    return found


def resolve(path, here, tree, exported, depth=0):
    """The module (path) a use path of module `here` lands in, or None (another crate): the
    module that defines the item, following re-exports."""
    module = landing(path, here, tree)
    if module is None or depth > 8:
        return module
    # The item named past the module (a path may go on to a method or a variant).
    segments = [s for s in path.split("::") if s not in ("crate", "super", "self")]
    rest = [s for s in segments if s not in module] or [segments[-1]]
    again = exported.get(module, {}).get(rest[0])
    if again is not None and again != path:
        target = resolve(again, module, tree, exported, depth + 1)
        if target is not None:
            return target
    return module


def landing(path, here, tree):
    """The deepest module of `tree` that `path`, named in module `here`, goes through."""
    segments = path.split("::")
    # Named inside an inline module: its `super`s climb out of that first.
    nested = 0
    while isinstance(here, tuple) and here and here[-1] is None:
        here, nested = here[:-1], nested + 1
    while nested and segments and segments[0] == "super":
        segments, nested = segments[1:], nested - 1
    if nested:
        if segments[0] in ("super", "self"):
            return here
        if segments[0] != "crate":
            return None
    if segments[0] == "crate":
        module, rest = (), segments[1:]
    elif segments[0] in ("super", "self"):
        module = here
        while segments and segments[0] in ("super", "self"):
            if segments[0] == "super":
                module = module[:-1]
            segments = segments[1:]
        rest = segments
    else:
        # A child module named directly (`use frames::X;` in the parent).
        if here + (segments[0],) in tree:
            module, rest = here, segments
        else:
            return None
    for s in rest:
        if module + (s,) in tree:
            module = module + (s,)
        else:
            break
    return module


def cycles(graph):
    """The strongly connected components of more than one file (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    sys.setrecursionlimit(10000)
    for v in list(graph):
        if v not in index:
            visit(v)
    return out


def long_functions(file, code):
    """(line, name, length) of every fn body longer than FUNCTION_LIMIT lines."""
    found = []
    for m in re.finditer(r"\bfn\s+(\w+)", code):
        brace = code.find("{", m.end())
        semicolon = code.find(";", m.end())
        if brace < 0 or (0 <= semicolon < brace):
            continue
        i = block_end(code, brace)
        start = code.count("\n", 0, m.start()) + 1
        length = code.count("\n", m.start(), i) + 1
        if length > FUNCTION_LIMIT:
            found.append((start, m.group(1), length))
    return found


def main():
    problems = 0
    crates = [os.path.join(ROOT, "crates", c) for c in sorted(os.listdir(os.path.join(ROOT, "crates")))]
    crates.append(ROOT)
    for crate in crates:
        src = os.path.join(crate, "src")
        name = os.path.relpath(crate, ROOT)
        files = set()
        for root_name in ("lib.rs", "main.rs"):
            root_file = os.path.join(src, root_name)
            if not os.path.exists(root_file):
                continue
            tree = module_tree(src, root_file)
            exported = reexports(tree)
            by_file = {f: p for p, f in tree.items()}
            graph = {}
            for file, module in by_file.items():
                code = strip(open(file, encoding="utf-8").read())
                targets = set()
                for path, nested in use_paths(code):
                    target = resolve(path, module + (None,) * nested, tree, exported)
                    if target is not None and tree[target] != file:
                        targets.add(tree[target])
                graph[file] = targets
            for component in cycles(graph):
                problems += 1
                shown = [os.path.relpath(f, ROOT) for f in component]
                print(f"import circle in {name} ({root_name}): {' <-> '.join(shown)}")
                if "-v" in sys.argv:
                    for a in component:
                        for b in sorted(graph[a] & set(component)):
                            print(f"    {os.path.relpath(a, ROOT)} -> {os.path.relpath(b, ROOT)}")
            files |= set(tree.values())
        limit = FILE_LIMITS.get(name)
        for file in sorted(files):
            text = open(file, encoding="utf-8").read()
            shown = os.path.relpath(file, ROOT)
            lines = text.count("\n")
            if limit and lines > limit:
                problems += 1
                print(f"{shown}: {lines} lines (at most {limit} in {name})")
            if shown.startswith(FUNCTION_EXEMPT):
                continue
            for line, function, length in long_functions(file, strip(text)):
                problems += 1
                print(f"{shown}:{line}: fn {function} has {length} lines (at most {FUNCTION_LIMIT})")
    if problems == 0:
        print("no import circle, no file over its limit, no function over "
              f"{FUNCTION_LIMIT} lines")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
