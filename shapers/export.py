"""A digitized shaper as a controller runs it: C99, IEC 61131-3 Structured Text, JSON or
CSV. Every output names the design, the cycle, the method and the residual it leaves
at each design mode. The function shapes a commanded velocity one cycle at a time,
y[n] = sum_j w_j u[n - d_j], from a ring buffer of the last inputs (no allocation)."""

from __future__ import annotations

import csv
import io
import json

import numpy as np

from .digital import DigitalShaper

FORMATS = ("c", "st", "json", "csv")
PROVENANCE = {"split": "dualhoist shaper export (Murphy and Watanabe 1992 split)",
              "round": "dualhoist shaper export (rounded to the cycle)"}  # fmt: skip


def _sparse(d: DigitalShaper) -> tuple[list[int], list[float]]:
    k = np.flatnonzero(d.taps)
    return [int(x) for x in k], [float(d.taps[x]) for x in k]


def _summary(d: DigitalShaper) -> list[str]:
    modes = ", ".join(f"{f:.6g} Hz zeta {z:.4g}: residual {100 * v:.4g} %"
                      for (f, z), v in zip(d.modes, d.residuals()))  # fmt: skip
    return [f"design: {d.design}", f"cycle: {1e3 * d.cycle_s:g} ms, method: {d.method}",
            f"impulses: {int(np.count_nonzero(d.taps))}, over {len(d.taps)} samples"
            f" ({(len(d.taps) - 1) * d.cycle_s:.4g} s)", f"modes: {modes or 'none named'}",
            "made by dualhoist (shapers.export)"]  # fmt: skip


def to_dict(d: DigitalShaper) -> dict:
    delays, weights = _sparse(d)
    return {"design": d.design, "cycle_s": d.cycle_s, "method": d.method,
            "modes": [{"frequency_hz": f, "damping_ratio": z, "residual": v}
                      for (f, z), v in zip(d.modes, d.residuals())],
            "delays": delays, "weights": weights, "gain": float(d.taps.sum()),
            "provenance": PROVENANCE[d.method]}  # fmt: skip


def to_json(d: DigitalShaper) -> str:
    return json.dumps(to_dict(d), indent=2) + "\n"


def to_csv(d: DigitalShaper) -> str:
    out = io.StringIO()
    for line in _summary(d):
        out.write(f"# {line}\n")
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["sample", "time_s", "weight"])
    for k, a in zip(*_sparse(d)):
        w.writerow([k, repr(k * d.cycle_s), repr(a)])
    return out.getvalue()


def _name(prefix: str) -> str:
    """An identifier C and IEC 61131-3 both take: letters, digits, _, not a digit first."""
    name = "".join(c if c.isascii() and c.isalnum() else "_" for c in prefix)[:60] or "dh"
    return f"dh_{name}" if name[0].isdigit() else name


def to_c(d: DigitalShaper, prefix: str = "dh_shaper") -> tuple[str, str]:
    """(header, source): C99, the tables `static const`, the state a caller's struct."""
    p = _name(prefix)
    delays, weights = _sparse(d)
    length = delays[-1] + 1
    head = "\n".join(f" * {line}" for line in _summary(d))
    header = f"""/*
{head}
 */
#ifndef {p.upper()}_H
#define {p.upper()}_H

#define {p.upper()}_LENGTH {length}  /* samples of input history kept */

typedef struct {{
    double history[{p.upper()}_LENGTH];  /* the last inputs, a ring */
    unsigned int newest;               /* index of the newest input in history */
}} {p}_t;

/* Forget the history: as if every earlier input were 0. */
void {p}_reset({p}_t *s);

/* One cycle: take the commanded velocity u, give the shaped one. */
double {p}_step({p}_t *s, double u);

#endif
"""
    rows_d = ", ".join(str(x) for x in delays)
    rows_w = ",\n    ".join(f"{w!r}" for w in weights)
    source = f"""/*
{head}
 */
#include "{p}.h"

#define N_IMPULSES {len(delays)}
#define LEN {p.upper()}_LENGTH

static const unsigned int delay[N_IMPULSES] = {{{rows_d}}};  /* cycles */
static const double weight[N_IMPULSES] = {{
    {rows_w}
}};

void {p}_reset({p}_t *s)
{{
    unsigned int i;
    for (i = 0; i < {p.upper()}_LENGTH; ++i) {{
        s->history[i] = 0.0;
    }}
    s->newest = 0;
}}

double {p}_step({p}_t *s, double u)
{{
    unsigned int j;
    double y = 0.0;
    s->newest = (s->newest + 1) % {p.upper()}_LENGTH;
    s->history[s->newest] = u;
    for (j = 0; j < N_IMPULSES; ++j) {{
        y += weight[j] * s->history[(s->newest + LEN - delay[j]) % LEN];
    }}
    return y;
}}
"""
    return header, source


