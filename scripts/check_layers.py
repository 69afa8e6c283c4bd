#!/usr/bin/env python3
"""Checks that relief's library folders form the layers their CMakeLists.txt declare.

Each folder renderer/src/<name>/ is one static library (relief_layer(<name> SOURCES ...
LAYERS ...) in its CMakeLists.txt), and renderer/CMakeLists.txt adds the folders bottom-up.
This script fails (exit 1, one line per problem) when
  * a folder uses a layer that is not added before it (an upward or circular dependency),
  * a file #includes a folder that is neither its own nor one of its layers (directly or
    through them),
  * a .cpp file of a folder is missing from its SOURCES (or SOURCES names a missing file),
  * a folder of renderer/src is not a layer (cli, the executable on top, may include any),
  * code in renderer/src names RELIEF_SOURCE_DIR (an installed relief has no source tree:
    shipped files are found beside the executable, core/install_layout.h).
With --dot it prints the layer graph in Graphviz form instead (docs/architecture.md).

Usage: check_layers.py [--dot] [REPO]   (REPO: the repository root, default: this script's ..)
"""
import os
import re
import sys

TOP = "cli"  # the executable: may include every layer


def parse_order(renderer_cmake):
    with open(renderer_cmake) as f:
        text = f.read()
    m = re.search(r"foreach\(layer\s+([^)]*)\)\s*\n\s*add_subdirectory\(src/\$\{layer\}\)", text)
    if not m:
        raise SystemExit(renderer_cmake + ": no `foreach(layer ...) add_subdirectory(...)` list")
    return m.group(1).split()


def parse_layer(cmake_file):
    with open(cmake_file) as f:
        text = re.sub(r"#[^\n]*", "", f.read())
    m = re.search(r"relief_layer\((\w+)(.*?)\)", text, re.S)
    if not m:
        return None
    name, body = m.group(1), m.group(2)
    fields, key = {"SOURCES": [], "LAYERS": [], "LIBRARIES": []}, None
    for word in body.split():
        if word in fields:
            key = word
        elif key:
            fields[key].append(word)
    return name, fields["SOURCES"], fields["LAYERS"]


def includes_of(path):
    found = []
    with open(path, errors="replace") as f:
        for number, line in enumerate(f, 1):
            m = re.match(r'\s*#\s*include\s+"([a-z_]+)/', line)
            if m:
                found.append((number, m.group(1)))
    return found


def check(repo):
    src = os.path.join(repo, "renderer", "src")
    order = parse_order(os.path.join(repo, "renderer", "CMakeLists.txt"))
    problems, declared = [], {}
    for position, name in enumerate(order):
        cmake_file = os.path.join(src, name, "CMakeLists.txt")
        parsed = parse_layer(cmake_file) if os.path.exists(cmake_file) else None
        if not parsed or parsed[0] != name:
            problems.append(f"{cmake_file}: no relief_layer({name} ...)")
            continue
        _, sources, layers = parsed
        sources = [s for s in sources if "${" not in s]  # generated in the build tree
        for layer in layers:
            if layer not in order[:position]:
                problems.append(f"{cmake_file}: {name} uses {layer}, which is not a layer below it")
        declared[name] = (sources, [l for l in layers if l in order[:position]])
        folder = os.path.join(src, name)
        on_disk = sorted(f for f in os.listdir(folder) if f.endswith(".cpp"))
        for f in sorted(set(on_disk) - set(sources)):
            problems.append(f"{cmake_file}: {f} is in the folder but not in SOURCES")
        for f in sorted(set(sources) - set(on_disk)):
            problems.append(f"{cmake_file}: SOURCES names {f}, which does not exist")

    def closure(name, seen=None):
        seen = set() if seen is None else seen
        for layer in declared.get(name, ((), ()))[1]:
            if layer not in seen:
                seen.add(layer)
                closure(layer, seen)
        return seen

    for folder in sorted(os.listdir(src)):
        path = os.path.join(src, folder)
        if not os.path.isdir(path):
            continue
        for f in sorted(os.listdir(path)):
            if f.endswith((".h", ".cpp", ".txt")):
                with open(os.path.join(path, f), errors="replace") as text:
                    for number, line in enumerate(text, 1):
                        if "RELIEF_SOURCE_DIR" in line:
                            problems.append(f"renderer/src/{folder}/{f}:{number}: names "
                                            "RELIEF_SOURCE_DIR, a source-tree path")
        if folder == TOP:
            continue
        if folder not in declared:
            problems.append(f"{path}: a folder of renderer/src that is not a layer")
            continue
        allowed = closure(folder) | {folder}
        for f in sorted(os.listdir(path)):
            if not f.endswith((".h", ".cpp")):
                continue
            for number, target in includes_of(os.path.join(path, f)):
                if target not in allowed:
                    problems.append(f"renderer/src/{folder}/{f}:{number}: includes {target}/, "
                                    f"which is not below {folder}")
    return order, declared, problems


def dot(order, declared):
    lines = ["digraph relief {", "  rankdir=BT;", '  node [shape=box, fontname="sans"];']
    for name in order:
        for layer in declared.get(name, ((), ()))[1]:
            lines.append(f"  {name} -> {layer};")
    lines.append("}")
    return "\n".join(lines)


def main(argv):
    args = [a for a in argv if a != "--dot"]
    repo = args[0] if args else os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    order, declared, problems = check(repo)
    if "--dot" in argv:
        print(dot(order, declared))
        return 0
    for p in problems:
        print(p)
    if problems:
        print(f"check_layers: {len(problems)} problem(s)")
        return 1
    print(f"check_layers: {len(order)} layers, no include or link pointing up: "
          + " < ".join(order))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
