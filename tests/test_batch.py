"""shapedesign.batch.run on a real Dask cluster: the same rows as in-process, failures as
status rows, and runs that resume from their Parquet store without designing twice."""

from __future__ import annotations

import functools

import numpy as np
import pytest

pd = pytest.importorskip("pandas")
pytest.importorskip("distributed")
pq = pytest.importorskip("pyarrow.parquet")

import shapedesign as sd  # noqa: E402
from shapedesign.batch import ERROR, INVALID, ROW_COLUMNS, engine, plugin, rows, run, spec_key  # noqa: E402

TIMING = ["solve_time", "wall_time", "cpu_time"]


def band(f, width=0.2, tolerance=0.05, **extra):
    mode = {"frequency": {"min": f * (1 - width / 2), "max": f * (1 + width / 2)}}
    return sd.ShaperSpec(modes=[{**mode, "tolerance": tolerance}], **extra)


# Good designs, one infeasible, one that does not validate and one the designer refuses.
GOOD = [band(f) for f in (0.5, 1.0, 2.0, 4.0, 8.0)] + [band(1.0, width=0.6, tolerance=0.02)]
INFEASIBLE = sd.ShaperSpec(
    objective="min-vibration",
    max_duration=0.2,
    modes=[{"frequency": {"min": 0.5, "max": 1.5}, "tolerance": 0.01}],
)
NOT_A_SPEC = {"modes": [{"frequency": -1.0, "tolerance": 0.05}]}
REFUSED = {  # valid, but convolved applies to min-duration only: design() raises
    "multimode": "convolved",
    "objective": "min-vibration",
    "max_duration": 1.0,
    "modes": [{"frequency": 1.0, "tolerance": 0.05}, {"frequency": 3.0, "tolerance": 0.05}],
}
SPECS = [*GOOD[:3], INFEASIBLE, NOT_A_SPEC, *GOOD[3:], REFUSED]


def same_rows(a, b):
    pd.testing.assert_frame_equal(
        a.drop(columns=TIMING).reset_index(drop=True), b.drop(columns=TIMING).reset_index(drop=True)
    )


@pytest.fixture(scope="module")
def in_process():
    return run(SPECS, workers=0)


def test_rows_follow_specs_with_their_status(in_process):
    table = in_process
    assert list(table.columns) == list(ROW_COLUMNS)
    assert len(table) == len(SPECS) and table.attrs["engine"] == "in-process"
    assert table["status"].tolist() == [
        "optimal",
        "optimal",
        "optimal",
        "infeasible",
        INVALID,
        "optimal",
        "optimal",
        "optimal",
        ERROR,
    ]
    assert table["success"].tolist() == [s == "optimal" for s in table["status"]]
    assert "modes.0.frequency" in table.loc[4, "error"] and "specs[4]" in table.loc[4, "error"]
    assert "convolved" in table.loc[8, "error"] and table.loc[8, "shaper"] is None
    # Each good row is the design itself: same shaper and numbers as sd.design.
    for i in (0, 5):
        result = sd.design(SPECS[i])
        shaper = sd.Shaper.from_dict(table.loc[i, "shaper"])
        np.testing.assert_allclose(shaper.times, result.shaper.times, rtol=1e-9, atol=1e-12)
        assert table.loc[i, "n_impulses"] == result.shaper.n_impulses
        assert table.loc[i, "duration"] == pytest.approx(result.shaper.duration, rel=1e-9)
        assert table.loc[i, "worst_vibration"] <= 0.05 * (1 + 1e-6)
    # The designs scale: a band at twice the frequency gives half the duration.
    assert table.loc[2, "duration"] == pytest.approx(table.loc[1, "duration"] / 2, rel=1e-6)
    assert table.loc[3, "shaper"] is not None and not table.loc[3, "passed"]


def test_cluster_rows_equal_in_process_rows(dask_client, in_process):
    table = run(SPECS, client=dask_client, chunk_size=2)
    assert table.attrs["engine"] == dask_client.scheduler.address
    same_rows(table, in_process)
    # A scheduler address works the same as a client.
    again = run(SPECS[:3], client=dask_client.scheduler.address)
    same_rows(again, in_process.iloc[:3])


def test_workers_are_warmed_up_once(dask_client):
    run(GOOD[:2], client=dask_client)
    plugins = dask_client.run(lambda dask_worker: list(dask_worker.plugins))
    assert all(plugin.WarmUp.name in names for names in plugins.values())
    assert set(dask_client.run(lambda: __import__("os").environ["OMP_NUM_THREADS"]).values()) == {
        "1"
    }


def test_a_task_that_dies_becomes_error_rows(dask_client):
    # int(list) raises on the worker: the chunk's rows come back as errors, none is lost.
    results = {}

    def done(chunk, rows):
        results.update(zip(chunk, rows, strict=True))

    def failed(chunk, exc):
        return [f"lost: {type(exc).__name__}"] * len(chunk)

    engine.execute(list("abcde"), int, done, failed, client=dask_client, chunk_size=2)
    assert results == dict.fromkeys("abcde", "lost: TypeError")


def test_duplicate_specs_are_designed_once(in_process):
    table = run([GOOD[0], GOOD[0].model_dump(mode="json"), GOOD[1]], workers=0)
    assert table.attrs["designed"] == 2
    same_rows(table.iloc[:1], table.iloc[1:2])
    assert spec_key({"a": 1, "b": [1, 2]}) == spec_key({"b": [1, 2], "a": 1})


