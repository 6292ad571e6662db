#!/usr/bin/env python3
"""Validates JSON files against a JSON Schema (draft 2020-12, 2019-09, 7, 6 or 4, from "$schema").

Usage: check_schema.py [--expect-invalid] SCHEMA FILE...

Prints one line per failure, "FILE: POINTER: MESSAGE" (POINTER is a JSON pointer, empty for the
whole document), and exits 1 when any file fails, 0 when all pass, 2 on a usage error or an
invalid schema. The files are read strictly: duplicate keys and the non-JSON constants NaN and
Infinity are failures, as in toolframe's own reader.

With --expect-invalid the sense is inverted, for negative tests: every FILE must fail (to parse or
to validate); a file that passes is reported and the exit code is 1.
"""

import argparse
import json
import sys

try:
    import jsonschema
except ImportError:  # pragma: no cover - depends on the machine
    print("check_schema.py: python3-jsonschema is not installed", file=sys.stderr)
    sys.exit(2)


class InputFailure(Exception):
    """A file that cannot be read as strict JSON."""


def _reject_constant(name):
    raise ValueError(f"non-JSON constant {name}")


def _no_duplicates(pairs):
    result = {}
    for key, value in pairs:
        if key in result:
            raise ValueError(f'duplicate key "{key}" in an object')
        result[key] = value
    return result


def load_strict(path):
    try:
        with open(path, "rb") as f:
            text = f.read().decode("utf-8")
        return json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_reject_constant)
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise InputFailure(str(e).replace("\n", " ")) from e


def pointer(path_parts):
    out = ""
    for part in path_parts:
        out += "/" + str(part).replace("~", "~0").replace("/", "~1")
    return out


def one_line(text, limit=300):
    line = " ".join(str(text).split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


def failures(validator, path):
    """The list of one-line failure messages for one file (empty when it is valid)."""
    try:
        document = load_strict(path)
    except InputFailure as e:
        return [f"{path}: invalid JSON: {e}"]
    lines = []
    for error in sorted(validator.iter_errors(document), key=lambda e: list(map(str, e.path))):
        lines.append(f"{path}: {pointer(error.absolute_path)}: {one_line(error.message)}")
    return lines


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--expect-invalid", action="store_true",
                        help="every FILE must fail validation (negative tests)")
    parser.add_argument("schema")
    parser.add_argument("files", nargs="+")
    args = parser.parse_args(argv)

    try:
        schema = load_strict(args.schema)
        validator_class = jsonschema.validators.validator_for(schema)
        validator_class.check_schema(schema)
    except (InputFailure, jsonschema.exceptions.SchemaError) as e:
        print(f"{args.schema}: invalid schema: {one_line(e)}")
        return 2
    validator = validator_class(schema)

    failed = False
    for path in args.files:
        lines = failures(validator, path)
        if args.expect_invalid:
            if lines:
                print(f"{path}: rejected as expected: {lines[0].split(': ', 1)[1]}")
            else:
                print(f"{path}: expected to be invalid, but it passes the schema")
                failed = True
        else:
            for line in lines:
                print(line)
            failed = failed or bool(lines)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
