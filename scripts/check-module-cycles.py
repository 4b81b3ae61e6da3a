#!/usr/bin/env python3
"""No import cycle between the modules of a crate (run by .ci/run).

    python3 scripts/check-module-cycles.py [CRATE_SRC ...]

For each crate source directory (default: every crate of the workspace), builds the graph
"module A uses module B" from `crate::…` and `super::…` paths in A's file (every file is a
module: `engine/kernels.rs` is `engine::kernels`), leaving out what a module and its own
submodules say of each other (containment, not an import) and `#[cfg(test)]` blocks (tests may
use anything), and reports every cycle. Exit status 1 when there is one.
"""
import os
import re
import sys

CRATES = ["crates/sporadic-core/src", "crates/sporadic-cli/src", "src"]


def module_path(rel):
    """The module a file is: src/engine/kernels.rs -> engine::kernels, engine/mod.rs -> engine."""
    parts = rel[:-3].split(os.sep)
    if parts[-1] == "mod":
        parts = parts[:-1]
    if parts in (["lib"], ["main"]):
        return ""
    return "::".join(parts)


def strip_comments(text):
    """Drops // comments (doc comments name modules without importing them)."""
    return "\n".join(line.split("//", 1)[0] for line in text.splitlines())


def strip_tests(text):
    """Drops `#[cfg(test)] mod tests { … }` blocks: tests may use any module."""
    out, i = [], 0
    while True:
        j = text.find("#[cfg(test)]", i)
        if j < 0:
            out.append(text[i:])
            return "".join(out)
        out.append(text[i:j])
        k = text.find("{", j)
        if k < 0:
            return "".join(out)
        depth, m = 0, k
        while m < len(text):
            if text[m] == "{":
                depth += 1
            elif text[m] == "}":
                depth -= 1
                if depth == 0:
                    break
            m += 1
        i = m + 1


def resolve(path, modules):
    """The longest known module prefix of a path such as engine::kernels::step_batch."""
    parts = path.split("::")
    for k in range(len(parts), 0, -1):
        cand = "::".join(parts[:k])
        if cand in modules:
            return cand
    return None


def related(a, b):
    """Ancestor and descendant: containment, not an import."""
    return a == b or a == "" or b == "" or b.startswith(a + "::") or a.startswith(b + "::")


def graph(src):
    texts = {}
    for root, _, files in os.walk(src):
        for f in files:
            if f.endswith(".rs"):
                rel = os.path.relpath(os.path.join(root, f), src)
                if rel.startswith("bin" + os.sep):
                    continue
                texts[module_path(rel)] = strip_tests(strip_comments(
                    open(os.path.join(root, f), encoding="utf-8").read()))
    modules = set(texts)
    edges = {m: set() for m in modules if m}
    for mod, text in texts.items():
        if not mod:
            continue
        paths = re.findall(r"\bcrate::((?:[a-z_][a-z0-9_]*::)*[a-z_][a-z0-9_]*)", text)
        # `use super::{a, b}` and `super::a::b`: relative to the parent module.
        parent = mod.rsplit("::", 1)[0] if "::" in mod else ""
        for rest in re.findall(r"\bsuper::((?:[a-z_][a-z0-9_]*::)*[a-z_][a-z0-9_]*)", text):
            paths.append(f"{parent}::{rest}" if parent else rest)
        for group in re.findall(r"\bsuper::\{([^}]*)\}", text):
            for name in re.findall(r"([a-z_][a-z0-9_]*)", group):
                paths.append(f"{parent}::{name}" if parent else name)
        for p in paths:
            target = resolve(p, modules)
            if target and not related(mod, target):
                edges[mod].add(target)
    return edges


def collapsed(edges):
    """The same graph between top-level modules (a module with all its submodules)."""
    top = lambda m: m.split("::")[0]
    out = {}
    for m, targets in edges.items():
        out.setdefault(top(m), set()).update(top(t) for t in targets if top(t) != top(m))
    return out


def cycles(edges):
    found, state, stack = [], {}, []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(edges.get(m, ())):
            if state.get(n) == 1:
                found.append(stack[stack.index(n):] + [n])
            elif n not in state:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(edges):
        if m not in state:
            visit(m)
    return found


def main():
    bad = False
    for src in sys.argv[1:] or CRATES:
        files = graph(src)
        for level, edges in (("top-level modules", collapsed(files)), ("files", files)):
            cyc = cycles(edges)
            n = sum(len(v) for v in edges.values())
            if cyc:
                bad = True
                for c in cyc:
                    print(f"{src}: import cycle between {level}: {' -> '.join(c)}")
            else:
                print(f"{src}: {len(edges)} {level}, {n} dependencies, no import cycle")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
