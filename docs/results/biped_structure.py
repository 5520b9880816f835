"""The literature's branch structure of the biped (k_leg = 20, ω_swing = √5), read off an atlas.

Prints the table of docs/atlas.md ("The literature's branch structure, where it
is"): one row per structure the literature reports, the atlas's branches that
hold it (``B<id>``, the ids of ``gaitatlas atlas branches``) and the numbers
that locate it, all found by the explorer's names, gait classes and stored
bifurcations — nothing is typed in by hand, so the table follows the atlas
when the explorer changes. ``--write FILE`` replaces the table between the
markers ``<!-- structure:begin -->`` and ``<!-- structure:end -->`` of FILE
(written to a temporary file, then renamed); ``tests/test_docs_structure.py``
checks that docs/atlas.md holds the table of the default atlas.

Run: ``.venv/bin/python docs/results/biped_structure.py ATLAS [--write docs/atlas.md]``
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile
from pathlib import Path

from gaitatlas.atlas import Atlas

BEGIN, END = "<!-- structure:begin -->", "<!-- structure:end -->"


def _ids(branches) -> str:
    """``B1, B5–B8, B10``: consecutive ids as ranges."""
    ids = sorted(b["id"] for b in branches)
    out, i = [], 0
    while i < len(ids):
        j = i
        while j + 1 < len(ids) and ids[j + 1] == ids[j] + 1:
            j += 1
        out.append(f"B{ids[i]}" if j == i else f"B{ids[i]}/B{ids[j]}" if j == i + 1 else f"B{ids[i]}–B{ids[j]}")
        i = j + 1
    return ", ".join(out) if out else "—"


def _v(x: float) -> str:
    return f"{abs(x):.3f}"


def _range(bs, key: str, digits: int = 3) -> str:
    lo = min(b[key][0] for b in bs)
    hi = max(b[key][1] for b in bs)
    return f"{lo:.{digits}f}–{hi:.{digits}f}"


def _max_speed(bs) -> float:
    return max(max(abs(b["speed_range"][0]), abs(b["speed_range"][1])) for b in bs)


def _min_speed(bs) -> float:
    return min(min(abs(b["speed_range"][0]), abs(b["speed_range"][1])) for b in bs)


def _osc(name: str) -> int | None:
    m = re.search(r"(\d+) swing osc", name)
    return int(m.group(1)) if m else None


def rows(branches: list[dict], bifs: list[dict], points_of) -> list[tuple[str, str, str]]:
    """(literature, branches, v and E) per structure; a structure the atlas
    lacks gets "not in this atlas". ``points_of(branch id)``: the branch's
    points (``Atlas.points``)."""
    by_id = {b["id"]: b for b in branches}

    def class_speeds(cls):
        return [abs(p["speed"]) for b in branches if cls in b["gait_classes"]
                for p in points_of(b["id"]) if p["gait_class"] == cls]
    bif = {f["id"]: f for f in bifs}

    def named(pred, pattern: str | None = None):
        return [b for b in branches if pred(b["name"]) and (pattern is None or b["pattern"] == pattern)]

    def has_class(cls):
        return [b for b in branches if cls in b["gait_classes"]]

    out = []
    # 1. running in place and the running branches leaving it
    rip = named(lambda n: n.startswith("running in place"))
    run = named(lambda n: n.startswith("running,"))
    per_osc = {}
    for b in run:
        per_osc.setdefault(_osc(b["name"]), []).append(b)
    run1 = [b for b in per_osc.get(1, []) if b["pattern"] == rip[0]["pattern"]] if rip else []
    out.append(("running in place, with running with 1, 2, 3 swing oscillations (forward/backward)",
                f"{_ids(rip)}; " + "; ".join(f"{_ids(bs)} ({k})" for k, bs in sorted(per_osc.items()) if k),
                f"1 osc.: v ≤ {_max_speed(run1):.2f}, E {_range(run1, 'energy_range')}" if run1 else "—"))
    # 2. grounded running: where the flight vanishes (a footfall change into it) and its lowest speed
    gr = has_class("grounded running")
    vanish = [bif[i] for b in gr for i in b["from"] if i in bif and bif[i]["kind"] == "footfall_change"]
    text = []
    if vanish:
        f = vanish[0]
        text.append(f"flight vanishes at v {_v(f['speed'])}, E {f['energy']:.4f}")
    if gr:
        text.append(f"lowest speed {min(class_speeds('grounded running')):.3f}")
    out.append(("grounded running whose flight vanishes at low speed", _ids(gr), "; ".join(text) or "not in this atlas"))
    # 3. hopping in place and forward hopping
    hip = named(lambda n: n.startswith("hopping in place"))
    hop = named(lambda n: n.startswith("hopping,"))
    first = [b for b in hop if hip and b["pattern"] == hip[0]["pattern"]]
    out.append(("hopping in place with forward hopping", f"{_ids(hip)}; {_ids(hop)}",
                f"{hip[0]['pattern']}: v ≤ {_max_speed(first):.2f}, E {_range(first, 'energy_range')}" if first else "—"))
    # 4. galloping in place, with the energies of the branch points it leaves from
    gip = named(lambda n: n.startswith("galloping in place"))
    starts = sorted({round(bif[i]["energy"], 4) for b in gip for i in b["from"] if i in bif})
    out.append(("galloping in place", _ids(gip),
                "from hopping in place at E " + ", ".join(f"{e:.4f}" for e in starts) if starts else "—"))
    # 5. bipedal galloping from forward hopping (leaving at a branch point, the footfall changes along it,
    #    and where it rejoins a stored branch)
    gal = named(lambda n: "bipedal galloping" in n)
    leave = [bif[i] for b in gal for i in b["from"]
             if i in bif and bif[i]["kind"] == "branch_point" and any(
                 by_id[j]["name"].startswith("hopping,") for j in bif[i]["branches"] if j in by_id)]
    two = [b for b in gal if "two flight" in b["name"]]
    text = []
    if leave:
        f = min(leave, key=lambda f: f["energy"])
        text.append(f"leaves forward hopping at v {_v(f['speed'])}, E {f['energy']:.4f}")
    if two:
        text.append(f"two flights v {_v(_min_speed(two))}–{_v(_max_speed(two))}")
    rejoin = [b for b in gal if b["stop_reason"].startswith("rejoins branch")
              and by_id.get(int(b["stop_reason"].split()[2]), {}).get("name", "").startswith("hopping,")]
    text.append(f"rejoins forward hopping: {_ids(rejoin)}" if rejoin else "does not rejoin forward hopping here")
    out.append(("bipedal galloping from its branch point on forward hopping, through two flights, back into "
                "forward hopping", _ids(gal), "; ".join(text)))
    # 6. skipping in place and forward skipping
    sip = named(lambda n: n.startswith("skipping in place"))
    # the branches that pass skipping (M45: from either half-stride section a branch from skipping in
    # place may begin as 4-beat hopping, "4-beat hopping → skipping → …")
    def classes_of(n):
        return n.split(", ")[0].split(" → ")

    skip = named(lambda n: "skipping" in classes_of(n))
    meets = [b for b in skip if b["stop_reason"].startswith("rejoins branch")
             and by_id.get(int(b["stop_reason"].split()[2]), {}).get("name", "").startswith("hopping")]
    # at a degenerate in-place point (M37): skipping families starting on hopping in place
    degen = []
    for f in bifs:
        if not (f.get("detail") or {}).get("degenerate"):
            continue
        on = [by_id[i] for i in f["branches"] if i in by_id and by_id[i]["name"].startswith("hopping in place")]
        sk = [by_id[i] for i in f["branches"] if i in by_id and by_id[i] in skip]
        four = [by_id[i] for i in f["branches"] if i in by_id and classes_of(by_id[i]["name"]) == ["4-beat hopping"]]
        if on and (sk or four):
            degen.append(f"at hopping in place ({_ids(on)}) E {f['energy']:.4f}: "
                         + ", ".join(([_ids(sk)] if sk else []) + ([f"{_ids(four)} (4-beat hopping only)"] if four else [])))
    out.append(("skipping in place and forward skipping; skipping meeting hopping", f"{_ids(sip)}; {_ids(skip)}",
                (f"skipping v ≤ {_max_speed(skip):.2f}; " if skip else "")
                + ("meets hopping " + "; ".join(degen) + "; forward hopping: " if degen else "")
                + (f"meets hopping: {_ids(meets)}" if meets else
                   "not met (nor up to E 100, v 20: docs/results/skipping-ends.json)" if degen else
                   "meeting hopping: not in this atlas (nor up to E 100, v 20: docs/results/skipping-ends.json)")))
    # 7. walking: 4-beat hopping through double-humped, level and triple-humped walking
    walk = named(lambda n: "walking" in n)
    tri = has_class("triple-humped walking")
    text = []
    if walk:
        text.append(f"v {_v(_min_speed(walk))}–{_v(_max_speed(walk))}, E {_range(walk, 'energy_range')}")
    if tri:
        text.append(f"triple-humped v {min(class_speeds('triple-humped walking')):.4f}–"
                    f"{max(class_speeds('triple-humped walking')):.4f}")
    four = [b for b in has_class("4-beat hopping") if any("walking" in c for c in b["gait_classes"])]
    out.append(("walking from double-humped through level to triple-humped walking, into 4-beat hopping",
                f"{_ids(walk)} ({len(four)} with 4-beat hopping)", "; ".join(text) or "not in this atlas"))
    return out


def table(path) -> str:
    with Atlas.open(path) as a:
        found = rows(a.branches(), a.bifurcations(), a.points)
    lines = ["| literature | branches | v (√(g l0)), E (M g l0) |", "|---|---|---|"]
    lines += [f"| {x} | {y} | {z} |" for x, y, z in found]
    return "\n".join(lines) + "\n"


def write(doc: Path, text: str) -> None:
    old = doc.read_text()
    if BEGIN not in old or END not in old:
        sys.exit(f"error: {doc} has no {BEGIN} … {END} markers")
    head, rest = old.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    new = f"{head}{BEGIN}\n{text}{END}{tail}"
    fd, tmp = tempfile.mkstemp(dir=doc.parent, prefix=f".{doc.name}.")
    with os.fdopen(fd, "w") as fh:
        fh.write(new)
    os.replace(tmp, doc)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("atlas")
    ap.add_argument("--write", type=Path, help="replace the table between the markers of this file")
    args = ap.parse_args()
    text = table(args.atlas)
    if args.write:
        write(args.write, text)
    else:
        print(text, end="")


if __name__ == "__main__":
    main()
