"""Design panel: time from a parameter change to new curve data (real panel, real viser)."""

import time

import viser
from conftest import readme_row, table

from app.infra.storage import Store
from app.live.runtime import Runtime
from app.viser.design_panel import LABELS, DesignPanel


def wait_drawn(panel: DesignPanel, timeout: float = 60.0) -> float:
    t0 = time.perf_counter()
    panel.changed()
    panel.wait_drawn(timeout)  # the panel's own condition: no polling
    return time.perf_counter() - t0


def test_bench_design_panel(tmp_path):
    server = viser.ViserServer(port=0, verbose=False)
    try:
        panel = DesignPanel(server, Runtime(), Store(tmp_path))
        wait_drawn(panel)
        rows = []
        cases = [
            ("ZV (3 bridge modes)", "zv", None),
            ("SI (3 ranges, +/-10 %)", "si", None),
            ("SMA (Table 2.1: amplify 0.454, suppress 0.384, 0.796)", "sma", None),
        ]
        for i, (label, kind, _) in enumerate(cases):
            panel.type.value = LABELS[kind]
            wait_drawn(panel)  # the type's first design (the design child's first start)
            times = []
            for k in range(3):
                # a number no design of this type has had: the server keeps its last
                # designs, and a value typed again would be a cache hit, not a design
                panel.rows[0]["f"].value = round(0.3700 + 0.01 * i + 0.001 * k, 4)
                times.append(wait_drawn(panel))
            assert panel.error == "", panel.error
            rows.append(
                [
                    label,
                    f"{1e3 * min(times):.0f} ms",
                    f"{1e3 * max(times):.0f} ms",
                    f"{panel.result['n_impulses']} impulses, {panel.result['duration_s']:.3f} s",
                ]
            )
        readme_row(
            "design panel, change -> new curve: ZV / SI (3 ranges) / SMA",
            " / ".join(f"{r[1]}-{r[2]}".replace(" ms-", "-") for r in rows),
        )
        table(
            "design panel: parameter change -> new curve data",
            ["design", "best", "worst", "result"],
            rows,
        )
    finally:
        panel.close()
        server.stop()
