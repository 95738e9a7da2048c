"""Damper-model fit: recovery of known eq. (1) parameters from noisy firmware
data through the CLI, the written header (round trip, names, compiles with
the firmware flags), and clean CLI errors."""
import csv
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bindings.firmware import Damper
from sim.fit import damper, fit, prepare, split_runs
from sim.fit_cli import c_float, macro, main, make_demo_data, read_csv, read_header
from sim.fv_loops import PAPER_VOLTAGES, Stroke, firmware_loop

ROOT = Path(__file__).resolve().parents[1]
# Truth differs from the firmware defaults; d and I0 are at their defaults
# because the fit holds them (only b*exp(c*d) is identifiable). xd0 < 0 is the
# physical loop direction (force lags velocity).
TRUTH = {"cb": 400.0, "xd0": -0.05, "f0": {"a": 5.0, "b": 0.3, "c": 1.0},
         "fy": {"a": 900.0, "b": 1.0, "c": 1.3}, "k": {"a": 30.0, "b": 1.5, "c": 0.3}}
FORCE_NOISE = 5.0      # N (about 0.7 % of the 7 V peak)
STROKE_NOISE = 5e-6    # m, an LVDT's noise; velocity is differentiated from it


def sigmoid(p, v):
    """f0, fy or k at voltage v via the firmware (fields of a Damper's params)."""
    return p["a"] / (1.0 + p["b"] * np.exp(-p["c"] * (v - p["d"])))


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fit")
    rng = np.random.default_rng(1)
    truth = Damper(model=1, **TRUTH)
    path = tmp / "rig.csv"
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", "displacement_m", "voltage_V", "force_N"])
        for v in PAPER_VOLTAGES:
            loop = firmware_loop(v, stroke=Stroke(fs=500.0), damper=truth)
            x = loop.x + rng.normal(0.0, STROKE_NOISE, loop.x.size)
            f = loop.force + rng.normal(0.0, FORCE_NOISE, loop.x.size)
            w.writerows(zip(loop.t, x, [v] * x.size, f))
    out = tmp / "out"
    assert main(["fit", str(path), "--model", "eq1", "--out", str(out)]) == 0
    return {"truth": truth.params, "json": json.loads((out / "fit.json").read_text()),
            "header": out / "damper_params.h", "tmp": tmp}


def test_fit_recovers_known_eq1_parameters(fitted):
    got = fitted["json"]["models"]["eq1"]["params"]
    truth = fitted["truth"]
    assert got["cb"] == pytest.approx(truth["cb"], rel=0.03)
    assert got["xd0"] == pytest.approx(truth["xd0"], rel=0.03)
    for name, tol in (("fy", 0.02), ("k", 0.05)):
        est = {c: got[f"{name}.{c}"] for c in "abcd"}
        for v in PAPER_VOLTAGES:
            assert sigmoid(est, v) == pytest.approx(sigmoid(truth[name], v), rel=tol), (name, v)
    est = {c: got[f"f0.{c}"] for c in "abcd"}
    for v in PAPER_VOLTAGES:   # a few newtons under 5 N of noise: absolute tolerance
        assert sigmoid(est, v) == pytest.approx(sigmoid(truth["f0"], v), abs=1.5)
    # The residual is the noise plus the samples at the xdd zero crossings
    # (peak velocity), where the sign, and with it the hysteresis jump of up to
    # 0.3 kN, is ambiguous in the data and in the filtered estimate alike.
    for e in fitted["json"]["models"]["eq1"]["errors"]:
        assert FORCE_NOISE * 0.9 < e["rms_N"] < FORCE_NOISE * 2.5, e


def test_header_parses_back_to_the_fitted_values(fitted):
    got = fitted["json"]["models"]["eq1"]["params"]
    values = read_header(fitted["header"])
    assert values.keys() == {macro(n) for n in got}
    for n, v in got.items():
        assert np.float32(values[macro(n)]) == np.float32(v), n


def test_header_names_are_the_firmware_defaults(fitted):
    firmware = set(re.findall(r"#ifndef (MRS_DAMPER_DEFAULT_\w+)",
                              (ROOT / "controller_c/include/mrs_damper.h").read_text()))
    assert set(read_header(fitted["header"])) == firmware


