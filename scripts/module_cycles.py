#!/usr/bin/env python3
"""Import cycles between the modules of each crate, and between the crates.

Reads every `crate::a::b` path in crates/*/src and the `[dependencies]` of every crate's
Cargo.toml; prints each strongly connected component of more than one module, and exits 1
if there is any. Run from the repository root: `python3 scripts/module_cycles.py`.
"""
import pathlib, re, sys

root = pathlib.Path(__file__).resolve().parent.parent / "crates"

def module_of(src, path):
    rel = path.relative_to(src).with_suffix("")
    parts = [p for p in rel.parts if p not in ("lib", "main", "mod")]
    return "::".join(parts) or "crate"

def sccs(graph):
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    def visit(v):
        index[v] = low[v] = counter[0]; counter[0] += 1
        stack.append(v); on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w); low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop(); on.discard(w); comp.append(w)
                if w == v: break
            out.append(comp)
    sys.setrecursionlimit(10000)
    for v in list(graph):
        if v not in index:
            visit(v)
    return [c for c in out if len(c) > 1]

found = False
for crate in sorted(root.iterdir()):
    src = crate / "src"
    if not src.is_dir():
        continue
    files = {module_of(src, p): p for p in src.rglob("*.rs")}
    graph = {m: set() for m in files}
    for m, p in files.items():
        text = p.read_text()
        # Paths in test modules are dropped: `use super::*` there is not a dependency.
        text = text.split("#[cfg(test)]")[0]
        # Doc comments and comments link to modules without depending on them.
        text = "\n".join(l for l in text.splitlines() if not l.lstrip().startswith("//"))
        for path in re.findall(r"\bcrate::((?:[a-z_][a-z0-9_]*::)*[a-z_][a-z0-9_]*)", text):
            parts = path.split("::")
            for k in range(len(parts), 0, -1):
                target = "::".join(parts[:k])
                if target in files and target != m:
                    # a module depends on a submodule of its own folder only through mod.rs
                    if not (m != "crate" and target.startswith(m + "::")):
                        graph[m].add(target)
                    break
    for comp in sccs(graph):
        found = True
        print(f"{crate.name}: cycle among {', '.join(sorted(comp))}")

deps = {}
for crate in sorted(root.iterdir()):
    toml = crate / "Cargo.toml"
    if toml.exists():
        text = toml.read_text().split("[dev-dependencies]")[0]
        deps[crate.name] = set(re.findall(r"^(jmpp-[a-z]+)\s*=", text, re.M))
for comp in sccs(deps):
    found = True
    print(f"crates: cycle among {', '.join(sorted(comp))}")
print("module cycles: none" if not found else "module cycles found")
sys.exit(1 if found else 0)
