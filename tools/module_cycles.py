#!/usr/bin/env python3
"""Names every import cycle between the top-level modules of a crate (issue 25).

A module is a node: `td3.rs` and everything under `td3/` are `td3`. An edge `a -> b` is any path
in `a`'s code that names `b`: `crate::b::…`, `crate::{b::…}`, `super::b` from a top-level file,
or `crate::Name` where the crate root re-exports `Name` from `b` (`pub use b::Name`). Comments,
string literals and test code (a `#[cfg(test)]` item, `tests.rs` files) do not count: a test may
reach across the crate.

Usage: python3 tools/module_cycles.py [CRATE_SRC ...]   (default: dgn-core/src src envs/src)
       python3 tools/module_cycles.py --self-test       (finds a planted cycle)
Prints each cycle as `a -> b -> a` with one file:line per edge, and exits 1 if there is any.
Python 3 standard library only, so CI runs it before any venv exists.
"""
import os
import re
import sys

IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def strip(code):
    """The code with comments, strings and char literals blanked, line breaks kept."""
    out, i, n = [], 0, len(code)
    while i < n:
        c = code[i]
        if code.startswith("//", i):
            j = code.find("\n", i)
            j = n if j < 0 else j
            i = j
        elif code.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if code.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif code.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append("\n" * code.count("\n", i, j))
            i = j
        elif c == "r" and re.match(r'r#*"', code[i:i + 10]) and (i == 0 or not code[i - 1].isalnum()):
            hashes = re.match(r'r(#*)"', code[i:]).group(1)
            end = code.find('"' + hashes, i + 2 + len(hashes))
            end = n if end < 0 else end + 1 + len(hashes)
            out.append('""' + "\n" * code.count("\n", i, end))
            i = end
        elif c == '"':
            j = i + 1
            while j < n and code[j] != '"':
                j += 2 if code[j] == "\\" else 1
            out.append('""' + "\n" * code.count("\n", i, j))
            i = j + 1
        elif c == "'" and re.match(r"'(\\.[^']*|[^\\'])'", code[i:i + 12]):
            j = code.index("'", i + 2 if code[i + 1] != "\\" else i + 3)
            out.append("' '")
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def drop_test_items(code):
    """Blanks each `#[cfg(test)]` item (an attribute, then a braced item or a `mod x;`)."""
    out = list(code)
    for m in re.finditer(r"#\[cfg\(test\)\]", code):
        j = m.end()
        while j < len(code) and code[j] not in "{;":
            j += 1
        if j < len(code) and code[j] == "{":
            depth = 0
            while j < len(code):
                depth += code[j] == "{"
                depth -= code[j] == "}"
                j += 1
                if depth == 0:
                    break
        for k in range(m.start(), min(j + 1, len(code))):
            if out[k] != "\n":
                out[k] = " "
    return "".join(out)


def first_segments(code, pos):
    """The first path segments after a `crate::` ending at `pos`: one, or a `{…}` group's."""
    if pos < len(code) and code[pos] == "{":
        depth, j, seg_start, segs = 0, pos, pos + 1, []
        while j < len(code):
            if code[j] == "{":
                depth += 1
            elif code[j] == "}":
                depth -= 1
                if depth == 0:
                    break
            if depth == 1 and code[j] in "{,":
                m = IDENT.match(code, j + 1 + len(code[j + 1:]) - len(code[j + 1:].lstrip()))
                if m:
                    segs.append(m.group())
            j += 1
        return segs
    m = IDENT.match(code, pos)
    return [m.group()] if m else []


def module_of(src, path):
    rel = os.path.relpath(path, src).replace(os.sep, "/")
    if rel in ("lib.rs", "main.rs") or rel.startswith("bin/"):
        return None
    return rel.split("/")[0].removesuffix(".rs")


