"""The period doublings of an atlas, what started at each, and its cascades (docs/atlas.md,
"Period doubling").

Run: ``.venv/bin/python docs/results/period_doublings.py ATLAS`` (markdown on stdout).
A *cascade* is a chain of doublings: one on a branch of period n, the nearest doubling
on the branch of period 2n started there, and so on; for each chain the spacings
ΔE_k = E_{k+1} − E_k of successive doublings and their ratios ΔE_k / ΔE_{k+1}
(Feigenbaum's δ ≈ 4.669 for dissipative maps, ≈ 8.721 for area-preserving ones).
"""

from __future__ import annotations

import argparse

from gaitatlas.atlas import Atlas
from gaitatlas.atlas.store import stop_reason_class


def main(path: str) -> None:
    with Atlas.open(path) as a:
        bifs = {b["id"]: b for b in a.bifurcations()}
        brs = {b["id"]: b for b in a.branches()}
        tasks = a.conn.execute("SELECT bifurcation_id, status, branch_id, note, period FROM tasks "
                               "WHERE period > 1").fetchall()
    pds = [b for b in bifs.values() if b["kind"] == "period_doubling"]
    by_bif = {}
    for fid, status, bid, note, period in tasks:
        by_bif.setdefault(fid, []).append((status, bid, note, period))
    print(f"{len(pds)} period doublings in {path}; branches by period: "
          f"{ {p: sum(1 for b in brs.values() if b['period'] == p) for p in sorted({b['period'] for b in brs.values()})} }\n")
    print("| F | period | pattern | on branch | E | v | \\|μ+1\\| | started there |")
    print("|---|---|---|---|---|---|---|---|")
    for b in sorted(pds, key=lambda x: x["id"]):
        on = [x for x in b["branches"] if brs.get(x, {}).get("period") == b["period"]]
        started = []
        for status, bid, note, period in by_bif.get(b["id"], []):
            if status == "done":
                r = brs[bid]
                started.append(f"B{bid} (period {period}, E {r['energy_range'][0]:.3f}–{r['energy_range'][1]:.3f}, "
                               f"{stop_reason_class(r['stop_reason'])})")
            elif status == "duplicate":
                started.append(f"B{bid} again (duplicate)")
            elif status == "pending":
                started.append(f"period {period}: pending")
            else:
                started.append(f"period {period}: failed ({(note or '')[:70]})")
        if not started:
            started = ["—"]
        print(f"| F{b['id']} | {b['period']} | {b['pattern']} | {', '.join(f'B{x}' for x in on)} | "
              f"{b['energy']:.5f} | {b['speed']:+.4f} | {b['extra_multiplier']:.0e} | {'; '.join(started)} |")
    # what the doublings' tasks gave
    outcome: dict[str, int] = {}
    for fid, status, bid, note, period in tasks:
        if status == "failed":
            key = "failed: " + stop_reason_class((note or "").replace("seed map failed: ", "seed map failed "))
        else:
            key = status
        outcome[key] = outcome.get(key, 0) + 1
    print("\nTasks of period > 1 by outcome:\n")
    for k, n in sorted(outcome.items(), key=lambda kv: -kv[1]):
        print(f"- {k}: {n}")
    # cascades
    started_by = {}
    for fid, status, bid, note, period in tasks:
        if status == "done":
            started_by.setdefault(fid, []).append(bid)

    def chains(fid, seq):
        b = bifs[fid]
        seq = seq + [b]
        out = []
        for bid in started_by.get(fid, []):
            nxt = [x for x in pds if bid in x["branches"] and x["period"] == brs[bid]["period"]]
            if nxt:
                out += chains(min(nxt, key=lambda x: abs(x["energy"] - b["energy"]))["id"], seq)
        return out or [seq]

    print("\nCascades (chains of at least three doublings):\n")
    seen = set()
    for b in sorted(pds, key=lambda x: x["id"]):
        if b["period"] != 1:
            continue
        for seq in chains(b["id"], []):
            key = tuple(x["id"] for x in seq)
            if len(seq) < 3 or key in seen:
                continue
            seen.add(key)
            E = [x["energy"] for x in seq]
            d = [E[i + 1] - E[i] for i in range(len(E) - 1)]
            ratios = [d[i] / d[i + 1] for i in range(len(d) - 1)]
            print(f"- {seq[0]['pattern']}: " + " → ".join(
                f"F{x['id']} (period {x['period']}, E {x['energy']:.7f}, v {x['speed']:+.4f})" for x in seq))
            print(f"  spacings ΔE {', '.join(f'{x:.4e}' for x in d)}; ratios {', '.join(f'{x:.3f}' for x in ratios)}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("atlas")
    main(ap.parse_args().atlas)
