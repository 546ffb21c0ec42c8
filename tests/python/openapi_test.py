#!/usr/bin/env python3
"""hrc_serve's OpenAPI document (--openapi, GET /v1/openapi.json) against its own examples.

The request bodies that hrc_serve prints (--example-request, --example-track) must validate
against the document's request schemas (JSON Schema 2020-12, Debian's python3-jsonschema), in the
oracle and the tracked layout; broken copies of them must not. Run by ctest:
    /usr/bin/python3 tests/python/openapi_test.py build/hrc_serve
"""
import copy
import json
import subprocess
import sys

import jsonschema


def run(serve, *args):
    out = subprocess.run([serve, *args], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def validator(doc, name):
    resolver = jsonschema.RefResolver.from_schema(doc)
    schema = {"$ref": "#/components/schemas/" + name}
    return jsonschema.Draft202012Validator(schema, resolver=resolver)


def request_schema(doc, path):
    ref = doc["paths"][path]["post"]["requestBody"]["content"]["application/json"]["schema"]
    return ref["$ref"].rsplit("/", 1)[1]


def check_document(doc):
    assert doc["openapi"].startswith("3.1"), doc["openapi"]
    assert doc["info"]["title"] == "hrc_serve"
    for name, schema in doc["components"]["schemas"].items():
        jsonschema.Draft202012Validator.check_schema(schema)
    for path, item in doc["paths"].items():
        assert path.startswith("/v"), path
        for method, op in item.items():
            assert method in ("get", "post"), (path, method)
            assert "200" in op["responses"], (path, method)


def expect_invalid(v, body, what):
    errors = list(v.iter_errors(body))
    assert errors, "a body " + what + " validated"


def main(serve):
    failures = 0
    for mode in ("oracle", "tracked"):
        layout = ["--set", "perception.mode=" + mode]
        doc = run(serve, *layout, "--openapi")
        check_document(doc)
        act = validator(doc, request_schema(doc, "/v1/act"))
        example = act_example = run(serve, *layout, "--example-request")
        for e in act.iter_errors(example):
            print(mode, "act example:", e.message, list(e.path))
            failures += 1
        # the validator is not vacuous: broken copies fail
        broken = copy.deepcopy(example)
        first = next(iter(broken["state"]))
        del broken["state"][first]
        expect_invalid(act, broken, "without state." + first)
        broken = copy.deepcopy(example)
        broken["action_mask"] = broken["action_mask"][:-1]
        expect_invalid(act, broken, "with a short action_mask")
        broken = copy.deepcopy(example)
        broken["hurry"] = True
        expect_invalid(act, broken, "with an unknown field")
        if mode == "tracked":
            track = validator(doc, request_schema(doc, "/v1/track"))
            example = run(serve, *layout, "--example-track")
            for e in track.iter_errors(example):
                print(mode, "track example:", e.message, list(e.path))
                failures += 1
            broken = copy.deepcopy(example)
            broken["start"]["position"] = [0.0]
            expect_invalid(track, broken, "with a 1-number position")
            broken = copy.deepcopy(act_example)
            del broken["session"]
            expect_invalid(act, broken, "without its session")
        print(mode + ": the examples validate against the OpenAPI document")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
