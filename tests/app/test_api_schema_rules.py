"""The schema states every rule the API checks a body against: integral JSON numbers are
integers, a demonstration's JSON needs its recording rate, a sweep's design is a grid
or a random design (``oneOf``), with its axes and their ranges.

Each test checks both sides: what ``/openapi.json`` says, and what the API answers.
"""

from __future__ import annotations

from typing import Any

import pytest
from jsonschema import Draft202012Validator

#: Bodies with integral numbers in integer fields, on ids that do not exist: a 404
#: says the body passed validation (a 422 would say it did not).
INTEGRAL = [
    ("/api/models", {"demo_ids": [99998.0, 99999], "clusters": 6.0, "components": 1.0}),
    ("/api/runs", {"model_id": 99999.0}),
    ("/api/experiments/vibration", {"model_id": 99999.0, "trials": 9.0}),
    ("/api/sweeps", {"model_id": 99999.0, "random": {"seed": [1.0, 2]}, "samples": 2.0,
                     "seed": 28242418.0}),
    ("/api/sweeps", {"model_id": 99999, "grid": {"amplitude_mm": {"min": 0.5, "max": 1,
                                                                  "num": 2.0}}}),
]  # fmt: skip


def _schema(client: Any, name: str) -> dict[str, Any]:
    return client.get("/openapi.json").json()["components"]["schemas"][name]


@pytest.mark.parametrize(("path", "body"), INTEGRAL)
def test_integral_numbers_are_integers(inproc: tuple[Any, Any], path: str, body: Any) -> None:
    client, _ = inproc
    r = client.post(path, json=body)
    assert r.status_code == 404 and r.json()["error"] == "not_found", r.text


def test_integral_synthesis_seed_and_count(inproc: tuple[Any, Any]) -> None:
    client, _ = inproc
    body = {"count": 1.0, "seed": 28242418.0}
    r = client.post("/api/demos/synthesize", json=body, params={"wait": "true"})
    assert r.status_code == 200 and r.json()["status"] == "done", r.text
    assert r.json()["ref"]["seed"] == 28242418


@pytest.mark.parametrize("value", [9.5, True, "9", 1e300])
def test_what_is_not_an_integer_stays_refused(inproc: tuple[Any, Any], value: Any) -> None:
    client, _ = inproc
    r = client.post("/api/experiments/vibration", json={"model_id": 99999, "trials": value})
    assert r.status_code == 422 and "trials" in r.json()["detail"], r.text


def test_a_demonstration_json_needs_its_rate(
    inproc: tuple[Any, Any], trained: dict[str, Any]
) -> None:
    client, studio = inproc
    op = client.get("/openapi.json").json()["paths"]["/api/demos"]["post"]
    schema = op["requestBody"]["content"]["application/json"]["schema"]
    assert schema["properties"]["metadata"]["required"] == ["rate"]
    data = client.get(f"/api/demos/{trained['demo_ids'][0]}/data").json()
    no_rate = {k: v for k, v in data["metadata"].items() if k != "rate"}
    before = studio.store.counts()
    for body in ({**data, "metadata": no_rate}, {**data, "metadata": {}}):
        assert not Draft202012Validator(schema).is_valid(body)
        r = client.post("/api/demos", json=body)
        assert r.status_code == 422 and '"rate"' in r.json()["detail"], r.text
    assert studio.store.counts() == before
    # Without metadata the rate is the time base's: schema-valid, and accepted.
    for body in (data, {"arrays": data["arrays"]}):
        assert Draft202012Validator(schema).is_valid(body)
        r = client.post("/api/demos", json=body)
        assert r.status_code == 201 and r.json()["rate"] == pytest.approx(100.0), r.text
        assert client.delete(f"/api/demos/{r.json()['id']}").status_code == 204


DESIGNS = [
    ({"grid": {"frequency_hz": [1.0, 2.0]}}, True),
    ({"random": {"frequency_hz": {"min": 0.5, "max": 2}}, "samples": 3}, True),
    ({"grid": {"controller": ["impedance"]}, "random": None, "samples": None}, True),
    ({}, False),  # neither grid nor random
    ({"grid": None, "random": None}, False),
    ({"grid": {"rc": [1.0]}, "random": {"rc": [1.0]}, "samples": 1}, False),  # both
    ({"grid": {"rc": [1.0]}, "samples": 2}, False),  # samples: random designs only
    ({"random": {"rc": [1.0]}}, False),  # a random design needs samples
    ({"grid": {}}, False),  # no axis
    ({"grid": {"stiffness": [1.0]}}, False),  # no such axis
    ({"grid": {"frequency_hz": [0.0]}}, False),  # out of (0, 5] Hz
    ({"grid": {"controller": ["pid"]}}, False),
    ({"grid": {"frequency_hz": {"min": 1, "max": 2, "num": 0}}}, False),
    ({"grid": {"frequency_hz": [1.0]}, "fixed": {"amplitude_mm": 9}}, False),
]


@pytest.mark.parametrize(("design", "valid"), DESIGNS)
def test_a_sweep_design_is_a_grid_or_a_random_design(
    inproc: tuple[Any, Any], design: dict[str, Any], valid: bool
) -> None:
    client, _ = inproc
    body = {"model_id": 99999, **design}
    assert Draft202012Validator(_schema(client, "SweepIn")).is_valid(body) is valid
    r = client.post("/api/sweeps", json=body)
    assert r.status_code == (404 if valid else 422), r.text
