"""Read-back of a railimpact results folder by the usual Python readers.

Run through `cargo test --test store` (tests/store.rs), which writes a study folder
(four jobs: one failed, swept extra columns) and the values it wrote as JSON, then runs
this file with:

  RAILIMPACT_RESULTS_DIR   the results folder (runs/force/spectra.parquet, manifest.json)
  RAILIMPACT_EXPECTED      the JSON of expected values
  RAILIMPACT_RESULTS_SCHEMA  schemas/results.schema.json (the documented columns)

Checks, with pyarrow, polars, pandas and DuckDB: column names and order, types and
nullability as documented, units in the field metadata, and values equal to the JSON
(floats exactly: both sides are the shortest round-trip decimal of the same f64).
"""

import json
import math
import os
from datetime import datetime
from pathlib import Path

import pytest

if "RAILIMPACT_RESULTS_DIR" not in os.environ:
    pytest.skip(
        "run through `cargo test --test store` (sets RAILIMPACT_RESULTS_DIR)",
        allow_module_level=True,
    )

import duckdb
import pandas as pd
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq

RESULTS = Path(os.environ["RAILIMPACT_RESULTS_DIR"])
EXPECTED = json.loads(Path(os.environ["RAILIMPACT_EXPECTED"]).read_text())
SCHEMA_FILE = os.environ.get(
    "RAILIMPACT_RESULTS_SCHEMA", Path(__file__).parents[2] / "schemas/results.schema.json"
)
SCHEMA = json.loads(Path(SCHEMA_FILE).read_text())
TABLES = ["runs", "force", "spectra", "passby", "passby_history"]

ARROW = {"utf8": pa.string(), "float64": pa.float64(), "bool": pa.bool_(), "int64": pa.int64()}
POLARS = {"utf8": pl.String, "float64": pl.Float64, "bool": pl.Boolean, "int64": pl.Int64}
DUCKDB = {"utf8": "VARCHAR", "float64": "DOUBLE", "bool": "BOOLEAN", "int64": "BIGINT"}


def columns(table):
    """Documented (name, type, nullable, unit) of a table, extra columns of runs included."""
    documented = SCHEMA["tables"][f"{table}.parquet"]["columns"]
    cols = [(c["name"], c["type"], c["nullable"], c["unit"]) for c in documented]
    if table == "runs":
        cols += [(c["name"], c["type"], True, None) for c in EXPECTED["extra_columns"]]
    return cols


def expected_records(table):
    """Expected rows as a list of dicts, in file order."""
    if table == "force":
        f = EXPECTED["force"]
        return [dict(zip(f, row)) for row in zip(*f.values())]
    return EXPECTED[table]


def path(table):
    return RESULTS / f"{table}.parquet"


@pytest.mark.parametrize("table", TABLES)
def test_pyarrow_schema_is_the_documented_one(table):
    schema = pq.read_schema(path(table))
    assert schema.names == [c[0] for c in columns(table)]
    for name, kind, nullable, unit in columns(table):
        field = schema.field(name)
        assert field.type == ARROW[kind], name
        assert field.nullable == nullable, name
        got_unit = (field.metadata or {}).get(b"unit")
        assert got_unit == (unit.encode() if unit else None), name


@pytest.mark.parametrize("table", TABLES)
def test_pyarrow_values(table):
    assert pq.read_table(path(table)).to_pylist() == expected_records(table)


def test_force_has_one_row_group_per_ok_job():
    meta = pq.ParquetFile(path("force")).metadata
    ok = [r["job_id"] for r in EXPECTED["runs"] if r["status"] == "ok"]
    assert meta.num_row_groups == len(ok)
    for i, job in enumerate(ok):
        stats = meta.row_group(i).column(0).statistics
        assert stats.min == stats.max == job


@pytest.mark.parametrize("table", ["passby", "passby_history"])
def test_passby_tables_have_one_row_group_per_job_with_a_pass_by(table):
    meta = pq.ParquetFile(path(table)).metadata
    jobs = list(dict.fromkeys(r["job_id"] for r in EXPECTED[table]))
    assert meta.num_row_groups == len(jobs)
    for i, job in enumerate(jobs):
        stats = meta.row_group(i).column(0).statistics
        assert stats.min == stats.max == job


