"""specs/schema.json against the spec reader (qsc-synth check) and the shipped specs.

Usage: schema_test.py QSC_SYNTH SOURCE_DIR. Checks that
- the schema is a valid JSON Schema 2020-12 document with an $id;
- every shipped spec (specs/, specs/bench/, examples/) is valid under it, and the reader accepts it;
- every broken spec is refused by the reader, and by the schema too unless it is listed below
  with the reason the schema cannot see it;
- at every object of a spec the reader's keys (from its "unknown key (allowed here: ...)"
  message) are the schema's, and the limits both state (memory, objectives) agree.
"""
import copy
import json
import pathlib
import re
import subprocess
import sys
import tempfile

import jsonschema

QSC_SYNTH = sys.argv[1]
SOURCE = pathlib.Path(sys.argv[2])
SCHEMA = json.loads((SOURCE / "specs" / "schema.json").read_text())
failures = []


def fail(message):
    failures.append(message)
    print("FAILED:", message)


# Broken specs whose fault is beyond a schema: arithmetic between values, dimensions, grid
# geometry, or JSON that Python's parser reads differently from qsc's.
SCHEMA_BLIND = {
    "B_wrong_rows.json": "the number of rows of B must equal that of A",
    "H_outside_K.json": "box inclusion",
    "J_outside_K.json": "box inclusion",
    "alphabet_too_large.json": "the alphabet's size follows from step, lower and upper",
    "deep_nesting.json": "a nesting limit (Python's parser gives up first)",
    "dimension_too_large.json": "the dimension is the length of A",
    "disturbance_inverted.json": "lower <= upper",
    "duplicate_key.json": "Python's parser keeps the last of two equal keys",
    "empty_H.json": "cells inside a box",
    "empty_K.json": "cells inside a box",
    "empty_alphabet_uniform.json": "multiples of a step inside a range",
    "grid_too_large.json": "the number of cells",
    "index_overflow.json": "cell indices",
    "input_wrong_length.json": "lengths that must equal m",
    "lower_above_upper.json": "lower <= upper",
    "magnitude_too_large.json": "the magnitude of a decimal text",
    "malformed_json.json": "not JSON at all",
    "negative_hypercube.json": "the sign of a decimal text",
    "negative_input_step.json": "the sign of a decimal text",
    "non_square_A.json": "A must be square",
    "number_out_of_range.json": "Python reads 1e999 as infinity, a number",
    "offset_wrong_length.json": "lengths that must equal n",
    "ragged_A.json": "rows of equal length",
    "zero_output_step.json": "the sign of a decimal text",
}


def check(spec_path):
    """Exit code and standard error of qsc-synth check."""
    r = subprocess.run([QSC_SYNTH, "check", str(spec_path)], capture_output=True, text=True)
    return r.returncode, r.stderr


def check_object(spec):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(spec, f)
    try:
        return check(f.name)
    finally:
        pathlib.Path(f.name).unlink()


def load_json(path):
    try:
        return json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError, RecursionError):
        return None


jsonschema.Draft202012Validator.check_schema(SCHEMA)
validator = jsonschema.Draft202012Validator(SCHEMA)
if not SCHEMA.get("$id"):
    fail("specs/schema.json has no $id")
if SCHEMA.get("$schema") != "https://json-schema.org/draft/2020-12/schema":
    fail("specs/schema.json does not declare JSON Schema 2020-12")

# Shipped specs: every JSON file in specs/ and examples/ that carries the key "qsc".
shipped = sorted(p for p in list((SOURCE / "specs").rglob("*.json")) + list((SOURCE / "examples").rglob("*.json"))
                 if "broken" not in p.parts and p.name != "schema.json")
specs = [p for p in shipped if isinstance(load_json(p), dict) and "qsc" in load_json(p)]
if len(specs) < 10:
    fail(f"only {len(specs)} shipped specs found")
for p in specs:
    errors = sorted(validator.iter_errors(load_json(p)), key=lambda e: list(e.path))
    for e in errors:
        fail(f"{p.relative_to(SOURCE)}: schema: {'/'.join(map(str, e.path))}: {e.message}")
    code, err = check(p)
    if code != 0:
        fail(f"{p.relative_to(SOURCE)}: qsc-synth check exits {code}: {err.strip()}")

