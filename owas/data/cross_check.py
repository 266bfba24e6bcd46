#!/usr/bin/env python3
"""Cross-checks the published transcriptions of the OWAS action-category table.

Reads transcriptions.txt, takes one vote per copying family (the most common value among the
family's members, cell by cell), the majority of the families' votes per cell, prints every
cell on which any source departs from that majority, checks that the sources whose repository
is identified give the same consensus on their own, and writes owas_action_categories.csv
(header back,arms,legs,load,ac; back slowest, load fastest). Then reads
time_based_transcriptions.txt, checks that its sources agree cell by cell, and writes
owas_time_based.csv. Needs only the standard library.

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


def consensus_of(sources):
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
    return consensus, families


def time_based():
    blocks, current = [], None
    for line in (HERE / "time_based_transcriptions.txt").read_text().splitlines():
        if line.startswith("source "):
            current = {"id": line.split()[1].rstrip(":"), "rows": {}}
            blocks.append(current)
        elif current is not None and ":" in line and not line.startswith("#"):
            key, values = line.split(":")
            current["rows"][tuple(key.split())] = values.split()
    first = blocks[0]["rows"]
    for b in blocks[1:]:
        if b["rows"] != first:
            raise SystemExit(f"time-based source {b['id']} disagrees with {blocks[0]['id']}")
    cells = sum(len(v) for v in first.values())
    print(f"time-based: {len(blocks)} sources agree on all {cells} cells")
    header = "part,code," + ",".join(f"le{10 * i}" for i in range(1, 11))
    rows = [header] + [",".join([part, code, *values]) for (part, code), values in first.items()]
    (HERE / "owas_time_based.csv").write_text("\n".join(rows) + "\n")
    print("wrote owas_time_based.csv")


def main():
    sources = parse(HERE / "transcriptions.txt")
    consensus, families = consensus_of(sources)
    cells = sorted(consensus)
    identified = [s for s in sources if s["provenance"].startswith("GitHub")]
    alone, _ = consensus_of(identified)
    if alone != consensus:
        raise SystemExit("the identified sources alone give another consensus")
    print(f"{len(identified)} sources with an identified repository give the same consensus alone")
    print(f"{len(sources)} sources in {len(families)} families")
    for cell in cells:
        dissent = [f"{s['id']}={s['cells'][cell]}" for s in sources if s["cells"][cell] != consensus[cell]]
        if dissent:
            print(f"back {cell[0]} arms {cell[1]} legs {cell[2]} load {cell[3]}: "
                  f"consensus {consensus[cell]}; {', '.join(dissent)}")
    rows = ["back,arms,legs,load,ac"] + [",".join(map(str, (*c, consensus[c]))) for c in cells]
    (HERE / "owas_action_categories.csv").write_text("\n".join(rows) + "\n")
    print("wrote owas_action_categories.csv")
    time_based()


if __name__ == "__main__":
    main()
