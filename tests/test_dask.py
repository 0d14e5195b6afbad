"""Studies on a Dask cluster give the same rows as local runs."""

import pytest

from swebench.runner.execute import run_study
from swebench.runner.study import load_study

pytest.importorskip("distributed")


def test_dask_local_cluster_results_equal_local_ones(registry, tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text('name = "tiny"\n[defaults]\nsteps = 50\nscene = "goutal-tf"\n'
                    '[[sweep]]\nscheme = ["hydrostatic-upwind", "sph-wb"]\nn = [30, 60]\n')
    study = load_study(path)
    local = run_study(study, registry, executor="serial")
    on_dask = run_study(study, registry, executor="dask", jobs=2)
    assert list(on_dask.status) == ["ok"] * 4
    for column in ("scheme", "n", "steps", "l2_q", "linf_q", "l2_h", "mass_balance"):
        assert list(on_dask[column]) == list(local[column]), column


# -- faults: one line, no traceback, a non-zero exit ----------------------------------------

import os  # noqa: E402
import socket  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from swebench.cli.main import main  # noqa: E402
from swebench.runner import dask_executor  # noqa: E402

FAULTY = str(Path(__file__).parent / "fault_plugins" / "faulty.py")
TINY = 'name = "tiny"\n[defaults]\nsteps = 5\nscene = "goutal-tf"\n[[sweep]]\nscheme = "hydrostatic-upwind"\nn = [30, 60]\n'


def tiny_study(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return str(path)


def one_error_line(capsys) -> str:
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("swebench: error: "), lines
    return lines[0]


def test_a_malformed_scheduler_address_is_one_line(tmp_path, capsys):
    assert main(["run", tiny_study(tmp_path), "--no-store", "--executor", "dask", "--scheduler", "foo"]) == 2
    line = one_error_line(capsys)
    assert "cannot connect to the Dask scheduler 'foo'" in line and "tcp://host:8786" in line


def test_an_unreachable_scheduler_is_one_line_after_a_short_timeout(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(dask_executor, "CONNECT_TIMEOUT", 1.0)
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    started = time.monotonic()
    assert main(["run", tiny_study(tmp_path), "--no-store", "--executor", "dask", "--scheduler", address]) == 2
    assert time.monotonic() - started < 15
    assert f"cannot connect to the Dask scheduler {address!r} (within 1 s)" in one_error_line(capsys)


def test_a_scheduler_without_the_dask_executor_is_an_error(tmp_path, capsys):
    assert main(["run", tiny_study(tmp_path), "--no-store", "--scheduler", "tcp://127.0.0.1:8786"]) == 2
    assert "used only by the dask executor" in one_error_line(capsys)


def test_a_local_cluster_serves_nothing_on_the_dashboard_port_and_q_silences_it(capfd, tmp_path):
    import dask

    with dask.config.set({"temporary-directory": str(tmp_path)}):  # the workers' scratch space
        client, cluster = dask_executor.connect(None, 1, quiet=True)
    try:
        ports = [sock.getsockname()[1] for sock in cluster.scheduler.http_server._sockets.values()]
        assert 8787 not in ports
    finally:
        dask_executor.close_session(client, cluster)
    assert "distributed" not in capfd.readouterr().err


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_lost_scheduler_stops_the_study_in_one_line_and_keeps_finished_runs(tmp_path, capsys):
    address = f"tcp://127.0.0.1:{free_port()}"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    env = {**os.environ, "DASK_TEMPORARY_DIRECTORY": str(tmp_path / "dask")}  # scratch space in tmp_path
    scheduler = subprocess.Popen([*dask, "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                                  "--dashboard-address", ":0"], env=env, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL)
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
                               "--nthreads", "1", "--no-dashboard", "--local-directory", str(tmp_path / "dask")],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    runs = tmp_path / "results" / "slow" / "runs"

    def kill_scheduler_once_a_run_is_stored():
        deadline = time.monotonic() + 120
        while not (runs.is_dir() and any(runs.iterdir())) and time.monotonic() < deadline:
            time.sleep(0.2)
        scheduler.kill()

    path = tmp_path / "slow.toml"
    path.write_text(f'name = "slow"\nplugins = [{FAULTY!r}]\n[defaults]\nscene = "goutal-tf"\n'
                    '[[sweep]]\nscheme = "test-sleepy"\nn = [1, 300, 301]\n')
    killer = threading.Thread(target=kill_scheduler_once_a_run_is_stored)
    try:
        time.sleep(2)  # the scheduler starts listening
        killer.start()
        code = main(["run", str(path), "-q", "--results", str(tmp_path / "results"), "--executor", "dask",
                     "--scheduler", address])
    finally:
        killer.join(timeout=130)
        scheduler.kill()
        worker.terminate()  # the nanny then ends its worker process
        scheduler.wait(timeout=10)
        worker.wait(timeout=10)
    assert code == 2
    assert "lost the connection to the Dask scheduler" in one_error_line(capsys)
    assert len(list(runs.iterdir())) == 1