broken = sorted((SOURCE / "specs" / "broken").glob("*.json"))
broken = [p for p in broken if p.name != "expected.json"]
caught = 0
for p in broken:
    code, err = check(p)
    if code != 65:
        fail(f"{p.name}: qsc-synth check exits {code}, not 65")
    spec = load_json(p)
    valid = spec is not None and validator.is_valid(spec)
    if p.name in SCHEMA_BLIND:
        if spec is not None and not valid:
            fail(f"{p.name}: listed as beyond the schema ({SCHEMA_BLIND[p.name]}), but the schema refuses it")
    elif spec is None or valid:
        fail(f"{p.name}: the reader refuses it ({err.strip()}) but the schema accepts it")
    else:
        caught += 1
for name in SCHEMA_BLIND:
    if not (SOURCE / "specs" / "broken" / name).exists():
        fail(f"{name}: listed as beyond the schema but not in specs/broken")
print(f"{len(specs)} shipped specs valid; {caught} of {len(broken)} broken specs caught by the schema")


def resolve(node):
    while "$ref" in node:
        node = SCHEMA["$defs"][node["$ref"].removeprefix("#/$defs/")]
    return node


def schema_key_sets(path):
    """The key sets the schema allows for the object at `path`: one per alternative of a oneOf
    that names properties, and their union (the reader lists the union while the form is open)."""
    nodes = [SCHEMA]
    for key in path:
        nodes = [alternative["properties"][key] for node in nodes for alternative in alternatives(node)
                 if key in alternative.get("properties", {})]
    sets = []
    for node in nodes:
        for alternative in alternatives(node):
            if "properties" not in alternative:
                continue  # a constraint such as {"required": [...]}, the keys are elsewhere
            if alternative.get("additionalProperties", True) is not False:
                fail(f"schema at {'.'.join(path) or '$'}: allows any key")
            sets.append(set(alternative["properties"]))
    return sets + [set().union(*sets)]


def alternatives(node):
    node = resolve(node)
    return [node] + [resolve(a) for a in node.get("oneOf", [])]


# A spec with every object the format has, both box forms and both alphabets' first.
probe = {
    "qsc": 1, "name": "probe",
    "system": {"A": [[1]], "B": [[1]], "disturbance": {"lower": [0], "upper": [0]}},
    "input": {"uniform": {"step": [1], "lower": [-1], "upper": [1]}},
    "output": {"step": [1], "offset": [0]},
    "sets": {"K": {"lower": [-5], "upper": [5]}, "H": {"hypercube": 1}, "J": {"hypercube": 2}},
    "synthesis": {"objective": "invariance", "memory": 1},
}
if not validator.is_valid(probe) or check_object(probe)[0] != 0:
    fail("the probe spec is not valid for both")
objects = [(), ("system",), ("system", "disturbance"), ("input",), ("input", "uniform"), ("output",), ("sets",),
           ("sets", "K"), ("sets", "H"), ("synthesis",)]
allowed = re.compile(r"unknown key \(allowed here: ([^)]*)\)")
for path in objects:
    spec = copy.deepcopy(probe)
    target = spec
    for key in path:
        target = target[key]
    target["zz_not_a_key"] = 0
    code, err = check_object(spec)
    m = allowed.search(err)
    where = "$" + "".join("." + k for k in path)
    if code != 65 or not m:
        fail(f"{where}: an unknown key gives exit {code}: {err.strip()}")
        continue
    reader = set(m.group(1).split(", "))
    schema = schema_key_sets(path)
    if reader not in schema:
        fail(f"{where}: the reader's keys {sorted(reader)} are none of the schema's {[sorted(k) for k in schema]}")
    if validator.is_valid(spec):
        fail(f"{where}: the schema accepts an unknown key")
print(f"{len(objects)} objects probed for their keys")

# Limits both state.
spec = copy.deepcopy(probe)
spec["synthesis"]["memory"] = 1000
m = re.search(r"expected an integer from 1 to (\d+)", check_object(spec)[1])
synthesis = SCHEMA["properties"]["synthesis"]["properties"]
if not m or int(m.group(1)) != synthesis["memory"]["maximum"] or synthesis["memory"]["minimum"] != 1:
    fail(f"memory: the reader's range and the schema's [{synthesis['memory']}] differ")
spec["synthesis"] = {"objective": "no such objective"}
m = re.search(r"expected one of (.*)$", check_object(spec)[1].strip())
if not m or set(re.findall(r'"([^"]+)"', m.group(1))) != set(synthesis["objective"]["enum"]):
    fail("objective: the reader's choices and the schema's enum differ")

if failures:
    print(f"{len(failures)} failures")
    sys.exit(1)
print("the schema and the reader agree")