def test_eq1_header_runs_as_eq1_in_the_default_eq2_firmware(fitted):
    # The firmware's default model is eq2; the eq1 fit writes g_p = 0 (g = 1).
    got = fitted["json"]["models"]["eq1"]["params"]
    xd = np.linspace(-0.2, 0.2, 41)
    for v in PAPER_VOLTAGES:
        assert np.array_equal(damper("eq2", got).force(xd, 1.0, v),
                              damper("eq1", got).force(xd, 1.0, v))


def test_header_compiles_with_the_firmware_flags(fitted):
    build = fitted["tmp"] / "build"
    r = subprocess.run(["make", "-s", f"BUILD={build}", f"FW_CONFIG={fitted['header']}",
                        f"{build}/host/mrs_damper.o"], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (build / "host/mrs_damper.o").exists()


@pytest.mark.parametrize("x, text", [(500.0, "500.0f"), (1e-5, "1e-05f"), (-0.05, "(-0.05f)"),
                                     (0.16, "0.16f")])
def test_c_float_literals(x, text):
    assert c_float(x) == text


def test_demo_data_holds_the_paper_runs(tmp_path):
    path = tmp_path / "demo.csv"
    make_demo_data(path, voltages=(1.0, 7.0), stroke=Stroke(cycles=2))
    cols = read_csv(path)
    run = split_runs(cols["time"], cols["voltage"])
    assert np.unique(run).size == 2
    assert cols["voltage"][run == 1].min() == 7.0
    assert np.ptp(cols["displacement"]) == pytest.approx(0.03, rel=1e-3)
    assert "velocity" not in cols


BAD = {
    "missing": None,
    "columns": "time,displacement,force\n0,0,0\n",
    "number": "time,displacement,voltage,force\n0,0,1,0\n0.001,abc,1,0\n",
    "nan": "time,displacement,voltage,force\n0,0,1,0\n0.001,nan,1,0\n",
    "millimetres": "time,displacement,voltage,force\n"
                   + "".join(f"{i / 1000},{15 * np.sin(i / 10)},1,0\n" for i in range(50)),
    "short": "time,displacement,voltage,force\n0,0,1,0\n",
}
MESSAGES = {"missing": "cannot read", "columns": "missing column(s) voltage",
            "number": "line 3: displacement 'abc' is not a number", "nan": "line 3",
            "millimetres": "metres", "short": "data rows"}


@pytest.mark.parametrize("case", BAD)
def test_cli_errors_are_clean(case, tmp_path, capsys):
    path = tmp_path / f"{case}.csv"
    if BAD[case] is not None:
        path.write_text(BAD[case])
    assert main(["fit", str(path), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert MESSAGES[case] in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_cli_needs_data_or_demo(capsys):
    assert main(["fit"]) == 2
    err = capsys.readouterr().err
    assert "--make-demo-data" in err and "Traceback" not in err


def test_cli_error_is_clean_from_the_shell(tmp_path):
    r = subprocess.run([sys.executable, "-m", "sim", "fit", str(tmp_path / "nope.csv")],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 1 and "cannot read" in r.stderr and "Traceback" not in r.stderr


def test_eq2_fit_finds_a_voltage_gain_that_eq1_cannot_represent():
    # Firmware eq. (2) data with a strong g(V) (1.27 at 1 V to 3.69 at 7 V,
    # scaling cb too), velocity and acceleration given: eq. (2) fits to the
    # noise and finds g(V); eq. (1), with one cb, cannot.
    rng = np.random.default_rng(2)
    truth = Damper(model=2, cb=800.0, xd0=-0.03, g_k2=20.0, g_a2=0.5, g_p=0.5)
    loops = [firmware_loop(v, stroke=Stroke(fs=200.0, cycles=2), damper=truth)
             for v in PAPER_VOLTAGES]
    cat = {k: np.concatenate([getattr(l, k) for l in loops]) for k in ("t", "x", "xd", "xdd")}
    volts = np.concatenate([np.full(l.t.size, l.voltage) for l in loops])
    noise = 3.0
    force = np.concatenate([l.force for l in loops]) + rng.normal(0.0, noise, volts.size)
    data = prepare(cat["t"], cat["x"], volts, force, cat["xd"], cat["xdd"])
    eq1 = fit(data, "eq1")
    eq2 = fit(data, "eq2", eq1=eq1)
    for e1, e2, v in zip(eq1.errors, eq2.errors, PAPER_VOLTAGES):
        assert e2["rms_N"] < 1.3 * noise, e2
        assert e2["gain"] == pytest.approx(truth.gain(v), rel=0.03)
    assert eq1.errors[-1]["rms_N"] > 5 * noise