def to_st(d: DigitalShaper, name: str = "FB_DualhoistShaper") -> str:
    """An IEC 61131-3 FUNCTION_BLOCK: the tables as constants, REAL arithmetic, a ring
    buffer of the commanded velocity, and a reset input."""
    n = _name(name)
    delays, weights = _sparse(d)
    length = delays[-1] + 1
    head = "\n".join(f"    {line}" for line in _summary(d))
    ds = ", ".join(str(x) for x in delays)
    ws = ", ".join(f"{w:.9g}" for w in weights)
    return f"""(*
{head}
*)
FUNCTION_BLOCK {n}
VAR_INPUT
    Reset : BOOL;  (* TRUE: forget the history, as if every earlier input were 0 *)
    U : REAL;      (* commanded velocity this cycle *)
END_VAR
VAR_OUTPUT
    Y : REAL;      (* shaped velocity *)
END_VAR
VAR CONSTANT
    LENGTH : INT := {length};
    N_IMPULSES : INT := {len(delays)};
END_VAR
VAR
    Delay : ARRAY[0..{len(delays) - 1}] OF INT := [{ds}];
    Weight : ARRAY[0..{len(delays) - 1}] OF REAL := [{ws}];
    History : ARRAY[0..{length - 1}] OF REAL;
    Newest : INT := 0;
    J : INT;
    I : INT;
END_VAR

IF Reset THEN
    FOR I := 0 TO LENGTH - 1 DO
        History[I] := 0.0;
    END_FOR;
    Newest := 0;
END_IF;
Newest := (Newest + 1) MOD LENGTH;
History[Newest] := U;
Y := 0.0;
FOR J := 0 TO N_IMPULSES - 1 DO
    Y := Y + Weight[J] * History[(Newest + LENGTH - Delay[J]) MOD LENGTH];
END_FOR;
END_FUNCTION_BLOCK
"""


def export_files(d: DigitalShaper, fmt: str, name: str) -> dict[str, str]:
    """The files of one export, by file name: `name`.h and `name`.c for C, `name`.st,
    `name`.json or `name`.csv (name: the function block or C prefix, made an identifier)."""
    ident = _name(name)
    if fmt == "c":
        header, source = to_c(d, ident)
        return {f"{ident}.h": header, f"{ident}.c": source}
    if fmt == "st":
        return {f"{ident}.st": to_st(d, ident)}
    if fmt == "json":
        return {f"{ident}.json": to_json(d)}
    if fmt == "csv":
        return {f"{ident}.csv": to_csv(d)}
    raise ValueError(f"format: one of {', '.join(FORMATS)}, got {fmt!r}")


def export_spec(spec: str, cycle_s: float, fmt: str, name: str, method: str = "split") -> dict:
    """A spec digitized and exported: {files: {name: text}, residual, gain} (for a design
    child: plain values in and out)."""
    from .digital import digitize

    d = digitize(spec, cycle_s, method)
    summary = to_dict(d)
    return {"files": export_files(d, fmt, name), "modes": summary["modes"],
            "gain": summary["gain"]}  # fmt: skip
