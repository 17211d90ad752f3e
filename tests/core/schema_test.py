#!/usr/bin/python3
"""schema_test.py: the shipped JSON Schema accepts the valid models and rejects the invalid ones.

Run with Debian's /usr/bin/python3 (python3-jsonschema). Usage: schema_test.py SCHEMA MODELS_DIR [SHIPPED_MODELS_DIR...]
MODELS_DIR holds valid/ and invalid/; every SHIPPED_MODELS_DIR/*.json must be valid too.
"""
import glob
import json
import os
import sys

import jsonschema

schema_path, models_dir, shipped_dirs = sys.argv[1], sys.argv[2], sys.argv[3:]
with open(schema_path) as f:
    schema = json.load(f)
jsonschema.Draft202012Validator.check_schema(schema)
validator = jsonschema.Draft202012Validator(schema)

failures = []
valid = sorted(glob.glob(os.path.join(models_dir, "valid", "*.json")))
for shipped in shipped_dirs:
    valid += sorted(glob.glob(os.path.join(shipped, "*.json")))
invalid = sorted(glob.glob(os.path.join(models_dir, "invalid", "*.json")))
assert valid and invalid, "no test models found"
for path in valid:
    errors = list(validator.iter_errors(json.load(open(path))))
    if errors:
        failures.append(f"{path}: rejected: {errors[0].message}")
for path in invalid:
    if not list(validator.iter_errors(json.load(open(path)))):
        failures.append(f"{path}: accepted but should be rejected")
for line in failures:
    print(line)
print(f"{len(valid)} valid and {len(invalid)} invalid models checked, {len(failures)} failures")
sys.exit(1 if failures else 0)
