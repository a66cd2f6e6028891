"""The typed result records and their versioned JSON Schema (suwave_analysis/schemas/results.schema.json)."""

from __future__ import annotations

import math

import jsonschema
import pytest

from suwave_analysis.errors import SchemaError
from suwave_analysis.models.params import Parameter
from suwave_analysis.models.results import (SCHEMA_VERSION, block_entry, error_entry, param_block, parameter_entry,
                                            parameters_of, schema, with_schema)


def _doc() -> dict:
    tau = Parameter("tau", 0.1, "s", 1e-4, 5.0, source="paper").estimated(0.1008, 4e-4, (0.1, 0.1016))
    cv = Parameter("C_V", 50.0, "kg/m^3", 0.0, 1e4).estimated(1e4, math.nan, (math.nan, math.nan), at_bound=True)
    return with_schema({"tau_s": param_block(tau)},
                       [parameter_entry(tau, scope="stand_01.csv#0", key="tau_s", path="logs.[stand_01].tau_s"),
                        parameter_entry(cv, scope="campaign")],
                       [error_entry("rms_N", 0.04, "N", scope="stand_01.csv#0")])


def test_the_schema_is_valid_and_accepts_written_records() -> None:
    jsonschema.Draft202012Validator.check_schema(schema())
    doc = _doc()
    jsonschema.validate(doc, schema())
    assert doc["schema_version"] == SCHEMA_VERSION


def test_records_round_trip_typed() -> None:
    tau, cv = [sp.param for sp in parameters_of(_doc())]
    assert (tau.name, tau.value, tau.unit, tau.lower, tau.upper) == ("tau", 0.1008, "s", 1e-4, 5.0)
    assert tau.stderr == 4e-4 and tau.ci95 == (0.1, 0.1016) and not tau.at_bound
    assert cv.at_bound and math.isnan(cv.stderr) and cv.upper == 1e4  # NaN is written as null and read back


@pytest.mark.parametrize("breaks", [
    lambda d: d["records"]["parameters"][0].pop("unit"),              # a value without its unit
    lambda d: d["records"]["parameters"][0].update(value="0.1"),      # a value that is not a number
    lambda d: d["records"]["errors"][0].update(extra=1),              # an unknown field
    lambda d: d.update(schema_version=2),                             # another version
])
def test_the_schema_rejects_broken_records(breaks) -> None:
    doc = _doc()
    breaks(doc)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, schema())


def test_another_version_is_refused_by_the_readers() -> None:
    doc = _doc()
    doc["schema_version"] = 0
    with pytest.raises(SchemaError, match="schema_version"):
        parameters_of(doc, "old.json")
    with pytest.raises(SchemaError, match="schema_version"):
        parameters_of({"C_V": {"value": 50.0}}, "old.json")  # a document from before the records


def test_block_entry_reads_a_comparison_block() -> None:
    e = block_entry("t_cmd", {"value": 0.5, "unit": "s", "stderr": None, "bounds": [0.4, math.inf],
                              "at_bound": "lower", "free": True, "label": "fitted from 0.5 (sidecar)"},
                    scope="stand_01", path="trials.[stand_01].nuisance.t_cmd")
    assert (e["unit"], e["lower"], e["upper"], e["at_bound"], e["vary"]) == ("s", 0.4, None, True, True)
    jsonschema.validate(with_schema({}, [e]), schema())
