"""bench/behaviour_harness.py (the issue-21 behaviour harness): the same cases give the same
hashes twice, a changed input changes the hash, the MOVED import map resolves old paths, an
unresolvable case is reported missing, and --save / --check find a difference.  Only cases
without numba kernels run here (fast on a cold cache)."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def bh():
    spec = importlib.util.spec_from_file_location("behaviour_harness", ROOT / "bench" / "behaviour_harness.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["behaviour_harness"] = mod  # dataclasses of the module look themselves up there
    spec.loader.exec_module(mod)
    yield mod
    sys.modules.pop("behaviour_harness", None)


# pure-numpy cases of several modules (no numba compile), each well under a second
FEW = [
    "sim_core.params:Gear[sun]",
    "sim_core.params:PlanetarySet[surface]",
    "sim_core.geometry:mesh_geometry[sun_planet]",
    "sim_core.stiffness:mesh_stiffness[planet_ring-healthy]",
    "sim_core.stiffness:tooth_compliance[planet]",
    "sim_core.fourier:fourier_coefficients[n5]",
    "sim_core.wear:advance_wear[2e11]",
    "sim_core.backlash:worn_backlash[2e11-mean]",
    "sim_core.excitation:planetary_excitation[healthy]",
    "sim_core.coupling:dynamics_with_means[paper-2e12]",
    "sim_core.scaling:scales[default]",
    "sim_core.condition:kurtosis[gauss]",
    "sim_core.analysis.spectrum:spectrum[sine]",
]


def test_the_cases_exist_and_name_their_objects_by_path(bh):
    assert len(bh.CASES) >= 500
    for cid in FEW:
        assert cid in bh.CASES
    for c in bh.CASES.values():
        assert c.id.startswith(c.target) and ":" in c.target and c.target.startswith(("sim_core.", "wear_reducer."))


def test_a_case_gives_the_same_hash_twice(bh):
    first = {cid: bh.run_case(bh.CASES[cid]) for cid in FEW}
    bh.reset_fixtures()  # the second run builds its inputs again
    second = {cid: bh.run_case(bh.CASES[cid]) for cid in FEW}
    for cid in FEW:
        assert first[cid]["status"] == "ok", (cid, first[cid]["summary"])
        assert first[cid]["sha256"] == second[cid]["sha256"], cid


def test_a_changed_input_changes_the_hash(bh):
    from sim_core.mesh.params import Gear, PlanetarySet
    from sim_core.mesh.stiffness import mesh_stiffness

    p = PlanetarySet()
    assert bh.digest(mesh_stiffness(p.sun_planet, 100)) != bh.digest(mesh_stiffness(p.sun_planet, 101))
    assert bh.digest(Gear(24)) != bh.digest(Gear(24, face_width_m=0.0250001))
    x = np.linspace(0, 1, 7)
    y = x.copy()
    y[3] = np.nextafter(y[3], 2.0)  # one ulp
    assert bh.digest(x) != bh.digest(y)
    assert bh.digest(x) != bh.digest(x.astype(np.float32)) and bh.digest(x) != bh.digest(x.reshape(1, 7))
    assert bh.digest(0.0) != bh.digest(-0.0) and bh.digest(1.0) != bh.digest(np.float64(1.0))
    assert bh.digest(1) != bh.digest(1.0) and bh.digest((1, 2)) != bh.digest([1, 2])
    assert bh.digest(float("nan")) == bh.digest(float("nan"))
    # a dict is hashed by its items, not their order; wall times are not hashed
    assert bh.digest({"a": 1, "b": 2}) == bh.digest({"b": 2, "a": 1})
    assert bh.digest({"a": 1, "wall_s": 3.0}) == bh.digest({"a": 1, "wall_s": 4.0})
    assert bh.digest(ValueError("x")) != bh.digest(ValueError("y"))

    @dataclasses.dataclass
    class D:
        a: float
        b: np.ndarray

    assert bh.digest(D(1.0, x)) != bh.digest(D(1.0, y))


def test_moved_maps_old_paths_to_new_ones(bh):
    import sim_core.analysis.lyapunov
    import sim_core.mesh.stiffness

    fake = {"sim_core.old_mesh": "sim_core.mesh.stiffness", "sim_core.old_analysis": "sim_core.analysis",
            "sim_core.old_analysis.lyap": "sim_core.analysis.lyapunov"}
    assert bh.map_module("sim_core.old_mesh", fake) == "sim_core.mesh.stiffness"
    assert bh.map_module("sim_core.old_analysis.kantz", fake) == "sim_core.analysis.kantz"
    assert bh.map_module("sim_core.old_analysis.lyap", fake) == "sim_core.analysis.lyapunov"  # the longest key wins
    assert bh.map_module("sim_core.old_meshes", fake) == "sim_core.old_meshes"  # whole names only
    assert bh.resolve("sim_core.old_mesh:tooth_compliance", fake) is sim_core.mesh.stiffness.tooth_compliance
    assert bh.resolve("sim_core.old_analysis.lyap:rosenstein", fake) is sim_core.analysis.lyapunov.rosenstein
    assert bh.resolve("sim_core.old_mesh:FlankWear.plus", fake) is sim_core.mesh.stiffness.FlankWear.plus
    with pytest.raises(bh.Missing):
        bh.resolve("sim_core.old_mesh:no_such_function", fake)
    with pytest.raises(bh.Missing):
        bh.resolve("sim_core.old_mesh:tooth_compliance")  # without the map: not there


def test_a_case_resolves_through_moved_and_an_unresolvable_one_is_missing(bh, monkeypatch):
    c = bh.CASES["sim_core.fourier:fourier_coefficients[n5]"]
    want = bh.run_case(c)["sha256"]
    moved = bh.Case(c.id, c.target.replace("sim_core.fourier", "sim_core.old_fourier"), c.run)
    assert bh.run_case(moved)["status"] == "missing"
    monkeypatch.setitem(bh.MOVED, "sim_core.old_fourier", "sim_core.mesh.fourier")
    r = bh.run_case(moved)
    assert r["status"] == "ok" and r["sha256"] == want
    # an input the case needs that no longer resolves makes it missing too, never an error
    monkeypatch.setitem(bh.MOVED, "sim_core.params", "sim_core.nowhere.params")
    bh.reset_fixtures()
    r = bh.run_case(bh.CASES["sim_core.geometry:mesh_geometry[sun_planet]"])
    assert r["status"] == "missing" and "sim_core.params" in r["summary"]
    bh.reset_fixtures()


def test_save_then_check_finds_a_difference(bh, tmp_path, capsys):
    f = tmp_path / "h.json"
    assert bh.main(["--save", str(f), "--only", "sim_core.params:Gear"]) == 0
    doc = json.loads(f.read_text())
    assert len(doc["cases"]) >= 5 and all(len(v["sha256"]) == 64 for v in doc["cases"].values())
    assert doc["cases_by_module"] == {"sim_core.params": len(doc["cases"])}
    assert bh.main(["--check", str(f), "--only", "sim_core.params:Gear"]) == 0
    assert "bit-identical; 0 differ" in capsys.readouterr().out
    cid = "sim_core.params:Gear[sun]"
    doc["cases"][cid]["sha256"] = "0" * 64
    doc["cases"]["sim_core.params:Gear[gone]"] = {"sha256": "1" * 64, "summary": "", "status": "ok"}
    f.write_text(json.dumps(doc))
    assert bh.main(["--check", str(f), "--only", "sim_core.params:Gear"]) == 1
    out = capsys.readouterr().out
    assert f"differs  {cid}" in out and "absent   sim_core.params:Gear[gone]" in out


def test_recordings_compare_field_by_field():
    from wear_reducer.recording.compare import first_difference

    a = {"state.time": np.arange(5.0), "wear": [(0.1, float("nan"), "x")], "lyapunov": [(0.2, 0.5)]}
    b = {"state.time": np.arange(5.0), "wear": [(0.1, float("nan"), "x")], "lyapunov": [(0.2, 0.5)]}
    assert first_difference(a, b) is None  # the same NaN is the same value
    b["state.time"] = np.r_[0.0, 1.0, 2.5, 3.0, 4.0]
    assert first_difference(a, b).startswith("state.time[2]: ")
    b["state.time"] = np.arange(5.0)
    b["lyapunov"] = [(0.2, np.nextafter(0.5, 1.0))]
    assert first_difference(a, b).startswith("lyapunov[0]: ")
    b["lyapunov"] = [(0.2, 0.5)]
    b["state.time"] = np.arange(4.0)
    assert "the first 4 samples are bit-identical" in first_difference(a, b)


def test_suggest_moved_finds_where_the_names_went(bh):
    api = {"sim_core.old_mesh": ("tooth_compliance", "FlankWear", "hertz_compliance"),
           "sim_core.mesh.geometry": ("mesh_geometry",), "sim_core.old_gone": ("no_such_name",)}
    assert bh.suggest_moved(api, {}, ("sim_core",)) == {"sim_core.old_mesh": "sim_core.mesh.stiffness"}
    assert bh.suggest_moved(api, {"sim_core.old_mesh": "sim_core.mesh.stiffness"}, ("sim_core",)) == {}


def test_a_module_from_another_checkout_is_missing(bh, monkeypatch, tmp_path):
    """The venv's editable install may find, in the checkout it was made from, a module this
    checkout no longer has: that is not this checkout's behaviour."""
    assert bh.import_here("sim_core.mesh.params").__name__ == "sim_core.mesh.params"
    monkeypatch.setattr(bh.core, "ROOT", tmp_path)
    with pytest.raises(ImportError, match="outside this checkout"):
        bh.import_here("sim_core.mesh.params")
    with pytest.raises(bh.Missing):
        bh.resolve("sim_core.mesh.params:Gear")
    assert bh.import_here("numpy") is np  # other packages are not this checkout's
