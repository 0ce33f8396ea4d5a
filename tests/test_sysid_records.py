"""Records from a real crane (issue 15): `identify --csv`, POST /api/sysid/records and the
Identify tab read a lab's CSV files and return the modes and the next run's shaper."""

import json
import subprocess
import sys
import warnings

import pytest
from lab_records import BAD, GOOD, MODES, lab_record
from linear_crane import residual_v

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from app.api import create_app
from app.infra.storage import Store
from app.live.runtime import Runtime
from shapers import parse_spec


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "app.cli", "identify", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )


def check_modes(modes: list[dict]) -> None:
    assert len(modes) == 3
    for m, (f, z, shape) in zip(modes, MODES):
        assert abs(m["frequency_hz"] - f) / f < 0.005
        assert m["damping_ratio"] == pytest.approx(z, abs=0.004)
        assert m["shape"][1] == pytest.approx(shape[1] / shape[0], rel=0.15)


def test_csv_records_give_the_modes_and_a_next_shaper_that_suppresses_them(tmp_path):
    first = tmp_path / "run1.csv"
    first.write_text(lab_record(seed=1))
    p = cli("--csv", str(first), "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    check_modes(out["modes"])
    assert out["records"][0]["samples"] == 1250 and out["records"][0]["dropouts"] > 0
    nxt = parse_spec(out["next_shaper"])
    for f, z, _ in MODES:
        assert residual_v(nxt, f, z) <= 0.01
    # the lab runs it: that record shows nothing new, and the answer stands
    second = tmp_path / "run2.csv"
    second.write_text(lab_record(seed=2, shaper=nxt))
    p2 = cli("--csv", str(first), "--csv", str(second), "--json")
    out2 = json.loads(p2.stdout)
    assert [r["name"] for r in out2["records"]] == [str(first), str(second)]
    assert out2["iterations"][1]["new_hz"] == [] and len(out2["modes"]) == 3
    # the text output a person reads ends with the next run's shaper
    text = cli("--csv", str(first)).stdout
    assert text.splitlines()[-1].endswith(out["next_shaper"])


def test_columns_option_reads_other_angle_columns(tmp_path):
    f = tmp_path / "trolley.csv"
    f.write_text(lab_record(seed=3, columns=("theta_1", "theta_2")))
    out = json.loads(cli("--csv", str(f), "--columns", "theta_1,theta_2", "--json").stdout)
    check_modes(out["modes"])
    assert out["columns"] == ["theta_1", "theta_2"]


@pytest.mark.parametrize("case", sorted(BAD))
def test_each_malformed_csv_gets_its_error(tmp_path, case):
    text, why = BAD[case]
    f = tmp_path / "bad.csv"
    f.write_text(text)
    p = cli("--csv", str(f))
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.count("\n") == 1 and why in p.stderr and "bad.csv" in p.stderr


def test_cli_usage_errors_are_one_line(tmp_path):
    f = tmp_path / "r.csv"
    f.write_text(GOOD)
    for args, why in (
        (["--csv", str(tmp_path / "nope.csv")], "cannot read it"),
        (["--csv", str(f), "--noise-peak", "4"], "--noise-peak"),
        (["--columns", "phi_1"], "give --csv too"),
        (["--csv", str(f), "--columns", "t,phi_1"], "time column"),
        (["--confirm", "40"], "--confirm"),
        (["--blas-threads", "-1"], "--blas-threads"),
    ):
        p = cli(*args)
        assert p.returncode == 2 and p.stderr.count("\n") == 1 and why in p.stderr, (args, p)


@pytest.fixture
def client(tmp_path):
    with TestClient(create_app(Runtime(), store=Store(tmp_path))) as c:
        yield c


def field_of(resp) -> str:
    assert resp.status_code == 422, resp.text
    return resp.json()["detail"][0]["loc"][1]  # ["body", field, (item)]


def test_rest_records_match_the_cli(client, tmp_path):
    assert client.get("/api/sysid/records").status_code == 404  # none yet
    r = client.post("/api/sysid/records", json={"records": [GOOD], "names": ["lab run 1"]})
    assert r.status_code == 200, r.text
    out = r.json()
    check_modes(out["modes"])
    f = tmp_path / "r.csv"
    f.write_text(GOOD)
    ref = json.loads(cli("--csv", str(f), "--json").stdout)
    assert out["next_shaper"] == ref["next_shaper"]
    assert client.get("/api/sysid/records").json()["next_shaper"] == out["next_shaper"]
    assert client.get("/api/sysid/records").json()["records"][0]["name"] == "lab run 1"


def test_rest_records_errors_name_the_field(client):
    text, _ = BAD["uneven steps"]
    r = client.post("/api/sysid/records", json={"records": [GOOD, text]})
    assert field_of(r) == "records" and "record 2 line" in r.json()["detail"][0]["msg"]
    assert field_of(client.post("/api/sysid/records", json={"records": []})) == "records"
    bad_cols = {"records": [GOOD], "columns": ["t"]}
    assert field_of(client.post("/api/sysid/records", json=bad_cols)) == "columns"
    two_names = {"records": [GOOD], "names": ["a", "b"]}
    assert field_of(client.post("/api/sysid/records", json=two_names)) == "names"
    far = {"records": [GOOD], "confirm": [99]}
    assert field_of(client.post("/api/sysid/records", json=far)) == "confirm"


def test_blas_limit_holds_the_fits_to_one_thread():
    import numpy  # noqa: F401 - loads the BLAS whose threads are counted
    from threadpoolctl import threadpool_info

    from app.cli.threads import blas_limit

    blas = [i for i in threadpool_info() if i["user_api"] == "blas"]
    assert blas, "numpy's BLAS is not visible to threadpoolctl"
    with blas_limit(1):
        assert all(i["num_threads"] == 1 for i in threadpool_info() if i["user_api"] == "blas")
    with blas_limit(0):  # 0 leaves the library's own choice
        assert [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"] == [
            i["num_threads"] for i in blas
        ]
