"""The wear-reducer command line: JSON output, plots, clear errors without tracebacks."""

import json
import subprocess
import sys

import pytest

from sim_core.cli import main


def run_json(capsys, *argv):
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_mesh_json_planetary(capsys):
    out = run_json(capsys, "mesh", "--json", "--points", "200")
    sp = out["sun_planet"]
    assert sp["geometry"]["contact_ratio"] == pytest.approx(1.6747, abs=1e-4)
    assert 4e8 < sp["stiffness"]["mean_n_per_m"] < 5e8
    assert len(sp["stiffness"]["harmonics"]["amplitude_n_per_m"]) == 5
    assert out["phases"]["gamma_rs"] == 0.5


def test_mesh_worn_is_softer(capsys):
    out = run_json(capsys, "mesh", "--json", "--points", "200", "--cycles", "2e12")
    for m in ("sun_planet", "planet_ring"):
        st = out[m]["stiffness"]
        assert st["mean_n_per_m"] < st["healthy_mean_n_per_m"]
    assert out["wear"]["sun_planet"]["gap_mean_m"] == pytest.approx(5e-6, rel=0.02)


def test_mesh_reports_the_transmission_error(capsys):
    healthy = run_json(capsys, "mesh", "--json", "--points", "200", "--harmonics", "3")
    worn = run_json(capsys, "mesh", "--json", "--points", "200", "--harmonics", "3", "--cycles", "2e12")
    for out in (healthy, worn):
        te = out["transmission_error"]
        assert te["load_n"] == pytest.approx(1970.7, rel=1e-4)
        for m in ("sun_planet", "planet_ring"):
            for flank in ("drive", "coast"):
                d = te[m][flank]
                assert len(d["unloaded"]["amplitude_m"]) == len(d["loaded"]["phase_rad"]) == 3
                assert d["loaded"]["mean_m"] > 0
    # Healthy: no unloaded error; worn: about 6 um peak to peak on the sun mesh's drive flank.
    assert healthy["transmission_error"]["sun_planet"]["drive"]["unloaded"]["peak_to_peak_m"] == 0.0
    assert 5e-6 < worn["transmission_error"]["sun_planet"]["drive"]["unloaded"]["peak_to_peak_m"] < 7e-6
    assert "healthy_loaded" in worn["transmission_error"]["planet_ring"]["coast"]
    # The rest of the output is unchanged by the new key.
    assert set(worn) == {"mesh_cycles", "phases", "wear", "transmission_error", "sun_planet", "planet_ring"}
    assert set(worn["sun_planet"]) == {"geometry", "stiffness"}


def test_mesh_units_are_converted(capsys):
    a = run_json(capsys, "mesh", "--json", "--pair", "20", "40", "--module-mm", "3", "--face-width-mm", "20")
    g = a["pair"]["geometry"]
    assert g["center_distance_m"] == pytest.approx(0.090)
    assert g["gears"]["driver"]["pitch_radius_m"] == pytest.approx(0.030)
    b = run_json(capsys, "mesh", "--json", "--pair", "20", "40", "--module-mm", "3", "--face-width-mm", "40")
    # Stiffness scales with face width.
    assert b["pair"]["stiffness"]["mean_n_per_m"] == pytest.approx(2 * a["pair"]["stiffness"]["mean_n_per_m"], rel=1e-9)


def test_wear_json_and_plot(capsys, tmp_path):
    png = tmp_path / "wear.png"
    out = run_json(capsys, "wear", "--json", "--cycles", "2e11", "2e12", "--plot", str(png), "--profiles")
    assert png.stat().st_size > 10_000
    s1, s2 = out["states"]
    assert s2["summary"]["sun_planet"]["gap_mean_m"] > s1["summary"]["sun_planet"]["gap_mean_m"] > 0
    assert s2["contacts_per_tooth"]["sun"] == pytest.approx(2e12 * 3 / 48)
    assert len(s2["profiles"]["ring"]["depth_m"]) == 201


def test_mesh_plot_and_table(capsys, tmp_path):
    png = tmp_path / "tvms.png"
    assert main(["mesh", "--points", "100", "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    assert "contact ratio" in text and "[N/m]" in text
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    "argv,name",
    [
        (["mesh", "--zr", "95"], "ring.teeth"),
        (["mesh", "--poisson", "0.6"], "poisson_ratio"),
        (["mesh", "--module-mm", "-1"], "module_m"),
        (["mesh", "--planets", "5"], "n_planets"),
        (["mesh", "--pressure-angle-deg", "50"], "pressure_angle_deg"),
        (["mesh", "--sun-bore-mm", "200"], "bore_radius_m"),
        (["wear", "--cycles", "-5"], "cycles"),
        (["mesh", "--points", "3"], "--points"),
        (["mesh", "--cycles", "-1"], "--cycles"),
    ],
)
def test_bad_input_names_the_parameter(capsys, argv, name):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert name in err and "allowed" in err and "Traceback" not in err


def test_console_script_entry_point():
    r = subprocess.run([sys.executable, "-m", "sim_core.cli", "mesh", "--zs", "12"], capture_output=True, text=True)
    assert r.returncode == 2 and "teeth" in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run([sys.executable, "-m", "sim_core.cli", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "mesh" in r.stdout and "wear" in r.stdout


def test_figures_command_writes_everything(tmp_path, capsys):
    assert main(["figures", "--out", str(tmp_path)]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    for n in ("fig04_wear_depth.png", "fig05_sliding_distance.png", "fig06_load_sharing.png",
              "fig08_tvms.png", "fig09_backlash.png", "mesh_summary.json"):
        assert n in names
    s = json.loads((tmp_path / "mesh_summary.json").read_text())
    last = s["states"][-1]
    assert last["mesh_cycles"] == 2e12
    assert last["backlash_bbar"]["sun_planet"] == pytest.approx(2.0, abs=0.02)
    assert last["stiffness_change"]["sun_planet"] < 0


def test_paper_figures_small_grid(tmp_path, capsys):
    """The reproduction command end to end on a coarse grid (the full one is in docs/reproduction.md)."""
    assert main(["figures", "--group", "paper", "--out", str(tmp_path), "--points", "12",
                 "--transient-periods", "100", "--record-periods", "40", "--mle-periods", "50"]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    for n in ("fig10_periodic_orbits.png", "fig11_response_0251.png", "fig12_bifurcation.png", "fig13_mle.png",
              "fig14_response_0251.png", "fig15_response_0534.png", "fig16_response_0628.png",
              "fig17_wear_bifurcation.png", "fig18_wear_mle.png", "fig19_stiffness_cases.png",
              "fig20_wear_0251.png", "fig21_backlash_cases.png", "reproduction_summary.json"):
        assert n in names, n
    s = json.loads((tmp_path / "reproduction_summary.json").read_text())
    assert set(s["backlash_cases"]) == {"1.0", "1.1", "1.2", "2.0"}
    assert set(s["wear_cases"]) == {f"{k}_{c:.0e}" for k in ("both", "stiffness") for c in (0.0, 2e10, 2e11, 2e12)}
    assert len(s["orbits_0251"]) >= 1 and all(o["converged"] for o in s["orbits_0251"])
