"""The report and the catalogue read the typed result records (no search for value-shaped mappings)."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from suwave_analysis.models.params import Parameter
from suwave_analysis.models.results import error_entry, param_block, parameter_entry, with_schema
from suwave_analysis.report import catalogue
from suwave_analysis.report.summary import TABLE_COLUMNS, param_rows, parameter_table


def _result() -> dict:
    tau = Parameter("tau", 0.1, "s", 1e-4, 5.0).estimated(0.1002, 7e-5, (0.1001, 0.1003))
    t_ss = Parameter("T_ss", 8.5, "N", 0.0, 100.0).estimated(100.0, math.nan, (math.nan, math.nan), at_bound=True)
    pooled = Parameter("tau", 0.1, "s", 1e-4, 5.0).estimated(0.1, 5e-5, (0.0999, 0.1001))
    doc = {"logs": [{"file": "stand_01.csv", "tau_s": param_block(tau),
                     "decoy": {"value": 3.0, "stderr": 0.1}}],  # value-shaped but not a record: not read
           "pooled": {"tau_s": param_block(pooled)}}
    return with_schema(doc, [parameter_entry(tau, scope="stand_01.csv#0", key="tau_s", path="logs.[stand_01].tau_s"),
                             parameter_entry(t_ss, scope="stand_01.csv#0", key="T_ss_N", path="logs.[stand_01].T_ss_N"),
                             parameter_entry(pooled, scope="pooled", key="tau_s", path="pooled.tau_s")],
                       [error_entry("rms_N", 0.04, "N", scope="stand_01.csv#0", path="logs.[stand_01].rms_N")])


def test_parameter_table_rows_carry_unit_interval_bound_and_source() -> None:
    rows = parameter_table(_result())
    assert [set(r) for r in rows] == [set(TABLE_COLUMNS)] * 3
    tau, t_ss, pooled = rows
    assert (tau["parameter"], tau["where"], tau["unit"], tau["ci95_lo"], tau["at_bound"]) == \
        ("tau_s", "stand_01.csv#0", "s", 0.1001, False)
    assert t_ss["at_bound"] and t_ss["stderr"] is None and t_ss["ci95_lo"] is None  # NaN is no number
    assert [r["where"] for r in parameter_table(_result(), exclude=("logs",))] == ["pooled"]
    assert parameter_table({"value": 1.0}) == []  # a result without records has no parameters


def test_param_rows_are_the_records_and_nothing_else() -> None:
    out = {"kind": "thrust", "step": "fit", "scope": "trial", "trials": ["stand_01"], "result": _result()}
    rows = param_rows(out)
    assert [(r["param"], r["quantity"], r["unit"]) for r in rows] == [
        ("tau_s", "parameter", "s"), ("T_ss_N", "parameter", "N"), ("tau_s", "parameter", "s"), ("rms_N", "error", "N")]
    assert not any(r["param"] == "decoy" for r in rows)


def test_a_catalogue_part_from_before_the_unit_column_still_reads(tmp_path: Path) -> None:
    root = tmp_path / "cat.parquet"
    root.mkdir()
    old = pa.schema([f for f in catalogue.SCHEMA if f.name not in ("unit", "at_bound", "source")])
    row = {f.name: [None] for f in old} | {"run_id": ["r0"], "param": ["C_V"], "value": [49.0],
                                           "date_utc": [pd.Timestamp("2026-01-01", tz="UTC")]}
    pq.write_table(pa.table(row, schema=old), root / "part-r0.parquet")
    new = pd.DataFrame([{"kind": "impact", "step": "fit", "scope": "pooled", "campaign": "c", "trial": "",
                         "file": "", "param": "C_V", "path": "C_V", "quantity": "parameter", "value": 50.0,
                         "unit": "kg/m^3", "stderr": 0.4, "ci95_lo": 49.2, "ci95_hi": 50.8, "at_bound": False,
                         "source": "least-squares fit"}])
    catalogue.append(root, new, run_id="r1", pipeline="p", date=pd.Timestamp("2026-02-01", tz="UTC"))
    h = catalogue.history(root, "C_V", step="any")
    assert list(h["value"]) == [49.0, 50.0] and h["unit"].iloc[1] == "kg/m^3" and pd.isna(h["unit"].iloc[0])
