"""HDF5 results: round trip, live SWMR reader, SIGKILLed writer, float32, XDMF, restart state."""

import json
import os
import signal
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest

from sphcore.io import ResultReader, ResultWriter, summary, write_xdmf

N = 50
SCENARIO = json.dumps({"name": "io-test", "dim": 2, "materials": {"basalt": {"preset": "basalt"}}})
PLAN = {"dim": 2, "kernel": "cubic_spline", "strength": True}


def fields_for(dim):
    return {
        "position": (dim,),
        "velocity": (dim,),
        "density": (),
        "pressure": (),
        "mass": (),
        "material_id": (),
        "deviatoric_stress": (dim, dim),
        "damage": (),
    }


def series_for(dim):
    return {"time": (), "dt": (), "kinetic_energy": (), "internal_energy": (), "total_energy": (),
            "momentum": (dim,), "angular_momentum": (3,), "wall_seconds": ()}


def snapshot_arrays(k, dim, n=N):
    """Deterministic, snapshot-dependent values that are not exactly representable in float32."""
    rng = np.random.default_rng(1000 + k)
    out = {name: rng.standard_normal((n, *shape)) * (1.0 + 1.0 / 3.0) for name, shape in fields_for(dim).items()}
    out["material_id"] = (np.arange(n) + k) % 3
    return out


def series_rows(start, rows, dim):
    r = np.arange(start, start + rows, dtype=np.float64)
    return {"time": 1e-3 * r, "dt": np.full(rows, 1e-3), "kinetic_energy": np.sin(r), "internal_energy": np.cos(r),
            "total_energy": 1.0 + 1e-4 * r, "momentum": np.outer(r, np.arange(dim)), "angular_momentum": np.outer(r, [0, 0, 1.0]),
            "wall_seconds": 0.01 * r}


def make_writer(path, dim=2, precision="float64", fragments=True, attrs=None):
    return ResultWriter(
        path, scenario_json=SCENARIO, plan=PLAN, n_particles=N, dim=dim, fields=fields_for(dim),
        precision=precision, series_fields=series_for(dim), fragments=fragments,
        attrs=attrs if attrs is not None else {"code_version": "deadbeef", "attempt": 2, "resumed_from": None,
                                               "tags": ["impact", "basalt"]},
    )


def assert_snapshot(got, k, dim, dtype=np.float64):
    want = snapshot_arrays(k, dim)
    assert set(got) == set(want)
    for name, a in want.items():
        expected = a.astype(np.int32) if name == "material_id" else a.astype(dtype)
        assert got[name].dtype == expected.dtype, name
        np.testing.assert_array_equal(got[name], expected, err_msg=name)


def write_run(path, dim=2, precision="float64", n_snap=3):
    with make_writer(path, dim=dim, precision=precision) as w:
        for k in range(n_snap):
            assert w.write_snapshot(10 * k, 0.01 * k, snapshot_arrays(k, dim)) == k
            w.append_series(series_rows(10 * k, 10, dim))
        w.write_fragments(n_snap - 1, count=3, masses=[1.0, 5.0, 2.0],
                          com_velocities=np.arange(3 * dim, dtype=float).reshape(3, dim), largest_fraction=0.625)
        w.set_attrs({"status": "running", "diagnostic": {"dt_min": 1e-9}})
        w.set_attrs({"status": "completed"})


# ---------------------------------------------------------------------------------------------
def test_round_trip_of_every_field_series_fragment_and_attribute(tmp_path):
    p = tmp_path / "run.h5"
    write_run(p)
    with ResultReader(p) as r:
        assert (r.n_particles, r.dim, r.precision, r.n_snapshots) == (N, 2, "float64", 3)
        assert r.fields == fields_for(2)
        np.testing.assert_array_equal(r.steps(), [0, 10, 20])
        np.testing.assert_array_equal(r.times(), [0.0, 0.01, 0.02])
        for k in range(3):
            assert_snapshot(r.snapshot(k), k, 2)
        assert set(r.snapshot(-1, fields=["density"])) == {"density"}
        with pytest.raises(IndexError):
            r.snapshot(3)
        s = r.series()
        want = series_rows(0, 30, 2)
        assert set(s) == set(want)
        for name, a in want.items():
            np.testing.assert_array_equal(s[name], a, err_msg=name)
        fr = r.fragments(2)
        assert fr["count"] == 3 and fr["largest_fraction"] == 0.625
        np.testing.assert_array_equal(fr["masses"], [5.0, 2.0, 1.0])  # sorted descending
        np.testing.assert_array_equal(fr["velocities"], [[2.0, 3.0], [4.0, 5.0], [0.0, 1.0]])  # kept with their masses
        with pytest.raises(KeyError):
            r.fragments(0)
        a = r.attrs
        assert a["code_version"] == "deadbeef" and a["attempt"] == 2 and a["resumed_from"] is None
        assert a["tags"] == ["impact", "basalt"]
        assert a["status"] == "completed" and a["diagnostic"] == {"dt_min": 1e-9}
        assert r.scenario == json.loads(SCENARIO) and r.plan == PLAN