def root_reexports(code):
    """`pub use a::{X, Y}` / `pub use a::X` at the crate root: exported name -> module `a`."""
    names = {}
    for m in re.finditer(r"\bpub use\s+(?:crate::)?([a-z_][a-z0-9_]*)::(\{[^}]*\}|[A-Za-z_][A-Za-z0-9_]*)", code):
        module, items = m.group(1), m.group(2)
        for item in re.findall(r"([A-Za-z_][A-Za-z0-9_]*)(?:\s+as\s+([A-Za-z_][A-Za-z0-9_]*))?", items.strip("{}")):
            if item[0] in ("self", "super", "crate"):
                continue
            names[item[1] or item[0]] = module
    return names


def graph(src):
    files = []
    for dirpath, _, names in os.walk(src):
        for name in names:
            if name.endswith(".rs") and name != "tests.rs":
                files.append(os.path.join(dirpath, name))
    modules = {module_of(src, f) for f in files} - {None}
    root = next((os.path.join(src, r) for r in ("lib.rs", "main.rs") if os.path.isfile(os.path.join(src, r))), None)
    reexports = root_reexports(strip(open(root).read())) if root else {}
    edges = {}
    for f in sorted(files):
        a = module_of(src, f)
        if a is None:
            continue
        code = drop_test_items(strip(open(f).read()))
        top_level = os.path.dirname(f) == src.rstrip("/") or os.path.basename(f) == "mod.rs" and os.path.dirname(os.path.dirname(f)) == src.rstrip("/")
        patterns = [r"\bcrate::"]
        if top_level:
            patterns.append(r"(?<![:\w])super::")
        for pat in patterns:
            for m in re.finditer(pat, code):
                for seg in first_segments(code, m.end()):
                    b = seg if seg in modules else reexports.get(seg)
                    if b and b != a:
                        line = code.count("\n", 0, m.start()) + 1
                        edges.setdefault((a, b), f"{os.path.relpath(f)}:{line}")
    return edges


def cycles(edges):
    """Every elementary cycle, each once, from its smallest node."""
    adj = {}
    for a, b in edges:
        adj.setdefault(a, set()).add(b)
    found = []
    for start in sorted(adj):
        stack = [(start, [start])]
        while stack:
            node, path = stack.pop()
            for nxt in sorted(adj.get(node, ())):
                if nxt == start:
                    found.append(path + [start])
                elif nxt > start and nxt not in path:
                    stack.append((nxt, path + [nxt]))
    return found


def self_test():
    """The check finds a planted cycle through a re-export, a group and `super::`, and ignores
    comments, strings and test code."""
    import tempfile

    files = {
        "lib.rs": "mod a;\nmod b;\nmod c;\npub use c::Thing;\n",
        "a.rs": "use crate::{b::X, c};\n// crate::nowhere in a comment\n",
        "b.rs": "pub struct X;\nfn f() -> super::Thing { todo!() }\nconst S: &str = \"crate::a\";\n",
        "c/mod.rs": "pub struct Thing;\nuse crate::a;\n#[cfg(test)]\nmod tests { use crate::b; }\n",
    }
    with tempfile.TemporaryDirectory() as d:
        for name, text in files.items():
            os.makedirs(os.path.dirname(os.path.join(d, name)), exist_ok=True)
            open(os.path.join(d, name), "w").write(text)
        edges = graph(d)
        assert set(edges) == {("a", "b"), ("a", "c"), ("b", "c"), ("c", "a")}, edges
        assert sorted(map(tuple, cycles(edges))) == [("a", "b", "c", "a"), ("a", "c", "a")], cycles(edges)
    print("self-test: ok")


def main(argv):
    if argv == ["--self-test"]:
        self_test()
        return 0
    roots = argv or ["dgn-core/src", "src", "envs/src"]
    bad = 0
    for src in roots:
        edges = graph(src)
        found = cycles(edges)
        print(f"{src}: {len({a for a, _ in edges} | {b for _, b in edges})} modules, {len(edges)} edges, {len(found)} cycles")
        for c in found:
            bad += 1
            hops = ", ".join(f"{a} -> {b} at {edges[(a, b)]}" for a, b in zip(c, c[1:]))
            print(f"  cycle {' -> '.join(c)}: {hops}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
