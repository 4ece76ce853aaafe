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