def test_single_row_series_and_validation(tmp_path):
    p = tmp_path / "run.h5"
    with make_writer(p) as w:
        w.append_series({k: v[0] for k, v in series_rows(0, 1, 2).items()})  # one row given without axis 0
        with pytest.raises(ValueError, match="same number of rows"):
            bad = series_rows(0, 2, 2)
            bad["dt"] = np.ones(3)
            w.append_series(bad)
        with pytest.raises(ValueError, match="missing fields"):
            w.write_snapshot(0, 0.0, {"density": np.zeros(N)})
        arrays = snapshot_arrays(0, 2)
        arrays["position"] = np.zeros((N, 3))
        with pytest.raises(ValueError, match="position"):
            w.write_snapshot(0, 0.0, arrays)
        with pytest.raises(IndexError):
            w.write_fragments(0, count=0, masses=[], com_velocities=np.zeros((0, 2)), largest_fraction=0.0)
    with ResultReader(p) as r:
        assert r.n_snapshots == 0
        assert len(r.series()["time"]) == 1
    with pytest.raises(FileExistsError):  # never clobber a run's file
        make_writer(p)


def test_float32_output_and_restart_refusal(tmp_path):
    p = tmp_path / "run32.h5"
    write_run(p, precision="float32", n_snap=2)
    with ResultReader(p) as r:
        assert r.precision == "float32"
        assert_snapshot(r.snapshot(1), 1, 2, dtype=np.float32)
        assert r.times().dtype == np.float64
        with pytest.raises(ValueError, match="float64"):
            r.load_state(1)


def test_restart_state_is_float64_exact(tmp_path):
    p = tmp_path / "run.h5"
    write_run(p, n_snap=2)
    with ResultReader(p) as r:
        state = r.load_state(1)
    assert state.pop("time") == 0.01 and state.pop("step") == 10
    assert_snapshot(state, 1, 2)  # bit-identical, float64 (material_id int32)


# ---------------------------------------------------------------------------------------------
# a writer in another process (SWMR: one writer, readers elsewhere)
CHILD = """
import sys, time
sys.path.insert(0, {testdir!r})
from test_io import make_writer, snapshot_arrays, series_rows
mode = sys.argv[1]
w = make_writer({path!r}, dim=3)
print("ready", flush=True)
k = 0
while True:
    if mode == "step" and sys.stdin.readline().strip() != "go":
        break
    w.write_snapshot(k, 0.5 * k, snapshot_arrays(k, 3))
    w.append_series(series_rows(k, 1, 3))
    w.set_attrs({{"progress": k}})
    print(k, flush=True)
    k += 1
w.close()
"""


