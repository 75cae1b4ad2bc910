"""Studies on a dask LocalCluster and a process pool give the serial numbers; resume; labelled export."""

import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from lft_builders.cli import main
from lft_builders.study import runner
from lft_builders.study.launch import task_folder
from lft_builders.study.runner import run_study
from lft_builders.study.spec import load_study
from lft_builders.study.tasks import study_namespace
from mulft.execution import TaskStore, executor_from, run_tasks

distributed = pytest.importorskip("distributed")

STUDY = """
[study]
title = "typical section, small robust box"
case = "typical-section"
altitude_m = 0.0
[model]
mach_range = [0.12, 0.55]
mach_nominal = 0.3
[nominal]
selected_machs = [0.3]
[robust]
certify = false
mass = "5 %"
damping = [0.0, 0.03]
stiffness = "10 %"
max_evals = 4
mu_points = 0
"""
PARTS = ("nominal", "robust")  # the whole study here (no fuel states, no mu picture)


def numbers(d):
    """The report tree without wall times (everything else must match bit for bit)."""
    if isinstance(d, dict):
        return {k: numbers(v) for k, v in d.items() if k not in ("time_s", "timings_s")}
    if isinstance(d, list):
        return [numbers(v) for v in d]
    return d


def same(a, b):
    return json.dumps(numbers(a), sort_keys=True) == json.dumps(numbers(b), sort_keys=True)


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as lc, distributed.Client(lc) as client:
        yield lc, client


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    folder = tmp_path_factory.mktemp("study")
    path = folder / "small.toml"
    path.write_text(STUDY)
    spec = load_study(path)
    store = TaskStore(folder / "serial.tasks", study_namespace(spec, PARTS, True))
    res = run_study(spec, parts=PARTS, store=store)
    return path, spec, store, res


def test_local_cluster_gives_the_serial_study_bit_for_bit(cluster, serial):
    _, client = cluster
    _, spec, _, ref = serial
    got = run_study(spec, parts=PARTS, executor=client.get_executor())
    assert same(got.to_dict(), ref.to_dict())
    assert got.robust[0].lowest.point.value == ref.robust[0].lowest.point.value


def test_scheduler_address_connects(cluster):
    lc, _ = cluster
    with executor_from(scheduler=lc.scheduler_address) as ex:
        assert run_tasks(abs, [-2, 3], executor=ex) == [2, 3]


def test_unreachable_scheduler_is_a_clear_error():
    with pytest.raises(OSError, match="tcp://127.0.0.1:9"):
        with executor_from(scheduler="tcp://127.0.0.1:9", timeout_s=0.5):
            pass


@pytest.mark.slow
def test_cli_on_a_running_scheduler_gives_the_serial_report(cluster, serial, tmp_path):
    lc, _ = cluster
    path, _, _, ref = serial
    out = tmp_path / "rep"
    assert main(["study", str(path), "--out", str(out), "--scheduler", lc.scheduler_address, "--quiet"]) == 0
    got = json.loads((out / "report.json").read_text())
    assert same(got, json.loads(json.dumps(ref.to_dict())))
    assert got["robust"] and got["nominal"]["speed_rows"]
    assert (out / "study.nc").is_file() and not task_folder(out).exists()  # checkpoints removed


def test_client_itself_is_an_executor(cluster):
    _, client = cluster
    assert run_tasks(np.square, [1.0, 2.0, 3.0], executor=client) == [1.0, 4.0, 9.0]


def test_resume_takes_finished_tasks_from_the_store(serial, monkeypatch):
    _, spec, store, ref = serial
    assert len(store) == 2  # nominal, the robust row

    def refuse(*a, **k):
        raise AssertionError("a stored task was computed again")

    monkeypatch.setattr(runner, "robust_bounds", refuse)
    monkeypatch.setattr(runner, "nominal_comparison", refuse)
    again = run_study(spec, parts=PARTS, store=store)
    assert same(again.to_dict(), ref.to_dict())


def test_dataset_carries_the_report_numbers(serial):
    xr = pytest.importorskip("xarray")
    _, _, _, ref = serial
    ds = ref.to_dataset()
    assert isinstance(ds, xr.Dataset)
    t3 = ref.table3
    for j, side in enumerate(("lowest", "highest")):
        assert ds["mach_flutter"].sel(state="nominal", side=side).item() == t3[j]["mach_flutter"]
    assert list(ds["certificate_status"].values.ravel()) == ["not certified"] * 2
    assert ds["nominal_pk_tas_mps"].item() == ref.nominal.speed_rows[0]["pk_tas_mps"]
    assert ds["nominal_pk_tas_mps"].attrs["units"] == "m/s"
    assert ref.to_dataframe().loc[("nominal", "lowest"), "mach_flutter"] == t3[0]["mach_flutter"]


@pytest.mark.slow
def test_process_pool_gives_the_serial_study(serial):
    _, spec, _, ref = serial
    with ProcessPoolExecutor(2) as ex:
        got = run_study(spec, parts=PARTS, executor=ex)
    assert same(got.to_dict(), ref.to_dict())


@pytest.mark.slow
def test_heavy_store_on_two_workers_gives_the_serial_report(tmp_path):
    from pathlib import Path

    toml = Path(__file__).resolve().parents[2] / "examples" / "heavy_store.toml"
    a, b = tmp_path / "serial", tmp_path / "workers"
    assert main(["study", str(toml), "--out", str(a), "--quiet"]) == 0
    assert main(["study", str(toml), "--out", str(b), "--workers", "2", "--quiet"]) == 0
    ra, rb = (json.loads((p / "report.json").read_text()) for p in (a, b))
    assert same(ra, rb)


def test_cli_resume_uses_the_checkpoints_and_removes_them(serial, tmp_path, monkeypatch):
    _, spec, store, ref = serial
    out = tmp_path / "rep"
    ckpt = TaskStore(task_folder(out), study_namespace(spec, ("nominal", "robust", "fuel_sweep", "mu"), True))
    for key in (["nominal"], ["robust", None]):  # as an interrupted command run left them
        ckpt.put(key, store.get(key))

    def refuse(*a, **k):
        raise AssertionError("a checkpointed task was computed again")

    monkeypatch.setattr(runner, "robust_bounds", refuse)
    monkeypatch.setattr(runner, "nominal_comparison", refuse)
    path = serial[0]
    assert main(["study", str(path), "--out", str(out), "--resume", "--quiet"]) == 0
    assert same(json.loads((out / "report.json").read_text()), json.loads(json.dumps(ref.to_dict())))
    assert not task_folder(out).exists()
