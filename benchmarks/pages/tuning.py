"""docs/results/tuning.md: what tuning reaches on the thesis's table and on the scale frontier."""

from __future__ import annotations

from .core import fixed, provenance, rendering, table


@rendering("tuning.table_5_11", "table_5_11.json")
def table_5_11(d: dict) -> str:
    scales = d["scales"]
    rows = []
    for mca, cells in d["cells"].items():
        thesis = d["thesis_MF"][mca]
        rows.append(
            (
                mca,
                *(
                    f"{cells[k]['MF']} ({fixed(cells[k]['k_S1'])}) [{t}]"
                    for k, t in zip(scales, thesis, strict=True)
                ),
            )
        )
    s = d["summary"]
    return (
        table(("MCA", *scales), rows)
        + f"\n\nCell: MF (k_S1) [thesis's manual MF]. {s['cells_ge_thesis']} of {s['cells']} cells"
        f" ≥ the thesis's MF ({s['cells_above_thesis']} above, {s['cells_below_thesis']} below);"
        f" {s['cells_MF_ge_14']} cells at"
        f" MF ≥ 14 (thesis: {s['thesis_cells_MF_ge_14']}),"
        f" {len(s['cells_MF_ge_14_k_S1_outside_0.9_1'])} of them with k_S1 outside [0.9, 1]."
        f"\n\n- command: {d['command']}\n- code: {d['commit'][:7]}, {d['budget']} evaluations per cell,"
        f" sampler {d['sampler']}, seed {d['seed']}, {d['wall_s'] / 60:.0f} min wall on the shared 2-core box"
    )


@rendering("tuning.table_5_11_ge_thesis", "table_5_11.json", block=False)
def ge_thesis(d: dict) -> str:
    return f"{d['summary']['cells_ge_thesis']} of {d['summary']['cells']}"


@rendering("tuning.table_5_11_mf14", "table_5_11.json", block=False)
def mf14(d: dict) -> str:
    return str(d["summary"]["cells_MF_ge_14"])


@rendering("tuning.frontier", "frontier.json")
def frontier(d: dict) -> str:
    rows = [
        (
            "MPC*" if s["mca"] == "MPC" else s["mca"],
            fixed(s["k_S"], 3),
            s["MF"],
            s["evaluations"],
            "–" if s["thesis_k_S"] is None else fixed(s["thesis_k_S"]),
        )
        for s in d["studies"]
    ]
    return (
        table(("MCA", "largest k_S with MF ≥ 14", "MF there", "evaluations", "thesis"), rows)
        + "\n\n"
        + provenance(d)
    )