def start_writer(tmp_path, mode):
    p = tmp_path / "live.h5"
    script = tmp_path / "child.py"
    script.write_text(CHILD.format(testdir=str(Path(__file__).parent), path=str(p)))
    proc = subprocess.Popen([sys.executable, str(script), mode], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    return p, proc


def test_reader_follows_a_live_writer(tmp_path):
    p, proc = start_writer(tmp_path, "step")
    try:
        with ResultReader(p) as r:
            assert r.n_snapshots == 0
            for k in range(5):
                proc.stdin.write("go\n")
                proc.stdin.flush()
                assert proc.stdout.readline().strip() == str(k)
                assert r.n_snapshots == k  # nothing new until refresh
                assert r.refresh() == k + 1
                assert_snapshot(r.snapshot(k), k, 3)
                assert r.attrs["progress"] == k
                np.testing.assert_array_equal(r.series()["time"], 1e-3 * np.arange(k + 1))
            proc.stdin.write("stop\n")
            proc.stdin.flush()
            assert proc.wait(timeout=30) == 0
            r.refresh()
            assert r.n_snapshots == 5
    finally:
        proc.kill()


def test_a_reader_opened_while_another_thread_reads_the_file_sees_every_committed_snapshot(tmp_path):
    """HDF5 shares one open file, metadata cache included, among a process's handles: a reader opened while
    another thread still had the file open saw that handle's snapshot count, not what the writer committed
    since (2 of 4 here, before ``sphcore.io.open_exclusively``; an API serving a live job listed 26 of 31
    snapshots after its end).  Now the second open waits for the first reader to close, then sees all."""
    import threading

    p, proc = start_writer(tmp_path, "step")

    def go(k):
        proc.stdin.write("go\n")
        proc.stdin.flush()
        assert proc.stdout.readline().strip() == str(k)

    try:
        go(0), go(1)
        held, release = threading.Event(), threading.Event()
        first: dict = {}

        def holder():  # e.g. a request reading a snapshot
            with ResultReader(p) as r:
                first["n"] = r.n_snapshots
                held.set()
                release.wait(30)

        second: dict = {}

        def opener():  # e.g. the snapshot list, asked for meanwhile
            with ResultReader(p) as r:
                second["n"] = r.n_snapshots
                second["times"] = r.times().tolist()

        t1 = threading.Thread(target=holder)
        t1.start()
        assert held.wait(30) and first["n"] == 2
        go(2), go(3)
        t2 = threading.Thread(target=opener)
        t2.start()
        t2.join(0.5)
        waited = t2.is_alive()  # it waits for the holder instead of sharing the holder's view
        release.set()
        t1.join(30), t2.join(30)
        assert second["n"] == 4 and second["times"] == [0.0, 0.5, 1.0, 1.5], second
        assert waited
        # reentrant within a thread; a holder that never lets go makes others fail, not read stale data
        from sphcore.io import open_exclusively

        with ResultReader(p) as a, ResultReader(p) as b:
            assert a.n_snapshots == b.n_snapshots == 4
            err: list = []
            t3 = threading.Thread(target=lambda: err.append(pytest.raises(TimeoutError, _open_briefly, p)))
            t3.start()
            t3.join(30)
            assert err and "kept it open" in str(err[0].value)
        with open_exclusively(p):  # released: free again
            pass
    finally:
        proc.stdin.write("stop\n")
        proc.stdin.flush()
        proc.wait(timeout=30)


def _open_briefly(p):
    from sphcore.io import open_exclusively

    with open_exclusively(p, wait=0.2):
        pass


def test_every_flushed_snapshot_survives_sigkill(tmp_path):
    p, proc = start_writer(tmp_path, "run")
    reported = [proc.stdout.readline().strip() for _ in range(6)]
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    assert reported == [str(k) for k in range(6)]
    with pytest.raises(OSError):  # a plain open refuses the file (SWMR consistency flag still set)
        h5py.File(p, "r")
    with ResultReader(p) as r:
        n = r.n_snapshots
        assert n >= 6
        for k in range(n):
            assert_snapshot(r.snapshot(k), k, 3)
        np.testing.assert_array_equal(r.steps(), np.arange(n))
        assert len(r.series()["time"]) >= 6
        assert r.attrs["progress"] >= 5
        state = r.load_state(n - 1)
        assert state["step"] == n - 1


# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_xdmf_names_every_snapshot_and_field(tmp_path, dim):
    p = tmp_path / "run.h5"
    write_run(p, dim=dim, n_snap=3)
    x = write_xdmf(p)
    assert x == tmp_path / "run.xdmf"
    root = ET.parse(x).getroot()
    assert root.tag == "Xdmf" and root.get("Version") == "3.0"
    grids = root.findall("./Domain/Grid/Grid")
    assert len(grids) == 3
    assert [float(g.find("Time").get("Value")) for g in grids] == [0.0, 0.01, 0.02]
    comps = {1: ["x"], 2: ["x", "y"]}  # 3-vectors and 3x3 tensors stay whole
    expected = set()
    for name, shape in fields_for(dim).items():
        if shape in ((), (3,), (3, 3)):
            expected.add(name)
        elif len(shape) == 1:
            expected |= {f"{name}_{c}" for c in comps[dim]}
        else:
            expected |= {f"{name}_{a}{b}" for a in comps[dim] for b in comps[dim]}
    with h5py.File(p, "r") as f:
        for g in grids:
            assert g.find("Topology").get("TopologyType") == "Polyvertex"
            assert g.find("Geometry").get("GeometryType") == {1: "X_Y_Z", 2: "XY", 3: "XYZ"}[dim]
            assert {a.get("Name") for a in g.findall("Attribute")} == expected
            for item in g.iter("DataItem"):
                if item.get("Format") == "HDF":
                    fname, dset = item.text.split(":")
                    assert fname == "run.h5"
                    assert f[dset].shape == tuple(int(s) for s in item.get("Dimensions").split())


def test_summary(tmp_path):
    p = tmp_path / "run.h5"
    write_run(p)
    s = summary(p)
    assert (s["n_particles"], s["dim"], s["n_snapshots"]) == (N, 2, 3)
    assert s["times"] == [0.0, 0.01, 0.02]
    assert set(s["fields"]) == set(fields_for(2))
    assert s["series"]["total_energy"]["last"] == pytest.approx(1.0 + 29e-4)
    assert s["energy_error"] == pytest.approx(29e-4)
    assert s["fragments"]["count"] == 3 and s["fragments"]["largest_masses"] == [5.0, 2.0, 1.0]
    assert s["status"] == "completed" and s["diagnostic"] == {"dt_min": 1e-9}
    assert s["attrs"]["code_version"] == "deadbeef"
    json.dumps(s)  # printable as JSON


def test_series_longer_than_one_chunk_reads_back_in_order(tmp_path):
    """Thousands of small series appends (one per chunk of steps) read back exactly, live and after close.

    Guards against an HDF5 2.0 behaviour: refreshing one dataset in SWMR mode made later chunks of
    another dataset read as copies of its first chunk.
    """
    from sphcore.io import ResultReader, ResultWriter

    p = tmp_path / "series.h5"
    w = ResultWriter(p, scenario_json="{}", plan={}, n_particles=2, dim=1, fields={"position": (1,)},
                     series_fields={"time": ()}, attrs={})
    w.write_snapshot(0, 0.0, {"position": np.zeros((2, 1))})
    t = 0
    live = ResultReader(p)
    for _ in range(700):
        w.append_series({"time": np.arange(t, t + 7, dtype=float)})
        t += 7
    live.refresh()
    np.testing.assert_array_equal(live.series()["time"], np.arange(t, dtype=float))
    w.close()
    live.close()
    with ResultReader(p) as r:
        np.testing.assert_array_equal(r.series()["time"], np.arange(t, dtype=float))


def test_resumed_run_measures_conservation_from_the_scenarios_start(tmp_path):
    """A run resumed from an earlier attempt's last snapshot continues bit for bit; its file holds the whole run
    (the earlier snapshots and series are carried over); its energy error and momentum drift are measured
    against the scenario's t = 0 state, not the state it resumed from (so they equal the uninterrupted run's:
    most of Sod's energy error is made in the first half)."""
    from scenarios import example

    from sphcore.runner import run_scenario

    full = example("sod_shock_tube", time={"t_end": 0.2}, output={"snapshot_interval": 0.05})
    first = example("sod_shock_tube", time={"t_end": 0.1}, output={"snapshot_interval": 0.05})
    straight = run_scenario(full, tmp_path / "straight.h5")
    leg1 = run_scenario(first, tmp_path / "attempt-1.h5")
    resumed = run_scenario(full, tmp_path / "attempt-2.h5", resume_from=tmp_path / "attempt-1.h5")
    assert resumed.status == "succeeded" and resumed.resumed_from
    assert leg1.accuracy["energy_error"] > 0.5 * straight.accuracy["energy_error"] > 0  # the first half counts
    assert resumed.accuracy["energy_error"] == pytest.approx(straight.accuracy["energy_error"], rel=1e-9)
    assert resumed.accuracy["momentum_drift"] == pytest.approx(straight.accuracy["momentum_drift"], rel=1e-6, abs=1e-15)
    with ResultReader(tmp_path / "straight.h5") as a, ResultReader(tmp_path / "attempt-2.h5") as b:
        assert b.n_snapshots == a.n_snapshots == 5
        np.testing.assert_array_equal(b.times(), a.times())
        for k in range(a.n_snapshots):
            np.testing.assert_array_equal(b.snapshot(k)["position"], a.snapshot(k)["position"])
        sa, sb = a.series(), b.series()
        np.testing.assert_array_equal(sb["time"], sa["time"])
        np.testing.assert_array_equal(sb["total_energy"], sa["total_energy"])
