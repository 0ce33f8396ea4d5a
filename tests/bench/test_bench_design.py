"""Design panel: time from a parameter change to new curve data (real panel, real viser)."""

import time

import viser
from conftest import table

from app.live.runtime import Runtime
from app.storage import Store
from app.viser.design_panel import LABELS, DesignPanel


def wait_drawn(panel: DesignPanel, timeout: float = 60.0) -> float:
    t0 = time.perf_counter()
    panel.changed()
    gen = panel.generation
    while panel.curve_generation < gen:
        if time.perf_counter() - t0 > timeout:
            raise TimeoutError("design did not finish")
        time.sleep(0.0005)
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
        for label, kind, _ in cases:
            panel.type.value = LABELS[kind]
            times = []
            for k in range(3):
                panel.rows[0]["f"].value = round(
                    0.3842 + 0.001 * (k + 1), 4
                )  # a new number each time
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
        table(
            "design panel: parameter change -> new curve data",
            ["design", "best", "worst", "result"],
            rows,
        )
    finally:
        server.stop()
