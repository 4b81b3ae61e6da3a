#!/usr/bin/env python3
"""Every reference to the mathematics resolves (run by .ci/run).

    python3 scripts/check-math-refs.py

- Each `docs/math.md §N` (or `math.md §N`) cited in the code or the docs names a section of
  docs/math.md (a heading `## §N.`).
- Each paper label cited in the code (`[eq:23]`, `[as:1]`, …) is explained in docs/math.md.
- Each function in ARCHITECTURE.md's equation table (`module::function` or
  `module::Type::method` in backticks) exists in crates/sporadic-core/src.
- No reference to the old, out-of-repository `MATH.md` is left.
Exit status 1 with the list of what does not resolve.
"""
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CORE = os.path.join(ROOT, "crates", "sporadic-core", "src")


def files(exts, roots):
    for r in roots:
        for d, _, fs in os.walk(os.path.join(ROOT, r)):
            if "target" in d.split(os.sep) or "node_modules" in d.split(os.sep):
                continue
            for f in fs:
                if f.endswith(exts):
                    yield os.path.join(d, f)


def main():
    problems = []
    math = open(os.path.join(ROOT, "docs", "math.md"), encoding="utf-8").read()
    sections = set(re.findall(r"^## §([0-9]+[a-z]?)\.", math, re.M))
    sources = list(files((".rs",), ["crates", "src", "tests"]))
    docs = [os.path.join(ROOT, f) for f in ("README.md", "ARCHITECTURE.md")] + list(
        files((".md",), ["docs"]))
    cited = 0
    for path in sources + docs:
        text = open(path, encoding="utf-8").read()
        rel = os.path.relpath(path, ROOT)
        for m in re.finditer(r"math\.md §([0-9]+[a-z]?)", text):
            cited += 1
            if m.group(1) not in sections:
                problems.append(f"{rel}: docs/math.md §{m.group(1)} does not exist")
        if re.search(r"(?<![/\w])MATH\.md", text) and not rel.startswith("docs"):
            problems.append(f"{rel}: cites MATH.md, which is not in the repository (docs/math.md)")
    labels = 0
    for path in sources:
        text = open(path, encoding="utf-8").read()
        for m in re.finditer(r"\[((?:eq|as|prop|thm):[^\]\s]+)\]", text):
            labels += 1
            if f"[{m.group(1)}]" not in math:
                problems.append(
                    f"{os.path.relpath(path, ROOT)}: [{m.group(1)}] is not explained in docs/math.md")
    arch = open(os.path.join(ROOT, "ARCHITECTURE.md"), encoding="utf-8").read()
    table = arch[arch.find("## Where each equation lives"):]
    table = table[:table.find("\n## ", 5)]
    functions = 0
    for name in re.findall(r"`([a-z_]+(?:::[A-Za-z_]+)+)`", table):
        functions += 1
        parts = name.split("::")
        module, item = parts[0], parts[-1]
        candidates = [os.path.join(CORE, module + ".rs"), os.path.join(CORE, module, "mod.rs")]
        if os.path.isdir(os.path.join(CORE, module)):
            candidates += [os.path.join(CORE, module, f) for f in os.listdir(os.path.join(CORE, module))]
        text = "".join(open(c, encoding="utf-8").read() for c in candidates if os.path.isfile(c))
        if not re.search(rf"\b(fn|struct|enum|mod)\s+{re.escape(item)}\b", text):
            problems.append(f"ARCHITECTURE.md: `{name}` does not exist")
    for p in problems:
        print(p)
    print(f"{cited} section references, {labels} paper labels, {functions} functions checked; "
          f"{len(problems)} unresolved")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