def test_params_come_first_and_bad_arguments_are_named():
    table = run(GOOD[:2], workers=0, params=[{"f": 0.5}, {"f": 1.0}])
    assert list(table.columns)[:2] == ["f", "key"] and table["f"].tolist() == [0.5, 1.0]
    with pytest.raises(TypeError, match=r"specs\[1\] must be a ShaperSpec or a dict"):
        run([GOOD[0], 3.0])
    with pytest.raises(ValueError, match="params must have one entry per spec"):
        run(GOOD[:2], params=[{}])
    with pytest.raises(ValueError, match="workers must be an integer >= 0"):
        run(GOOD[:1], workers=-1)
    with pytest.raises(ValueError, match="chunk_size must be an integer >= 1"):
        run(GOOD[:1], workers=0, chunk_size=0)


def test_small_batches_stay_in_process():
    table = run(GOOD[:3])  # no client, no worker count: a few cheap designs
    assert table.attrs["engine"] == "in-process" and table["success"].all()


def test_local_cluster_of_two_workers(in_process):
    table = run(SPECS, workers=2)
    assert table.attrs["engine"] == "local-cluster"
    same_rows(table, in_process)


def test_parquet_table_reads_back_with_an_independent_reader(tmp_path, in_process):
    path = tmp_path / "table.parquet"
    table = run(SPECS, workers=0, out=path, params=[{"i": i} for i in range(len(SPECS))])
    assert path.is_file() and not (tmp_path / "table.parquet.parts").exists()
    back = pd.read_parquet(path)
    assert back["i"].tolist() == list(range(len(SPECS)))
    assert back["status"].tolist() == table["status"].tolist()
    np.testing.assert_array_equal(back["duration"].to_numpy(), table["duration"].to_numpy())
    np.testing.assert_array_equal(back.loc[0, "shaper"]["times"], table.loc[0, "shaper"]["times"])
    same_rows(sd.batch.read_table(path).drop(columns="i"), in_process)


def test_interrupted_run_resumes_and_skips_finished_rows(
    tmp_path, monkeypatch, dask_client, in_process
):
    path = tmp_path / "table.parquet"
    calls = []

    def interrupting(key, data, label=None, insensitivity=False):
        if len(calls) == 4:
            raise KeyboardInterrupt
        calls.append(key)
        return design_row(key, data, label, insensitivity)

    design_row = rows.design_row
    monkeypatch.setattr(rows, "design_row", interrupting)
    with pytest.raises(KeyboardInterrupt):
        run(SPECS, workers=0, out=path, chunk_size=1)
    monkeypatch.undo()
    parts = sorted((tmp_path / "table.parquet.parts").glob("part-*.parquet"))
    assert len(parts) == 4 and not path.exists()  # four whole parts, no table, no temp file
    assert not [p for p in tmp_path.rglob(".*")]
    # The resumed run (on the cluster) designs only the five rows that are missing.
    table = run(SPECS, client=dask_client, out=path)
    assert table.attrs["designed"] == len(SPECS) - 4
    same_rows(table, in_process)
    assert path.is_file() and not (tmp_path / "table.parquet.parts").exists()
    # A finished table is a store too: nothing left to design; resume=False designs all.
    assert run(SPECS, workers=0, out=path, retry=()).attrs["designed"] == 0
    assert run(SPECS[:2], workers=0, out=path, resume=False).attrs["designed"] == 2
    assert len(pd.read_parquet(path)) == 2


def test_error_rows_are_retried_on_resume(tmp_path):
    path = tmp_path / "t.parquet"
    run([GOOD[0], REFUSED], workers=0, out=path)
    assert run([GOOD[0], REFUSED], workers=0, out=path).attrs["designed"] == 1  # the error
    assert run([GOOD[0], REFUSED], workers=0, out=path, retry=()).attrs["designed"] == 0


def test_chunks_cover_the_items_in_order():
    items = list(range(23))
    for threads, size in ((1, None), (2, None), (3, 5), (8, None)):
        chunks = engine.chunked(items, threads, size)
        assert [x for c in chunks for x in c] == items
        if size is None:
            assert len(chunks) <= threads * engine.CHUNKS_PER_THREAD


def test_design_chunk_is_plain_data():
    (row,) = rows.design_chunk([(spec_key({}), GOOD[0].model_dump(mode="json"), None)], True)
    assert set(row) == set(ROW_COLUMNS)
    assert row["insensitivity"] == pytest.approx(0.2, rel=0.05)
    assert isinstance(row["shaper"]["times"], list)
    functools.reduce(lambda a, b: a, [row])  # picklable data only: no numpy scalars
    assert all(type(v) in (str, bool, int, float, dict, type(None)) for v in row.values())


def test_a_busy_machine_keeps_the_batch_in_process(monkeypatch):
    # The first item waits instead of computing (a core taken by other work looks the same
    # from here: little CPU time per wall second), so however long the batch, no cluster.
    import time

    monkeypatch.setattr(engine, "machine_cores", lambda: 2)

    def work(chunk):
        if 0 in chunk:
            time.sleep(0.2)
        return [x * 2 for x in chunk]

    results = {}

    def done(chunk, rows):
        results.update(zip(chunk, rows, strict=True))

    rest = engine._probe(list(range(100)), work, done, None)
    assert rest is None and results == {x: 2 * x for x in range(100)}
