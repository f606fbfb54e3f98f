#!/usr/bin/env python3
"""The include rules of ftstune's layers: every `#include "folder/..."` of a source file must name
a folder its own folder may use. The rules are the table between the layers markers of
docs/extending.md (the one place they live); a folder always uses itself.

    python3 scripts/check_layers.py [--rules FILE] [SOURCE_DIR]

(--rules: the markdown file holding the table, default SOURCE_DIR/docs/extending.md.)

Exit 0 when every include keeps the rules, 1 naming each file:line that breaks one (and the
rule), 2 when the table cannot be read. Also checked: Ceres' solver header (ceres/ceres.h)
only in tuning/ and tests/ (it compiles slowly; ceres/jet.h is the Jet alone).
"""
import os
import re
import sys

BEGIN, END = "<!-- layers:begin -->", "<!-- layers:end -->"
SOURCES = (".cpp", ".hpp", ".h", ".cc")
CERES_SOLVER = re.compile(r'^\s*#\s*include\s*[<"]ceres/ceres\.h[>"]')
OURS = re.compile(r'^\s*#\s*include\s*"([A-Za-z_]+)/[^"]+"')


def read_rules(path):
    """{folder: set of folders it may include} from the layers table of `path`."""
    try:
        text = open(path, encoding="utf-8").read()
    except OSError as e:
        print(f"check_layers: cannot read {path}: {e}", file=sys.stderr)
        sys.exit(2)
    if BEGIN not in text or END not in text:
        print(f"check_layers: {path}: no {BEGIN} ... {END} table", file=sys.stderr)
        sys.exit(2)
    rules = {}
    for line in text.split(BEGIN, 1)[1].split(END, 1)[0].splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 4 or not cells[0].startswith("`"):
            continue  # the header and its rule
        folders = re.findall(r"`([A-Za-z_]+)/`", cells[0])
        allowed = set(re.findall(r"`([A-Za-z_]+)/`", cells[-1]))
        for f in folders:
            rules[f] = allowed | {f}
    if not rules:
        print(f"check_layers: {path}: the layers table has no rows", file=sys.stderr)
        sys.exit(2)
    return rules


def check(root, rules):
    """Every breach as 'file:line: ...'."""
    breaches = []
    for folder in sorted(rules):
        base = os.path.join(root, folder)
        for dirpath, _, files in os.walk(base):
            for name in sorted(files):
                if not name.endswith(SOURCES):
                    continue
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, root)
                with open(path, encoding="utf-8", errors="replace") as f:
                    for n, line in enumerate(f, 1):
                        m = OURS.match(line)
                        if m and m.group(1) in rules and m.group(1) not in rules[folder]:
                            may = ", ".join(f"{x}/" for x in sorted(rules[folder]))
                            breaches.append(f"{rel}:{n}: includes {m.group(1)}/, but {folder}/ may include only {may} "
                                            f"(docs/extending.md, the layers table)")
                        if CERES_SOLVER.match(line) and folder not in ("tuning", "tests"):
                            breaches.append(f"{rel}:{n}: includes ceres/ceres.h, the solver, which only tuning/ and "
                                            f"tests/ may (ceres/jet.h is the Jet alone)")
    return breaches


def main():
    args = sys.argv[1:]
    rules_file = None
    if len(args) >= 2 and args[0] == "--rules":
        rules_file, args = args[1], args[2:]
    root = os.path.abspath(args[0] if args else os.path.join(os.path.dirname(__file__), ".."))
    rules = read_rules(rules_file or os.path.join(root, "docs", "extending.md"))
    breaches = check(root, rules)
    for b in breaches:
        print(b)
    if breaches:
        print(f"check_layers: {len(breaches)} include(s) break the layer rules", file=sys.stderr)
        return 1
    print(f"check_layers: {len(rules)} layers, every include keeps the rules")
    return 0


if __name__ == "__main__":
    sys.exit(main())
