"""Campaigns on Dask: the rows of a local cluster, of a separately started scheduler and
workers, and of a campaign whose worker is SIGKILLed, all equal the runs done one after the
other in this process; an error row; ``--resume``."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import psutil
import pytest
from campaign_files import HARDOVER_GRID, comparable, read_rows, write_campaign

from bench.campaign.engine import dask_client
from bench.campaign.loader import load_campaign
from bench.campaign.plan import plan_campaign
from bench.campaign.task import run_job
from bench.cli import main
from bench.recording.jsonable import to_jsonable

DEADLINE_S = 240.0
"""Generous: a host four times slower, under load, still finishes the small campaigns."""
DASK = str(Path(sys.executable).with_name("dask"))
HILBENCH = str(Path(sys.executable).with_name("hilbench"))


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Six 1.5 s runs: a hardover below and above threshold on each lane."""
    return write_campaign(tmp_path_factory.mktemp("campaign"), HARDOVER_GRID)


@pytest.fixture(scope="module")
def serial_rows(campaign_file: Path) -> list[dict[str, Any]]:
    """The campaign's runs done one after the other in this process, no Dask."""
    plan = plan_campaign(load_campaign(campaign_file))
    rows = [json.loads(json.dumps(to_jsonable(run_job(job).row))) for job in plan.jobs]
    return comparable(rows)


def test_a_local_cluster_of_two_gives_the_rows_of_serial_runs(
    campaign_file: Path, serial_rows: list[dict[str, Any]], tmp_path: Path
) -> None:
    out = tmp_path / "out"
    assert main(["campaign", str(campaign_file), "--workers", "2", "--out", str(out)]) == 0
    rows = read_rows(out)
    assert comparable(rows) == serial_rows
    assert len({row["worker"] for row in rows}) == 2  # both workers ran some
    record = json.loads((out / "campaign.json").read_text())
    assert record["engine"]["workers"] == 2
    assert record["engine"]["scheduler"].startswith("tcp://127.0.0.1:")
    assert record["counts"]["rows"] == 6 and record["counts"]["expected"] == 6
    # detection as the monitor says: 5 frames of 5 ms above threshold, nothing below it
    assert [row["detected"] for row in rows] == [False] * 3 + [True] * 3
    assert [row["detection_time_s"] for row in rows[3:]] == pytest.approx([0.025] * 3, abs=1e-9)
    csv_lines = (out / "runs.csv").read_text().splitlines()
    assert len(csv_lines) == 7 and csv_lines[0].startswith("index,run_id,faults.0.magnitude,")
    assert not list((out / "runs").iterdir())  # every run as expected: no folder kept


def _callback_periods_ms(dask_worker: Any = None, dask_scheduler: Any = None) -> dict[str, float]:
    """The periodic callbacks of the Dask server this runs in, by name, in ms."""
    server = dask_worker if dask_worker is not None else dask_scheduler
    return {name: float(pc.callback_time) for name, pc in server.periodic_callbacks.items()}


def test_the_local_cluster_keeps_its_housekeeping_off_the_runs_cores() -> None:
    """Dask's defaults sample each worker's thread every 10 ms and poll memory and the event
    loops every 20-100 ms; the local cluster's worker and scheduler wake at most once a
    second for them."""
    with dask_client(None, 1) as (client, _info):
        (worker,) = client.run(_callback_periods_ms).values()
        scheduler = client.run_on_scheduler(_callback_periods_ms)
    assert "profile" not in worker
    assert min(worker.values()) >= 1000.0, worker
    assert scheduler["tick"] >= 1000.0 and scheduler["monitor"] >= 1000.0, scheduler
    assert not [name for name in scheduler if name.startswith("amm")], scheduler


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
        return port


def _wait_for_port(port: int, process: subprocess.Popen[bytes]) -> None:
    deadline = time.monotonic() + DEADLINE_S
    while time.monotonic() < deadline:
        assert process.poll() is None, process.communicate()[1].decode()[-2000:]
        with socket.socket() as probe:
            if probe.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.1)
    raise AssertionError(f"nothing listens on 127.0.0.1:{port}")


