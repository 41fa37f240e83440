import csv

import numpy as np
import pytest

from mjsusp.rollout import RunSpec, simulate
from mjsusp.study.sweep import Store, _run_here, batches, grid, run_batch, run_key, run_sweep


def specs():
    return grid(["passive", "ride_quality_half"], [0.0, 18000.0], ["rough"], duration=3.0, mode="nonlinear")


def read(path):
    with open(path) as handle:
        return list(csv.DictReader(handle))


def test_sweep_writes_one_row_a_run_and_closes_each_energy_balance(tmp_path):
    rows = run_sweep(specs(), tmp_path, progress=False)
    table = read(tmp_path / "results.csv")
    assert len(rows) == len(table) == 4
    assert [(r["controller"], float(r["cargo"])) for r in table] == [
        ("passive", 0.0),
        ("passive", 18000.0),
        ("ride_quality_half", 0.0),
        ("ride_quality_half", 18000.0),
    ]
    hp = 550.0 * 0.3048 * 0.45359237 * 9.80665  # W: 550 ft·lbf/s
    losses = ["drag", "rolling_f", "rolling_r", "slip_f", "slip_r"]
    losses += ["damper_f", "damper_r", "tire_damper_f", "tire_damper_r"]
    stores = ("kinetic", "potential", "tire_springs", "bushings")
    for spec, row in zip(specs(), table):
        # each energy balance closes, rebuilt from the row's own ledger terms (docs/design.md, section 9.2)
        flags = ("energy_ledger_holds", "energy_ledger_violations")
        energy = {
            k.removeprefix("energy_"): float(v) for k, v in row.items() if k.startswith("energy_") and k not in flags
        }
        dissipated = sum(energy[name] for name in losses)
        supplied = energy["engine"] + energy["actuator_f"] + energy["actuator_r"]
        stored = sum(energy[f"{store}_end"] - energy[f"{store}_start"] for store in stores)
        assert (dissipated, supplied, stored) == pytest.approx(
            (energy["dissipated"], energy["supplied"], energy["stored_change"]), rel=1e-12
        )
        residual = (stored - (supplied - dissipated)) / energy["energy_scale"]
        assert residual == pytest.approx(energy["balance_residual"], rel=1e-9, abs=1e-15)
        assert abs(residual) < 0.01 and energy["energy_scale"] >= dissipated > 1e4
        # the row's energy indices are ∫(P/hp)² dt of the run's own trace, the run made again alone
        alone = simulate(spec, progress=False)
        for suffix in "fr":
            index = np.trapezoid((alone.column(f"act_power_{suffix}") / hp) ** 2, alone.column("t"))
            assert float(row[f"EI_{suffix.upper()}_hp2s"]) == pytest.approx(index, rel=1e-12, abs=0.0)
            if spec.controller == "passive":  # no actuator, no index
                assert float(row[f"EI_{suffix.upper()}_hp2s"]) == 0.0
            else:
                assert index > 10.0
        assert float(row["wk_rms_zddot_cg"]) > 0.0


def test_interrupted_sweep_resumes_with_only_the_missing_runs(tmp_path):
    grid_specs = specs()
    stored = []

    def interrupt(entry):
        stored.append(entry["key"])
        if len(stored) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(grid_specs, tmp_path / "a", progress=False, on_run=interrupt)
    store = Store(tmp_path / "a")
    assert sum(store.has(run_key(s)) for s in grid_specs) == 2
    computed = []
    run_sweep(grid_specs, tmp_path / "a", progress=False, on_run=lambda entry: computed.append(entry["key"]))
    assert sorted(computed) == sorted(set(run_key(s) for s in grid_specs) - set(stored))
    run_sweep(grid_specs, tmp_path / "b", progress=False)
    assert read(tmp_path / "a" / "results.csv") == read(tmp_path / "b" / "results.csv")
    again = []
    run_sweep(grid_specs, tmp_path / "a", progress=False, on_run=lambda entry: again.append(entry))
    assert again == []


