#!/usr/bin/env python3
"""Cross-checks the published transcriptions of the OWAS action-category table.

Reads transcriptions.txt, takes one vote per copying family (the most common value among the
family's members, cell by cell), the majority of the families' votes per cell, prints every
cell on which any source departs from that majority, and writes owas_action_categories.csv
(header back,arms,legs,load,ac; back slowest, load fastest). Needs only the standard library.

    python3 owas/data/cross_check.py
"""
from collections import Counter, defaultdict
from pathlib import Path

HERE = Path(__file__).resolve().parent


def parse(path):
    sources, current = [], None
    for line in path.read_text().splitlines():
        if line.startswith("source "):
            head, provenance = line.split(":", 1)
            _, sid, _, family = head.split()
            current = {"id": sid, "family": family, "provenance": provenance.strip(), "cells": {}}
            sources.append(current)
        elif line[:1] == "b" and current is not None:
            key, groups = line.split(":")
            back, arms = int(key[1]), int(key[3])
            for legs, group in enumerate(groups.split(), start=1):
                for load, digit in enumerate(group, start=1):
                    current["cells"][(back, arms, legs, load)] = int(digit)
    for s in sources:
        if len(s["cells"]) != 252:
            raise SystemExit(f"{s['id']}: {len(s['cells'])} cells, expected 252")
    return sources


def main():
    sources = parse(HERE / "transcriptions.txt")
    families = defaultdict(list)
    for s in sources:
        families[s["family"]].append(s)
    cells = sorted(sources[0]["cells"])
    consensus = {}
    for cell in cells:
        votes = Counter()
        for members in families.values():
            family_value = Counter(m["cells"][cell] for m in members).most_common(1)[0][0]
            votes[family_value] += 1
        (value, n), *rest = votes.most_common()
        if rest and rest[0][1] == n:
            raise SystemExit(f"cell {cell}: families tie {votes}")
        consensus[cell] = value
    print(f"{len(sources)} sources in {len(families)} families")
    for cell in cells:
        dissent = [f"{s['id']}={s['cells'][cell]}" for s in sources if s["cells"][cell] != consensus[cell]]
        if dissent:
            print(f"back {cell[0]} arms {cell[1]} legs {cell[2]} load {cell[3]}: "
                  f"consensus {consensus[cell]}; {', '.join(dissent)}")
    rows = ["back,arms,legs,load,ac"] + [",".join(map(str, (*c, consensus[c]))) for c in cells]
    (HERE / "owas_action_categories.csv").write_text("\n".join(rows) + "\n")
    print("wrote owas_action_categories.csv")


if __name__ == "__main__":
    main()