@pytest.fixture
def dask_cluster() -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A ``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1, real TCP."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    loopback = ["--host", "127.0.0.1", "--no-dashboard"]
    processes = [
        subprocess.Popen(
            [DASK, "scheduler", "--port", str(port), *loopback], stderr=subprocess.PIPE
        )
    ]
    try:
        _wait_for_port(port, processes[0])
        for _ in range(2):
            processes.append(
                subprocess.Popen(
                    [DASK, "worker", address, "--nthreads", "1", *loopback],
                    stderr=subprocess.DEVNULL,
                )
            )
        yield address, processes[1:]
    finally:
        for process in reversed(processes):
            process.terminate()
        for process in processes:
            try:
                process.wait(30)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def test_a_separate_scheduler_and_two_workers_give_the_same_rows(
    campaign_file: Path,
    serial_rows: list[dict[str, Any]],
    dask_cluster: tuple[str, list[subprocess.Popen[bytes]]],
    tmp_path: Path,
) -> None:
    address, workers = dask_cluster
    out = tmp_path / "out"
    assert main(["campaign", str(campaign_file), "--scheduler", address, "--out", str(out)]) == 0
    rows = read_rows(out)
    assert comparable(rows) == serial_rows
    started = {
        child.pid
        for worker in workers
        for child in [psutil.Process(worker.pid), *psutil.Process(worker.pid).children(True)]
    }
    ran_on = {int(row["worker"].rsplit(":", 1)[1]) for row in rows}
    assert ran_on <= started  # the runs ran in the separately started workers
    assert json.loads((out / "campaign.json").read_text())["engine"]["local"] is False


