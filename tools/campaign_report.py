"""A campaign's table and report, for tools/campaign.py: runs.csv and runs.parquet (one row
per flight, the dispersed values named with their units, then the scores) and report.html
(the pass rate, the scores against each dispersed value, their distributions, the worst
flights with the command that flies each again alone, every flight), both written from the
rows; `report` writes the report again from the table.
"""

import base64
import csv
import html
import io
import json
import math
import os
import sys

from campaign_flight import refly_command

SCORES = ["outcome", "pass", "flight_pass", "ulog_pass", "hold_alt_err_max_m",
          "hold_pos_err_max_m", "att_err_rms_deg", "horiz_err_rms_m", "failsafes",
          "real_time_factor", "wall_s", "exit_code", "seed", "instance", "message", "run_dir"]



# ---- table -----------------------------------------------------------------------------------

def ordered_columns(meta):
    return ["run"] + list(meta["columns"].values()) + SCORES


def write_table(rows, meta, out):
    """runs.csv and runs.parquet: one row per flight, sorted by run."""
    rows = sorted(rows, key=lambda r: r["run"])
    cols = ordered_columns(meta)
    renamed = [{meta["columns"].get(k, k): v for k, v in r.items()} for r in rows]
    tmp = os.path.join(out, "runs.csv.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in renamed:
            w.writerow(["" if r.get(c) is None else
                        ("true" if r[c] is True else "false" if r[c] is False else r[c])
                        for c in cols])
    os.replace(tmp, os.path.join(out, "runs.csv"))
    import pyarrow as pa
    import pyarrow.parquet as pq
    kinds = {"run": pa.int64(), "outcome": pa.string(), "message": pa.string(),
             "run_dir": pa.string(), "pass": pa.bool_(), "flight_pass": pa.bool_(),
             "ulog_pass": pa.bool_(), "failsafes": pa.int64(), "exit_code": pa.int64(),
             "seed": pa.int64(), "instance": pa.int64()}
    for name, col in meta["columns"].items():
        kinds[col] = pa.int64() if meta["kinds"][name] == "whole" else pa.float64()
    schema = pa.schema([(c, kinds.get(c, pa.float64())) for c in cols])
    table = pa.Table.from_pylist([{c: r.get(c) for c in cols} for r in renamed], schema=schema)
    pq.write_table(table, os.path.join(out, "runs.parquet.tmp"))
    os.replace(os.path.join(out, "runs.parquet.tmp"), os.path.join(out, "runs.parquet"))


# ---- report ----------------------------------------------------------------------------------

def _png(fig):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    import matplotlib.pyplot as plt
    plt.close(fig)
    return "<img src='data:image/png;base64," + base64.b64encode(buf.getvalue()).decode() + "'>"


def _finite(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def worst(rows, n=8):
    """Failures first, then the largest hold errors."""
    def key(r):
        return (bool(r.get("pass")), -(r.get("hold_alt_err_max_m") or 0.0),
                -(r.get("hold_pos_err_max_m") or 0.0))
    return sorted(rows, key=key)[:n]


def write_report(rows, meta, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = sorted(rows, key=lambda r: r["run"])
    disp = meta["columns"]  # name -> column
    scores = [s for s in ("hold_alt_err_max_m", "hold_pos_err_max_m", "att_err_rms_deg",
                          "horiz_err_rms_m", "real_time_factor", "wall_s")
              if any(_finite(r.get(s)) for r in rows)]
    n_pass = sum(1 for r in rows if r.get("pass"))
    e = html.escape
    parts = [f"<!doctype html><meta charset='utf-8'><title>Campaign {e(os.path.basename(meta['spec']))}</title>",
             "<style>body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse;"
             "font-size:90%}td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}"
             "td.l{text-align:left}code{font-size:85%}.fail{background:#fdd}.pass{background:#dfd}"
             "</style>",
             f"<h1>Campaign {e(os.path.basename(meta['spec']))}</h1>",
             f"<p>{e(meta.get('description') or '')}</p>",
             f"<p>Spec <code>{e(meta['spec'])}</code>; runner <b>{e(meta['runner'])}</b>; "
             f"{len(rows)} of {meta['flights']} flights; campaign seed {meta['seed']}; "
             f"{e(meta.get('scheduler', ''))}; wall {meta.get('wall_s', float('nan')):.0f} s; "
             f"started {e(meta.get('started', ''))}.</p>",
             f"<h2>Pass rate: {n_pass}/{len(rows)} ({100.0 * n_pass / max(len(rows), 1):.0f} %)</h2>"]
    outcomes = {}
    for r in rows:
        outcomes[r.get("outcome")] = outcomes.get(r.get("outcome"), 0) + 1
    fp = sum(1 for r in rows if r.get("flight_pass"))
    ul = [r for r in rows if r.get("ulog_pass") is not None]
    parts.append("<p>Outcomes: " + ", ".join(f"{e(str(k))} {v}" for k, v in outcomes.items())
                 + f". Mission and hold passed: {fp}/{len(rows)}"
                 + (f"; ULog report passed: {sum(1 for r in ul if r['ulog_pass'])}/{len(ul)}"
                    if ul else "") + ".</p>")
    parts.append("<p>Dispersions: " + "; ".join(
        f"<code>{e(n)}</code> {e(' '.join(meta['forms'][n]))}" for n in disp) + "</p>")
    # scores against each dispersed value
    for s in scores:
        if not disp:
            break
        fig, axes = plt.subplots(1, len(disp), figsize=(4.2 * len(disp), 3.2), squeeze=False)
        for ax, (name, col) in zip(axes[0], disp.items()):
            for ok, colour, label in ((True, "tab:green", "pass"), (False, "tab:red", "fail")):
                pts = [(r[name], r[s]) for r in rows if bool(r.get("pass")) == ok
                       and _finite(r.get(name)) and _finite(r.get(s))]
                if pts:
                    ax.scatter(*zip(*pts), c=colour, label=label, s=22)
            ax.set_xlabel(col)
            ax.set_ylabel(s)
            ax.grid(alpha=0.3)
        axes[0][0].legend(fontsize=8)
        fig.suptitle(f"{s} against the dispersed values")
        parts.append(f"<h3>{e(s)}</h3>" + _png(fig))
    if scores:
        fig, axes = plt.subplots(1, len(scores), figsize=(3.6 * len(scores), 2.8), squeeze=False)
        for ax, s in zip(axes[0], scores):
            vals = [r[s] for r in rows if _finite(r.get(s))]
            ax.hist(vals, bins=min(20, max(5, len(vals) // 2)), color="tab:blue")
            ax.set_xlabel(s)
            ax.grid(alpha=0.3)
        fig.suptitle("Distributions of the scores")
        parts.append("<h3>Distributions</h3>" + _png(fig))
    parts.append("<h2>Worst flights</h2><p>Failures first, then the largest hold errors; each "
                 "with the command that flies it again alone (same world, same plant seed).</p><ul>")
    for r in worst(rows):
        figs = ", ".join(f"{k} {r[k]:.3g}" for k in ("hold_alt_err_max_m", "hold_pos_err_max_m",
                                                    "att_err_rms_deg") if _finite(r.get(k)))
        vals = ", ".join(f"{c} {r[n]:.4g}" for n, c in disp.items() if _finite(r.get(n)))
        parts.append(f"<li>flight {r['run']}: <b>{e(str(r.get('outcome')))}</b> ({vals}; {figs}) "
                     f"{e(r.get('message') or '')}<br><code>{e(refly_command(meta, r['run']))}</code></li>")
    parts.append("</ul><h2>All flights</h2><table><tr>")
    cols = ["run"] + list(disp) + [c for c in SCORES if c not in ("message", "run_dir")]
    heads = ["run"] + list(disp.values()) + cols[1 + len(disp):]
    parts.append("".join(f"<th>{e(h)}</th>" for h in heads) + "</tr>")
    for r in rows:
        cls = "pass" if r.get("pass") else "fail"
        cells = []
        for c in cols:
            v = r.get(c)
            cells.append(f"{v:.4g}" if isinstance(v, float) else "" if v is None else str(v))
        parts.append(f"<tr class='{cls}'>" + "".join(f"<td>{e(x)}</td>" for x in cells) + "</tr>")
    parts.append("</table>")
    path = os.path.join(out, "report.html")
    with open(path, "w") as f:
        f.write("\n".join(parts) + "\n")
    return path


def report_again(args):
    out = os.path.abspath(args.dir)
    try:
        with open(os.path.join(out, "campaign.json")) as f:
            meta = json.load(f)
        import pyarrow.parquet as pq
        table = pq.read_table(os.path.join(out, "runs.parquet")).to_pylist()
    except (OSError, ValueError) as exc:
        print(f"campaign: {out}: {exc}", file=sys.stderr)
        return 2
    back = {c: n for n, c in meta["columns"].items()}
    rows = [{back.get(k, k): v for k, v in r.items()} for r in table]
    print(f"campaign: {write_report(rows, meta, out)}")
    return 0
