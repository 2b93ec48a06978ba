#!/usr/bin/env python3
"""Fails if an include goes against the libraries' order (docs/architecture.md).

Libraries, each allowed to include only itself and those before it:
  geometry < fields < integration < io < optimizer < mesh < apps
A header is owned by the library whose include/ or internal/ folder holds it.
Also fails if a contract header (include/) includes an internal one, if two
headers are found under one name, or if the files' includes form a cycle.
Usage: check_layering.py SOURCE_DIR
"""
import os
import re
import sys

ORDER = [
    ("geometry", "kernel/geometry"),
    ("fields", "kernel/fields"),
    ("integration", "kernel/integration"),
    ("io", "kernel/io"),
    ("optimizer", "optimizer"),
    ("mesh", "mesh"),
    ("apps", "apps"),
]
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def main(root):
    rank = {name: k for k, (name, _) in enumerate(ORDER)}
    owner = {}      # "opd/x.h" -> (library, "include" | "internal")
    files = []      # (library, path relative to root)
    errors = []
    for name, folder in ORDER:
        base = os.path.join(root, folder)
        if not os.path.isdir(base):
            continue
        for dirpath, _, names in os.walk(base):
            for n in sorted(names):
                if not n.endswith((".h", ".cpp")):
                    continue
                path = os.path.relpath(os.path.join(dirpath, n), root)
                files.append((name, path))
                for kind in ("include", "internal"):
                    prefix = os.path.join(folder, kind) + os.sep
                    if path.startswith(prefix):
                        key = path[len(prefix):]
                        if key in owner:
                            errors.append(f"{key}: defined twice ({owner[key][0]} and {name})")
                        owner[key] = (name, kind)
    edges = {}
    for name, path in files:
        text = open(os.path.join(root, path), encoding="utf-8").read()
        public = os.sep + "include" + os.sep in path
        for inc in INCLUDE.findall(text):
            if inc in owner:
                lib, kind = owner[inc]
                target = os.path.join(dict(ORDER)[lib], kind, inc)
                if rank[lib] > rank[name]:
                    errors.append(f"{path}: includes {inc} of {lib}, a later library than {name}")
                if public and kind == "internal":
                    errors.append(f"{path}: a contract header includes the internal header {inc}")
            elif inc.startswith("opd/"):
                errors.append(f"{path}: includes {inc}, which no library owns")
                continue
            else:
                target = os.path.normpath(os.path.join(os.path.dirname(path), inc))
                if not os.path.exists(os.path.join(root, target)):
                    continue  # a third-party or generated header
                if ".." in inc:
                    errors.append(f"{path}: includes {inc} across folders (use the owner's include/ or internal/)")
            edges.setdefault(path, set()).add(target)
    # Cycles among files (a .cpp is never included, so only headers can form one).
    state = {}

    def visit(node, stack):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                errors.append("include cycle: " + " -> ".join(stack[stack.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node, [])
    for e in errors:
        print("layering:", e)
    print(f"layering: {len(files)} files, {sum(len(v) for v in edges.values())} project includes, "
          f"{len(errors)} problems")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "."))
