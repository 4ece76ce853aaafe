"""``wear-reducer lyapunov --series``: model-free exponent from files, clear errors."""

import json

import numpy as np
import pytest

from sim_core.cli import main


def henon(n):
    x, y, out = 0.1, 0.0, np.empty(n)
    for i in range(n + 500):
        x, y = 1 - 1.4 * x * x + y, 0.3 * x
        if i >= 500:
            out[i - 500] = x
    return out


def test_series_from_npy_and_csv(tmp_path, capsys):
    x = henon(10000)
    np.save(tmp_path / "h.npy", x)
    np.savetxt(tmp_path / "h.csv", np.c_[np.arange(x.size) * 0.5, x], delimiter=",", header="t,x", comments="")
    common = ["--dimension", "2", "--delay", "1", "--theiler", "10", "--horizon", "20", "--fit", "0", "4", "--json"]
    assert main(["lyapunov", "--series", str(tmp_path / "h.npy"), "--dt", "1"] + common) == 0
    a = json.loads(capsys.readouterr().out)
    png = tmp_path / "div.png"
    assert main(["lyapunov", "--series", str(tmp_path / "h.csv"), "--column", "1", "--dt", "0.5",
                 "--plot", str(png)] + common) == 0
    b = json.loads(capsys.readouterr().out)
    assert a["lyapunov_per_time"] == pytest.approx(0.419, rel=0.1)
    # Same samples, dt = 0.5 s: twice the rate per second, same per sample.
    assert b["lyapunov_per_time"] == pytest.approx(2 * a["lyapunov_per_time"], rel=1e-9)
    assert b["lyapunov_per_sample"] == pytest.approx(a["lyapunov_per_sample"], rel=1e-9)
    assert png.stat().st_size > 5000


@pytest.mark.parametrize(
    "content,extra,match",
    [
        (np.ones(2000), [], "constant"),
        (np.r_[np.sin(np.arange(2000.0)), np.nan], [], "NaN"),
        (np.sin(np.arange(20.0)), ["--dimension", "8", "--delay", "3"], "too short"),
        (np.c_[np.sin(np.arange(2000.0)), np.cos(np.arange(2000.0))], ["--column", "5"], "--column"),
    ],
)
def test_bad_series_give_a_reason(tmp_path, capsys, content, extra, match):
    f = tmp_path / "s.npy"
    np.save(f, content)
    assert main(["lyapunov", "--series", str(f), "--dt", "0.01"] + extra) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err


def test_missing_and_non_numeric_files(tmp_path, capsys):
    assert main(["lyapunov", "--series", str(tmp_path / "nope.csv"), "--dt", "1"]) == 2
    assert "no such file" in capsys.readouterr().err
    f = tmp_path / "bad.csv"
    f.write_text("a,b\n1,x\n2,y\n")
    assert main(["lyapunov", "--series", str(f), "--dt", "1"]) == 2
    assert "not numeric" in capsys.readouterr().err


def test_series_verdict_in_json_and_text(tmp_path, capsys):
    np.save(tmp_path / "h.npy", henon(10000))
    assert main(["lyapunov", "--series", str(tmp_path / "h.npy"), "--dt", "1", "--dimension", "2", "--delay", "1",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["verdict"] == "chaotic", d["reason"]
    assert "0-1 test" in d["reason"] and d["zero_one_k"] > 0.5 and d["broadband_share"] > 0.5
    e = d["estimators"]
    assert e["agree"] and e["exponential"]
    assert e["rosenstein_per_time"] == pytest.approx(0.419, rel=0.1) and e["kantz_per_time"] == pytest.approx(0.419, rel=0.1)
    assert e["ci_per_time"][0] <= e["lyapunov_per_time"] <= e["ci_per_time"][1]
    # a torus through a saturation: not chaotic, whatever the exponent
    t = np.arange(10000) * 0.05
    x = np.tanh(1.5 * (np.sin(2 * np.pi * t) + 0.7 * np.sin(2 * np.pi * (1 + 5 ** 0.5) / 2 * t + 1.0)))
    np.save(tmp_path / "torus.npy", x)
    assert main(["lyapunov", "--series", str(tmp_path / "torus.npy"), "--dt", "0.05"]) == 0
    out = capsys.readouterr().out
    assert "not chaotic" in out and "Rosenstein / Kantz" in out and "0-1 test K" in out


def test_a_series_too_short_for_the_verdict_still_gets_rosenstein(tmp_path, capsys):
    np.save(tmp_path / "h.npy", henon(300))
    assert main(["lyapunov", "--series", str(tmp_path / "h.npy"), "--dt", "1", "--dimension", "2", "--delay", "1",
                 "--theiler", "5", "--horizon", "10", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["verdict"] == "unknown" and "allowed >= 400 samples" in d["reason"]
    assert np.isfinite(d["lyapunov_per_time"])


@pytest.mark.parametrize("dt,match", [("0", "--dt = 0.0 is invalid: allowed"), ("nan", "--dt = nan is invalid: allowed"),
                                      ("-1", "--dt = -1.0 is invalid: allowed")])
def test_bad_dt_names_the_parameter(tmp_path, capsys, dt, match):
    np.save(tmp_path / "h.npy", henon(2000))
    assert main(["lyapunov", "--series", str(tmp_path / "h.npy"), "--dt", dt]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err
