"""One source for the parameters (bcm.params): the dataclasses, their validation and the workflow's
config schema agree with the table, and the solver defaults of a crush and of a bare scene are
related as bcm.params states."""

import dataclasses
import math
from pathlib import Path

import jsonschema
import pytest
import yaml

from bcm.brazilian import CrushParams
from bcm.params import (CRUSH, CRUSH_SOLVER, CRUSH_SOLVER_FIELDS, MATERIAL, NOT_IN_CONFIG, SCENE_SOLVER, SOLVER,
                        SolverDefaults, crush_schema, field_kinds)
from bcm.scenes import InputError, Material, SolverSettings

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = yaml.safe_load((ROOT / "workflow/schemas/config.schema.yaml").read_text())


def _flow(v):
    """YAML flow style as the schema file writes it."""
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_flow(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(_flow(x) for x in v) + "]"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    return '"null"' if v == "null" else str(v)


def test_schema_crush_block_is_the_generated_one():
    want = crush_schema()
    block = "\n".join(f"      {k}: {_flow(v)}" for k, v in want["properties"].items())
    assert SCHEMA["$defs"]["crush"] == want, f"workflow/schemas/config.schema.yaml, $defs.crush.properties:\n{block}"


def _defs(node):
    return SCHEMA["$defs"][node["$ref"].rsplit("/", 1)[1]] if "$ref" in node else node


def _scalar_forms(node):
    """The schemas of the scalar values a property accepts (through $ref, oneOf and arrays)."""
    node = _defs(node)
    if "oneOf" in node:
        for alt in node["oneOf"]:
            yield from _scalar_forms(alt)
    elif node.get("type") == "array":
        yield from _scalar_forms(node["items"])
    elif node.get("type") != "null":
        yield node


def _crush_named_properties(node, path=""):
    """(path, name, schema) of every property named after a crush field, outside $defs.crush."""
    if isinstance(node, dict):
        for key, sub in (node.get("properties") or {}).items():
            if key in CRUSH:
                yield f"{path}.{key}", key, sub
        for key, sub in node.items():
            if path + "." + key != ".$defs.crush":
                yield from _crush_named_properties(sub, f"{path}.{key}")
    elif isinstance(node, list):
        for i, sub in enumerate(node):
            yield from _crush_named_properties(sub, f"{path}[{i}]")


def test_other_schema_properties_named_after_crush_fields_take_the_same_values():
    kinds = field_kinds(CrushParams)
    seen = set()
    for path, name, sub in _crush_named_properties(SCHEMA):
        for form in _scalar_forms(sub):
            assert form == CRUSH[name].json_schema(kinds[name][0]), path
        seen.add(name)
    assert {"bond_law", "platen_friction", "mu_s", "sigma_c"} <= seen  # readings, figs 5 and 6


def _overlay(base, over):
    """``over`` merged into ``base`` key by key, as Snakemake merges config files."""
    out = dict(base)
    for key, value in over.items():
        out[key] = _overlay(base[key], value) if isinstance(value, dict) and isinstance(base.get(key), dict) else value
    return out


def test_schema_is_valid_and_accepts_the_configs():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    config = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    jsonschema.validate(config, SCHEMA)
    jsonschema.validate(_overlay(config, yaml.safe_load((ROOT / "config/smoke.yaml").read_text())), SCHEMA)


def test_every_field_has_one_spec_and_shared_fields_share_it():
    assert set(CRUSH) == set(CrushParams.names())
    assert set(SOLVER) == {f.name for f in dataclasses.fields(SolverSettings)}
    assert set(MATERIAL) == {f.name for f in dataclasses.fields(Material)}
    for name in CRUSH_SOLVER_FIELDS:
        assert CRUSH[name] is SOLVER[name], name
    for name in MATERIAL:
        assert CRUSH[name] is MATERIAL[name], name
    assert set(NOT_IN_CONFIG) == set(CRUSH) - set(crush_schema()["properties"])


def _probe_values(spec, base):
    """Values at and just past each end of the range, or each choice and one more."""
    if base is bool:
        return [True, False, "yes", 1]
    if spec.choices is not None:
        return [*spec.choices, "bogus", None]
    vals = ["x", math.nan, True]
    for end, outward in ((spec.lo, -1), (spec.hi, +1)):
        if end is None:
            continue
        step = 1 if base is int else 1e-9 * max(1.0, abs(end))
        vals += [base(end), base(end) + outward * step, base(end) - outward * step]
    return vals


def _accepted_by_validate(cls, name, value):
    try:
        cls(**{name: value}).validate()
        return True
    except InputError as exc:
        assert name in str(exc)
        return False


def _accepted_by_schema(name, value):
    return jsonschema.Draft202012Validator(SCHEMA["$defs"]["crush"]).is_valid({name: value})


@pytest.mark.parametrize("name", [n for n in CRUSH if n not in NOT_IN_CONFIG])
def test_validate_and_schema_accept_the_same_crush_values(name):
    base, optional = field_kinds(CrushParams)[name]
    probes = _probe_values(CRUSH[name], base)
    for value in probes:
        if isinstance(value, float) and math.isnan(value):  # not JSON; validate rejects it
            assert not _accepted_by_validate(CrushParams, name, value)
            continue
        assert _accepted_by_validate(CrushParams, name, value) == _accepted_by_schema(name, value), (name, value)
    assert any(_accepted_by_validate(CrushParams, name, v) for v in probes)
    assert not all(_accepted_by_validate(CrushParams, name, v) for v in probes)


@pytest.mark.parametrize("name", list(SOLVER))
def test_solver_settings_validate_by_the_table(name):
    base, optional = field_kinds(SolverSettings)[name]
    spec = SOLVER[name]
    for value in _probe_values(spec, base):
        if value is None:
            want = optional
        elif base is bool:
            want = isinstance(value, bool)
        elif spec.choices is not None:
            want = value in spec.choices
        elif isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
            want = False
        elif base is int and not isinstance(value, int):
            want = False
        else:
            want = ((spec.lo is None or (value > spec.lo if spec.lo_open else value >= spec.lo))
                    and (spec.hi is None or value <= spec.hi))
        assert _accepted_by_validate(SolverSettings, name, value) == want, (name, value)


def test_crush_and_scene_solver_defaults_come_from_params():
    shared = [f.name for f in dataclasses.fields(SolverDefaults)]
    crush, scene = CrushParams(), SolverSettings()
    for name in shared:
        assert getattr(crush, name) == getattr(CRUSH_SOLVER, name), name
        assert getattr(scene, name) == getattr(SCENE_SOLVER, name), name
    differ = {n for n in shared if getattr(CRUSH_SOLVER, n) != getattr(SCENE_SOLVER, n)}
    assert differ == {"tol", "max_sweeps", "accel"}  # as bcm.params states, each for a measured reason
    assert CRUSH_SOLVER.tol < SCENE_SOLVER.tol and CRUSH_SOLVER.max_sweeps > SCENE_SOLVER.max_sweeps
    assert (CRUSH_SOLVER.accel, SCENE_SOLVER.accel) == ("nncg", "none")
    assert (crush.tol, crush.max_sweeps, crush.accel) == (1e-7, 400_000, "nncg")
    assert (scene.tol, scene.max_sweeps, scene.accel) == (1e-6, 10_000, "none")
    for f in dataclasses.fields(Material):
        assert getattr(crush, f.name) == f.default, f.name