def test_duckdb_passby_row_is_the_maximum_of_its_impacts(in_results):
    rows = duckdb.sql(
        """
        SELECT t.job_id, t.laf_max_dba, max(i.laf_max_dba), count(i.impact_index)
        FROM 'passby.parquet' t JOIN 'passby.parquet' i USING (job_id)
        WHERE t.impact_index IS NULL AND i.impact_index IS NOT NULL
        GROUP BY ALL ORDER BY t.job_id
        """
    ).fetchall()
    want = EXPECTED["passby"]
    jobs = sorted({r["job_id"] for r in want})
    assert [r[0] for r in rows] == jobs
    for job, total, impacts_max, n in rows:
        assert total >= impacts_max
        assert n == sum(1 for r in want if r["job_id"] == job and r["impact_index"] is not None)


@pytest.mark.parametrize("table", TABLES)
def test_polars(table):
    df = pl.read_parquet(path(table))
    assert df.columns == [c[0] for c in columns(table)]
    for name, kind, _, _ in columns(table):
        assert df.schema[name] == POLARS[kind], name
    assert df.to_dicts() == expected_records(table)


def _same(a, b):
    if b is None:
        return a is None or a is pd.NA or (isinstance(a, float) and math.isnan(a))
    return a == b


@pytest.mark.parametrize("table", TABLES)
def test_pandas(table):
    want = expected_records(table)
    typed = pd.read_parquet(path(table), dtype_backend="pyarrow")
    assert list(typed.columns) == [c[0] for c in columns(table)]
    for name, kind, _, _ in columns(table):
        assert typed.dtypes[name] == pd.ArrowDtype(ARROW[kind]), name
    plain = pd.read_parquet(path(table))  # numpy dtypes: nulls become NaN / None
    assert len(plain) == len(want)
    for frame in (typed, plain):
        for got, exp in zip(frame.to_dict("records"), want):
            for k, v in exp.items():
                assert _same(got[k], v), (k, got[k], v)
    for name, kind, nullable, _ in columns(table):
        if kind == "float64":
            assert plain.dtypes[name] == "float64", name


@pytest.fixture
def in_results(monkeypatch):
    monkeypatch.chdir(RESULTS)


@pytest.mark.parametrize("table", TABLES)
def test_duckdb_types_and_rows(table, in_results):
    described = duckdb.sql(f"DESCRIBE SELECT * FROM '{table}.parquet'").fetchall()
    assert [(r[0], r[1]) for r in described] == [(c[0], DUCKDB[c[1]]) for c in columns(table)]
    rows = duckdb.sql(f"SELECT * FROM '{table}.parquet'").fetchall()
    names = [c[0] for c in columns(table)]
    assert [dict(zip(names, r)) for r in rows] == expected_records(table)


def test_duckdb_join_peak_is_max_of_force(in_results):
    rows = duckdb.sql(
        """
        SELECT r.job_id, r.peak_force_n, max(f.force_n) AS fmax, count(*) AS steps
        FROM 'runs.parquet' r JOIN 'force.parquet' f USING (job_id)
        WHERE r.status = 'ok'
        GROUP BY ALL ORDER BY r.job_id
        """
    ).fetchall()
    ok = sorted(r["job_id"] for r in EXPECTED["runs"] if r["status"] == "ok")
    assert [r[0] for r in rows] == ok
    steps = {j: EXPECTED["force"]["job_id"].count(j) for j in ok}
    for job, peak, fmax, n in rows:
        assert peak == fmax
        assert n == steps[job]
    failed = duckdb.sql(
        "SELECT job_id, error, peak_force_n FROM 'runs.parquet' WHERE status = 'failed'"
    ).fetchall()
    want = [(r["job_id"], None) for r in EXPECTED["runs"] if r["status"] == "failed"]
    assert [(r[0], r[2]) for r in failed] == want
    assert all(r[1] for r in failed), "failed jobs carry their error text"


def test_manifest():
    m = json.loads((RESULTS / "manifest.json").read_text())
    keys = {"study", "model_version", "start_time", "end_time", "jobs", "cache", "threads"}
    assert set(m) == keys
    want = EXPECTED["manifest"]
    assert m["study"] == want["study"]
    assert m["start_time"] == want["start_time"]
    assert m["jobs"] == want["jobs"]
    assert set(m["cache"]) == {"hits", "misses", "bytes"}
    start = datetime.fromisoformat(m["start_time"].replace("Z", "+00:00"))
    end = datetime.fromisoformat(m["end_time"].replace("Z", "+00:00"))
    assert (end - start).total_seconds() == 90