def test_a_worker_killed_mid_campaign_has_its_run_retried_and_every_row_is_there(
    tmp_path: Path,
) -> None:
    body = """
    [axes]
    "faults.0.lane" = ["A", "B", "C"]
    seed = [1, 2, 3, 4]
    [expect]
    detected_within_s = 0.05
    """
    path = write_campaign(tmp_path, body, duration=2.5)
    out = tmp_path / "out"
    campaign = subprocess.Popen(
        [HILBENCH, "campaign", str(path), "--workers", "2", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + DEADLINE_S
        jsonl = out / "runs.jsonl"
        while not (jsonl.is_file() and jsonl.read_text().count("\n") >= 1):
            assert campaign.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        done_before = jsonl.read_text().count("\n")
        workers = _worker_processes(campaign.pid)
        assert len(workers) == 2
        victim = workers[0]
        os.kill(victim.pid, signal.SIGKILL)  # mid-run: the workers run back to back
        stdout, stderr = campaign.communicate(timeout=DEADLINE_S)
    finally:
        if campaign.poll() is None:
            campaign.kill()
            campaign.wait()
    assert campaign.returncode == 0, stderr.decode()[-3000:]
    rows = read_rows(out)
    assert [row["index"] for row in rows] == list(range(12))  # all there, none twice
    assert all(row["verdict"] != "error" and row["expected"] for row in rows)
    assert done_before < 12
    pids = {int(row["worker"].rsplit(":", 1)[1]) for row in rows}
    survivors = {worker.pid for worker in workers[1:]}
    assert pids - survivors - {victim.pid}, "no run was done by the replacement worker"
    assert b"12 of 12 runs" in stdout


def _worker_processes(pid: int) -> list[psutil.Process]:
    """The local cluster's worker processes (the campaign's children running Dask workers),
    once both have started."""
    deadline = time.monotonic() + DEADLINE_S
    while time.monotonic() < deadline:
        children = psutil.Process(pid).children()
        workers = [
            child
            for child in children
            if "multiprocessing" in " ".join(child.cmdline())
            and "resource_tracker" not in " ".join(child.cmdline())
        ]
        if len(workers) >= 2:
            return workers
        time.sleep(0.05)
    raise AssertionError("the campaign's two worker processes did not start")


def test_a_run_that_raises_is_an_error_row_and_its_folder_is_kept(tmp_path: Path) -> None:
    # a delay fault needs a positive magnitude: the scenario loader lets 0 through, the AHRS
    # model refuses it when the rig is built, inside the run
    body = """
    [set]
    [axes]
    "faults.0" = [{ kind = "delay", magnitude = 0.0 }, { kind = "hardover", magnitude = 20.0 }]
    [expect]
    detected_within_s = 0.05
    """
    path = write_campaign(tmp_path, body.replace("[set]\n", ""))
    out = tmp_path / "out"
    assert main(["campaign", str(path), "--workers", "1", "--out", str(out)]) == 1
    error, good = read_rows(out)
    assert error["verdict"] == "error" and error["expected"] is False
    assert "delay fault needs a positive magnitude" in error["error"]
    assert good["verdict"] != "error" and good["expected"] is True
    kept = out / "runs" / f"00000-{error['run_id']}"
    assert "delay fault needs" in (kept / "error.txt").read_text()
    assert (kept / "scenario.toml").is_file()
    record = json.loads((out / "campaign.json").read_text())
    assert record["counts"]["errors"] == 1


def test_resume_reruns_nothing_that_finished(
    campaign_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    assert main(["campaign", str(campaign_file), "--workers", "2", "--out", str(out)]) == 0
    first = read_rows(out)
    # as if interrupted after four runs: the last two rows are gone
    lines = (out / "runs.jsonl").read_text().splitlines(keepends=True)
    by_index = sorted(lines, key=lambda line: json.loads(line)["index"])
    (out / "runs.jsonl").write_text("".join(by_index[:4]) + by_index[4][:25])  # a torn row
    assert (
        main(["campaign", str(campaign_file), "--workers", "2", "--out", str(out), "--resume"]) == 0
    )
    second = read_rows(out)
    assert second[:4] == first[:4]  # the very rows, wall times included: not run again
    assert comparable(second[4:]) == comparable(first[4:])
    assert second[4]["wall_time_s"] != first[4]["wall_time_s"]  # these two ran again
    csv_lines = (out / "runs.csv").read_text().splitlines()
    assert len(csv_lines) == 7  # rebuilt from the rows, no torn or doubled line
    capsys.readouterr()
    assert main(["campaign", str(campaign_file), "--out", str(out), "--resume", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["counts"]["resumed"] == 6 and record["engine"] is None  # no cluster started
    assert read_rows(out) == second


def test_campaign_runs_open_no_network_link_whatever_the_scenario_says(tmp_path: Path) -> None:
    """The scenario asks for zenoh and the Foxglove live server on a port this test holds,
    MAVLink telemetry to a UDP socket this test reads and CAN on a SocketCAN interface that
    does not exist: a campaign run uses none of them (neither server could bind, and opening
    that bus would fail the run; a udp_multicast bus here would reach the host's network)."""
    with socket.socket() as held, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as ground:
        held.bind(("127.0.0.1", 0))
        held.listen()
        ground.bind(("127.0.0.1", 0))
        ground.setblocking(False)
        zenoh_port, mavlink_port = held.getsockname()[1], ground.getsockname()[1]
        body = f"""
        "links.zenoh.enabled" = true
        "links.zenoh.listen" = ["tcp/127.0.0.1:{zenoh_port}"]
        "links.mavlink.enabled" = true
        "links.mavlink.telemetry_url" = "udpout:127.0.0.1:{mavlink_port}"
        "links.can.interface" = "socketcan"
        "links.can.channels" = {{ A = "hilbench-no0", B = "hilbench-no1", C = "hilbench-no2" }}
        "links.can.log_formats" = ["log"]
        "links.foxglove.enabled" = true
        "links.foxglove.port" = {zenoh_port}
        "recording.mcap" = true
        [axes]
        "faults.0.lane" = ["A", "B"]
        [expect]
        detected_within_s = 0.05
        """
        path = write_campaign(tmp_path, body, duration=1.3)  # the links join its [set]
        out = tmp_path / "out"
        assert main(["campaign", str(path), "--workers", "2", "--out", str(out)]) == 0
        rows = read_rows(out)
        assert [row["verdict"] != "error" for row in rows] == [True, True]
        with pytest.raises(BlockingIOError):
            ground.recv(2048)  # no telemetry came
