"""Sweeps (mjwalker sweep): specs, results in SQLite, and a real Dask cluster on 127.0.0.1: a
scheduler and two workers as processes of their own, serving every test here."""

import hashlib
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from mjwalker.app import cli, cluster, sweep, sweeping
from mjwalker.core.errors import InvalidFileError

SPEC = """\
# four short runs: Q-learning at two energy weights, and two random variations, every walk 8
# actions long
[defaults]
body = "biped"
steps = 20
walk_steps = 8

[[grid]]
learner = "q"
energy_cost_weight = [0.0, 0.01]
seed = 0

[[grid]]
learner = "variation"
variation = "random"
seed = [3, 4]
"""
RUNS = 4


def write_spec(folder: Path, text: str = SPEC, name: str = "tiny.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def rows(db: Path) -> dict[str, str]:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as reader:
        return dict(reader.execute("SELECT key, figures FROM runs"))


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def sweep_command(*argv: str) -> list[str]:
    return [sys.executable, "-m", "mjwalker", "sweep", *argv]


def start(*argv: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "dask", *argv],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )


def start_worker(address: str) -> subprocess.Popen:
    return start(
        *("worker", address, "--host", "127.0.0.1", "--nthreads", "1", "--no-nanny"),
        *("--no-dashboard", "--dashboard-address", "127.0.0.1:0"),
    )


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """A Dask scheduler and two workers, each its own process, on 127.0.0.1 only."""
    from dask.distributed import Client

    file = tmp_path_factory.mktemp("dask") / "scheduler.json"
    processes = [
        start(
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--dashboard-address",
            "127.0.0.1:0",
            "--scheduler-file",
            str(file),
        )
    ]
    try:
        for _ in range(300):
            if file.exists() and file.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(file.read_text())["address"]
        processes += [start_worker(address) for _ in range(2)]
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
            yield address, processes, client
    finally:
        for process in processes:
            process.kill()
            process.wait()


@pytest.fixture(scope="module")
def local_db(tmp_path_factory):
    """The tiny spec run on the local backend (threads), into a database of its own."""
    folder = tmp_path_factory.mktemp("local")
    spec = sweep.load_spec(write_spec(folder))
    assert sweeping.run(spec, folder / "local.db", threads=2) == (RUNS, RUNS)
    return folder / "local.db"


@pytest.fixture(scope="module")
def local(local_db):
    """The local backend's rows: what every backend must give."""
    return rows(local_db)


def test_a_spec_is_its_grids_crossed_and_each_run_is_seeded_by_its_key(tmp_path):
    spec = sweep.load_spec(write_spec(tmp_path))
    assert len(spec.runs) == RUNS
    assert [run["learner"] for run in spec.runs] == ["q"] * 2 + ["variation"] * 2
    assert [(r["energy_cost_weight"], r["seed"]) for r in spec.runs[:2]] == [(0.0, 0), (0.01, 0)]
    assert [r["seed"] for r in spec.runs[2:]] == [3, 4]
    unseeded = {"learner": "q", "steps": 20}
    assert sweep.run_seed(unseeded) == sweep.run_seed(dict(reversed(unseeded.items())))
    assert sweep.run_seed(unseeded) != sweep.run_seed({**unseeded, "steps": 21})
    assert sweep.load_spec(write_spec(tmp_path, "# comment\n" + SPEC)).digest == spec.digest