@pytest.mark.slow
def test_dask_cluster_gives_identical_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    grid_specs = specs()
    local = run_sweep(grid_specs, tmp_path / "local", progress=False)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True
    ) as cluster:
        remote = run_sweep(grid_specs, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    assert remote == local
    assert read(tmp_path / "local" / "results.csv") == read(tmp_path / "dask" / "results.csv")


@pytest.mark.slow
def test_cli_sweep_and_bad_input(cli, tmp_path):
    result = cli(
        "sweep",
        "--controllers",
        "passive,ride_quality_quarter",
        "--cargo",
        "0,9000",
        "--road",
        "iso-C",
        "--speed",
        "20",
        "--duration",
        "2",
        "--out",
        str(tmp_path / "s"),
    )
    assert result.returncode == 0, result.stderr
    assert len(read(tmp_path / "s" / "results.csv")) == 4
    bad = cli(
        "sweep",
        "--controllers",
        "passive,comfy",
        "--cargo",
        "0",
        "--road",
        "rough",
        "--duration",
        "2",
        "--out",
        str(tmp_path / "t"),
    )
    assert bad.returncode == 2 and "comfy" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    bad = cli("sweep", "--controllers", "passive", "--cargo", "0,x", "--road", "rough", "--out", str(tmp_path / "t"))
    assert bad.returncode == 2 and "--cargo" in bad.stderr
    bad = cli(
        "sweep",
        "--controllers",
        "passive",
        "--cargo",
        "0",
        "--road",
        "rough",
        "--duration",
        "2",
        "--scheduler",
        "tcp://127.0.0.1:9",
        "--out",
        str(tmp_path / "t"),
    )
    assert bad.returncode == 2 and bad.stderr == "mjsusp: no dask scheduler answered at tcp://127.0.0.1:9 within 5 s\n"


def test_batches_are_even_within_their_bounds_and_hold_every_run_once():
    from mjsusp.study.sweep import BATCH_STEPS, batches

    long = grid(["passive"], [float(c) for c in range(200)], ["rough"], duration=180.0, mode="linear")
    short = grid(["passive"], [float(c) for c in range(70)], ["rough"], duration=8.0, mode="nonlinear")
    work = batches(long + short)
    assert [len(b) for b in work] == [25] * 8 + [35, 35]  # at most 27 of 180 000 steps; at most 64
    assert all(len(b) * b[0].nstep <= BATCH_STEPS for b in work)
    assert [spec for batch in work for spec in batch] == long + short
    assert [len(b) for b in batches(short, size=7)] == [7] * 10


def test_even_batches_keep_the_order_and_split_as_evenly_as_the_bound_allows():
    from mjsusp.rollout import even_batches

    assert even_batches(list(range(33)), 32) == [list(range(16)), list(range(16, 33))]
    assert [len(b) for b in even_batches(list(range(200)), 27)] == [25] * 8
    assert even_batches([1, 2, 3], 5) == [[1, 2, 3]] and even_batches([], 4) == []


def test_batches_run_here_are_kept_in_order_with_the_records_each_batch_gives_alone():
    """The helper thread prepares the next batch and makes the last one's records while a batch steps: the records,
    and their order, are those of each batch run on its own."""
    runs = [
        RunSpec(controller=c, cargo=m, road="iso-C", duration=0.3, mode=mode)
        for mode in ("linear", "nonlinear")
        for c, m in [("passive", 0.0), ("ride_quality_half", 9000.0), ("skyhook", 18000.0)]
    ]
    work = batches(runs, size=2)
    assert len(work) == 4
    kept: list[list[dict]] = []
    _run_here(work, kept.append)
    assert [[entry["key"] for entry in entries] for entries in kept] == [[run_key(s) for s in b] for b in work]
    for entries, batch in zip(kept, work):
        for entry, alone in zip(entries, run_batch(batch)):
            assert entry["row"] == alone["row"]
