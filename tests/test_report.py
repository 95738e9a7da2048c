"""`python -m sim paper` writes the report, its JSON and its figures."""
import json
import subprocess
import sys

import pytest

from sim.report import METRICS


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    res = subprocess.run([sys.executable, "-m", "sim", "paper", "--out", str(out),
                          "--duration", "2.5", "--seed", "4"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return out


def test_results_json_has_every_mode_and_metric(report):
    res = json.loads((report / "results.json").read_text())
    assert set(res["modes"]) == {"passive", "active", "semi-active", "mr-0v", "mr-vmax", "skyhook"}
    for m in res["modes"].values():
        assert set(METRICS) <= set(m) and all(v >= 0 for v in m.values())
    assert res["seed"] == 4 and res["scenario"]["road"]["seed"] == 4
    assert res["firmware_params"]["smc"]["c0"] == -5000.0
    assert set(res["variants"]) == {"mr_replaces_c2", "boucwen_plant", "boucwen_plant_fitted_ecu"}
    # the fitted variant really ran its ECU with other damper parameters
    fitted = res["variants"]["boucwen_plant_fitted_ecu"]["scenario"]["ecu_overrides"]
    assert fitted["damper.fy.a"] != res["firmware_params"]["damper"]["fy"]["a"]
    # the claim rows are computed from the same numbers as the table
    row = res["claims"][0]
    assert row["passive"] == res["modes"]["passive"]["rms_body_accel"]


def test_report_and_figures_written(report):
    md = (report / "report.md").read_text()
    res = json.loads((report / "results.json").read_text())
    assert "The paper's claim, tested" in md
    assert ("agrees" in md) or ("DISAGREES" in md)
    for name in res["figures"]:
        png = report / name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
        assert f"]({name})" in md
    assert {"fig12_body_accel.png", "fig15_body_accel_psd.png", "fig_fv_eq1.png"} <= set(res["figures"])


def test_bad_output_path_is_a_clean_error(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    res = subprocess.run([sys.executable, "-m", "sim", "paper", "--out", str(f)],
                         capture_output=True, text=True)
    assert res.returncode == 2 and "not a folder" in res.stderr and "Traceback" not in res.stderr


def test_unknown_command_is_a_clean_error():
    res = subprocess.run([sys.executable, "-m", "sim", "papers"], capture_output=True, text=True)
    assert res.returncode == 2 and "unknown command 'papers'" in res.stderr
