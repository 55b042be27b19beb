"""The `combined-delta` command: |Delta p_c| of the combined criterion under each reading of Eq. (bcT3).

The table of docs/notes/reproduction.md (gamma = 1e8, nu = 1/3, default accuracy), from barrier.combined.delta_table.
"""

from __future__ import annotations


def print_delta_table(rows, log=print) -> None:
    """The rows of barrier.combined.delta_table as the table of docs/notes/reproduction.md."""
    log(f"{'Tbar':>6s} {'q* from':>7s} {'Tbar':>12s} {'dimples':>7s} {'alpha':>5s} {'p_c dr':>8s} {'act.':>8s} "
        f"{'combined':>9s} {'|dp| vs dr':>10s} {'vs same':>8s} {'paper':>6s}")
    for r in rows:
        pcc = "-" if r["pc_combined"] is None else f"{r['pc_combined']:.4f}"
        dd = "-" if r["delta_vs_dr"] is None else f"{100 * r['delta_vs_dr']:.1f}%"
        ds = "-" if r["delta_vs_same"] is None else f"{100 * r['delta_vs_same']:.1f}%"
        log(f"{r['tbar']:6g} {r['q_star_from']:>7s} {r['tbar_mode']:>12s} {r['dimples']:7d} {r['exponent']:5.2f} "
            f"{r['pc_rg_dr']:8.4f} {r['pc_activation']:8.4f} {pcc:>9s} {dd:>10s} {ds:>8s} "
            f"{100 * r['paper_delta']:5.0f}%")


def cmd_combined_delta(a) -> int:
    from shellbuckle.barrier.combined import delta_table

    print_delta_table(delta_table())
    return 0


def add_cli(sub):
    p = sub.add_parser("combined-delta", help="|p_c(renormalization only) - p_c(combined)| under each reading "
                                              "of Eq. (bcT3), against the paper's conclusions")
    p.set_defaults(func=cmd_combined_delta)