@pytest.mark.parametrize(
    "text, says",
    [
        ("[[grid]]\nlearner = 'q'\nsteps = [10, 10]\n", "listed twice"),
        ("[[grid]]\nlearner = 'walk'\n", "unknown learner 'walk'"),
        ("[[grid]]\nlearner = 'q'\nspeed = 2\n", "unknown run keys ['speed']"),
        ("[[grid]]\nlearner = 'q'\nfriction = -1\n", "friction"),
        ("[[grid]]\nlearner = 'q'\nbody = 'nobody.toml'\n", "nobody.toml"),
        ("[[grid]]\nlearner = 'q'\nseed = -1\n", "seed must be"),
        ("[[grid]]\nlearner = 'variation'\nwalk_steps = 0\n", "walk_steps must be"),
        ("[[grid]]\nlearner = 'variation'\nvariation = 'grid'\n", "the one kind is"),
        ("[[grid]]\nlearner = 'q'\nseed = { range = 0 }\n", "{ range = N }"),
        ("[grid]\nlearner = 'q'\n", "[[grid]]"),
        ("learner = 'q\n", "not readable TOML"),
    ],
)
def test_a_bad_spec_is_one_line_and_exit_code_2(tmp_path, capsys, text, says):
    with pytest.raises(InvalidFileError, match=None) as raised:
        sweep.load_spec(write_spec(tmp_path, text))
    assert says in str(raised.value)
    assert cli.main(["sweep", str(tmp_path / "tiny.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says in err and "Traceback" not in err


def test_the_cluster_is_on_loopback_alone(scheduler):
    _, processes, _ = scheduler
    for process in processes:
        for connection in psutil.Process(process.pid).net_connections(kind="inet"):
            assert connection.laddr.ip == "127.0.0.1", connection
            assert not connection.raddr or connection.raddr.ip == "127.0.0.1", connection


def test_the_cluster_gives_the_local_backends_rows_and_a_rerun_skips_them(
    scheduler, local, tmp_path, monkeypatch
):
    address, _, _ = scheduler
    spec = sweep.load_spec(write_spec(tmp_path))
    assert sweeping.run(spec, tmp_path / "dask.db", dask=address) == (RUNS, RUNS)
    assert rows(tmp_path / "dask.db") == local  # figures bit for bit, whatever the backend
    import mujoco

    import mjwalker

    _, recorded = sweeping.results.read(tmp_path / "dask.db")
    assert {(r.version, r.mujoco) for r in recorded} == {(mjwalker.__version__, mujoco.__version__)}

    def no_run(run):
        raise AssertionError("a run done before ran again")

    monkeypatch.setattr(sweep, "execute", no_run)
    before = sha(tmp_path / "dask.db")
    assert sweeping.run(spec, tmp_path / "dask.db", dask=address) == (RUNS, RUNS)
    assert sweeping.run(spec, tmp_path / "dask.db") == (RUNS, RUNS)
    assert rows(tmp_path / "dask.db") == local and sha(tmp_path / "dask.db") == before


def test_a_worker_killed_mid_run_loses_nothing(scheduler, local, tmp_path):
    address, _, client = scheduler
    doomed = start_worker(address)
    try:
        client.wait_for_workers(3, timeout=60)
        driver = subprocess.Popen(
            sweep_command(str(write_spec(tmp_path)), "--dask", address),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        busy = _worker_running_a_run(client, doomed.pid)
        doomed.kill()
        out, err = driver.communicate(timeout=300)
    finally:
        doomed.kill()
        doomed.wait()
    assert busy and driver.returncode == 0, err
    assert f"{RUNS} of {RUNS} runs" in out
    assert rows(tmp_path / "tiny.db") == local  # each run once, as the local backend gave it


def _worker_running_a_run(client, pid: int, timeout: float = 120) -> bool:
    """Wait until the worker of process ``pid`` is running one of the sweep's runs."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        pids = client.run(os.getpid)
        for worker, tasks in client.processing().items():
            if pids.get(worker) == pid and any(str(t).startswith("mjwalker-run-") for t in tasks):
                return True
        time.sleep(0.05)
    return False


def test_a_driver_killed_with_sigkill_resumes_to_the_same_table(scheduler, local, tmp_path):
    address, _, _ = scheduler
    spec_path, db = write_spec(tmp_path), tmp_path / "tiny.db"
    driver = subprocess.Popen(
        sweep_command(str(spec_path), "--dask", address),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (db.exists() and _count(db) >= 1):
        time.sleep(0.05)
    driver.send_signal(signal.SIGKILL)
    driver.wait()
    kept = rows(db)  # committed rows survive the kill, and the file is a sound database
    assert 1 <= len(kept) < RUNS and all(local[key] == figures for key, figures in kept.items())
    with sqlite3.connect(db) as check:
        assert check.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    # the resuming driver is this process: the same sweeping.run that `mjwalker sweep` calls
    assert sweeping.run(sweep.load_spec(spec_path), db, dask=address) == (RUNS, RUNS)
    assert rows(db) == local


def _count(db: Path) -> int:
    try:
        return len(rows(db))
    except sqlite3.Error:
        return 0  # not yet made


def test_a_database_that_is_not_this_specs_is_refused_untouched(tmp_path, capsys):
    spec_path = write_spec(tmp_path)
    other = write_spec(tmp_path, "[[grid]]\nlearner = 'variation'\nwalk_steps = 8\n", "other.toml")
    sweeping.run(sweep.load_spec(other), tmp_path / "other.db", threads=1)
    capsys.readouterr()
    corrupt = tmp_path / "corrupt.db"
    corrupt.write_bytes(os.urandom(4096))
    foreign = tmp_path / "foreign.db"
    with sqlite3.connect(foreign) as db:
        db.execute("CREATE TABLE notes (text TEXT)")
    for db, says in (
        (tmp_path / "other.db", "another spec"),
        (corrupt, "not a sweep database"),
        (foreign, "not a sweep's results"),
        (tmp_path, "not a file"),
    ):
        before = sha(db) if db.is_file() else None
        assert cli.main(["sweep", str(spec_path), "--db", str(db)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and says in err, err
        assert before is None or sha(db) == before


def test_a_locked_database_is_refused_untouched(tmp_path, capsys, monkeypatch):
    # refused after waiting 0.2 s for the other writer, not BUSY_MS's 2 s
    monkeypatch.setattr(sweeping.results, "BUSY_MS", 200)
    spec_path, db = write_spec(tmp_path), tmp_path / "tiny.db"
    spec = sweep.load_spec(spec_path)
    sweeping.results.Results(db, spec.digest, spec.to_json()).close()  # a sweep's, no runs yet
    holder = sqlite3.connect(db, isolation_level=None)
    holder.execute("BEGIN EXCLUSIVE")  # another program writing
    try:
        before = sha(db)
        assert cli.main(["sweep", str(spec_path)]) == 2
        assert "locked by another process" in capsys.readouterr().err
        assert sha(db) == before
    finally:
        holder.execute("ROLLBACK")
        holder.close()
    with sweeping.results.Results(db, spec.digest, spec.to_json()):  # a sweep still running
        assert cli.main(["sweep", str(spec_path)]) == 2
        assert "locked by another process" in capsys.readouterr().err


def test_the_report_tables_the_runs_and_draws_them(local_db, tmp_path, capsys):
    (tmp_path / "tiny.db").write_bytes(local_db.read_bytes())
    assert cli.main(["sweep", "report", str(tmp_path / "tiny.db")]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[0].startswith("| learner |") and len(table) == 2 + 3  # q at 2 weights, variation
    assert cli.main(["sweep", "report", str(tmp_path / "tiny.db"), "--json"]) == 0
    flat = json.loads(capsys.readouterr().out)
    assert len(flat) == RUNS and {row["seed"] for row in flat} == {0, 3, 4}
    assert cli.main(["sweep", "report", str(tmp_path / "tiny.db"), "--csv"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 1 + RUNS
    plot = tmp_path / "sweep.png"
    assert cli.main(["sweep", "report", str(tmp_path / "tiny.db"), "--plot", str(plot)]) == 0
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert cli.main(["sweep", "report", str(tmp_path / "none.db")]) == 2
    assert "no sweep database" in capsys.readouterr().err


@pytest.mark.parametrize(
    "name, runs",
    [("energy", 77), ("flight", 44), ("epsilon", 40), ("slides", 6), ("variations", 200)],
)
def test_the_shipped_specs_are_the_docs_experiments(name, runs):
    spec = sweep.load_spec(Path(__file__).resolve().parent.parent / "specs" / f"{name}.toml")
    assert len(spec.runs) == runs


def test_a_run_is_the_learner_it_names(tmp_path):
    import numpy as np

    from mjwalker.app import learning
    from mjwalker.lab.settings import draw_variation
    from mjwalker.physics import variations

    drawn = sweep.execute(
        {"learner": "variation", "variation": "random", "walk_steps": 8, "seed": 3}
    )
    settings = draw_variation(np.random.default_rng(3))
    assert drawn["figures"] == variations.gait_figures(8, 3, **settings)
    constant = {"learner": "q", "steps": 10, "epsilon": 0.2, "epsilon_final": "constant", "seed": 1}
    assert sweep.run_q_settings(constant).epsilon_final is None
    q_settings = sweep.run_q_settings(constant)
    for walk_steps in (None, 8):  # the learnt gait and the table's walked 80 actions, or 8
        run = constant if walk_steps is None else {**constant, "walk_steps": walk_steps}
        learnt = learning.learn_in_sim(
            "q", q_settings=q_settings, seed=1, evaluation_steps=walk_steps or 80
        )
        figures = sweep.execute(run)["figures"]
        assert figures["speed"] == learnt.walked.speed and learnt.walked.steps == (walk_steps or 80)
        assert figures["speed_ratio"] == learnt.speed_ratio


def test_the_sweep_benchmark_runs_and_compares_the_backends(tmp_path):
    # the spec's two Q-learning runs (its cheapest), on a cluster of one worker process
    spec = write_spec(tmp_path, "[[grid]]".join(SPEC.split("[[grid]]")[:2]))
    out = tmp_path / "bench_sweep.json"
    script = Path(__file__).resolve().parent.parent / "scripts" / "bench_sweep.py"
    argv = [str(script), str(spec), "--workers", "1", "--tasks", "50", "--json", str(out)]
    done = subprocess.run(
        [sys.executable, *argv],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    figures = json.loads(out.read_text())
    assert figures["runs"] == 2 and figures["rows_identical"] is True
    assert figures["overhead_per_task_s"] > 0 and "target <= 1.10" in done.stdout


@pytest.mark.parametrize(
    "option, says",
    [
        (["--dask", "nowhere"], "tcp://HOST:PORT"),
        (["--dask", "local:0"], "1 to 256 workers"),
        (["--dask", "tcp://127.0.0.1:9"], "no Dask scheduler answers"),
        (["--threads", "0"], "--threads must be 1 to 1024"),
    ],
)
def test_a_bad_backend_is_one_line_and_exit_code_2(tmp_path, capsys, monkeypatch, option, says):
    monkeypatch.setattr(cluster, "CONNECT_S", 1)
    spec_path = write_spec(tmp_path)
    assert cli.main(["sweep", str(spec_path), *option]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says in err, err
    assert not (tmp_path / "tiny.db").exists()  # refused before any database was made


def test_a_stage2_run_probes_its_chunk_of_states_against_the_statics(monkeypatch):
    import numpy as np

    from mjwalker.physics import stage2
    from mjwalker.physics.statics import StaticsTable

    legs = stage2.HEXAPOD_LEGS
    # a stand-in for the 12 s derivation: nothing falls, every state stands
    table = StaticsTable(
        0.01,
        np.ones(legs.n_states),
        np.ones((legs.n_states, legs.n_actions)),
        np.ones(legs.n_states, bool),
        np.zeros((legs.n_states, legs.n_actions), bool),
        legs.trans,
    )
    monkeypatch.setattr(sweep, "hexapod_statics", lambda: table)
    figures = sweep.execute({"learner": "stage2", "chunks": 2048, "chunk": 1000})["figures"]
    pairs = [(state, action) for state in (1000, 3048) for action in range(12)]
    direct = stage2.compare(stage2.probe(pairs, nthread=1, bodies=1), table)
    assert figures["pairs"] == 24 and figures == {name: direct[name] for name in figures}
