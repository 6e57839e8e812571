"""A skill file over REST (``GET /api/models/{id}/skill``): the file the CLI's ``skill
export`` writes for the same model and pose, and clear 4xx for a bad request."""

from __future__ import annotations

import numpy as np
import pytest

from app.model_io import model_from_bytes
from app.skill_io import export_skill, skill_from_bytes
from sim import Cell, CellConfig
from sim.cell.fixture import FixturePose
from tests.app.conftest import small_model


@pytest.fixture(scope="module")
def model_id(inproc):
    client, _ = inproc
    return small_model(client, seed=41)[1]


def test_the_skill_download_is_the_export_at_that_pose(inproc, model_id):
    client, _ = inproc
    r = client.get(f"/api/models/{model_id}/skill", params={"x_mm": 10, "y_mm": -5, "yaw_deg": 8})
    assert r.status_code == 200, r.text
    assert f'filename="skill_{model_id:04d}.npz"' in r.headers["content-disposition"]
    got = skill_from_bytes(r.content)
    model = model_from_bytes(client.get(f"/api/models/{model_id}/data").content)
    cell = Cell(CellConfig())
    cell.set_fixture_pose(FixturePose.from_mm_deg(10.0, -5.0, 8.0))
    want = export_skill(model, cell)
    assert got.provenance["fixture_pose"] == {"x_mm": 10.0, "y_mm": -5.0, "yaw_deg": 8.0}
    assert got.provenance["model_id"] == model_id
    for name in ("t", "position", "orientation", "position_cov", "force", "stiffness"):
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)
    np.testing.assert_allclose(got.jack_origin, want.jack_origin)


@pytest.mark.parametrize(
    ("query", "status", "says"),
    [
        ({"x_mm": 61}, 422, "x_mm"),
        ({"y_mm": "abc"}, 422, "y_mm"),
        ({"yaw_deg": "nan"}, 422, "yaw_deg"),
        ({"yaw_deg": -31}, 422, "30"),
    ],
)
def test_a_bad_pose_is_a_clear_422(inproc, model_id, query, status, says):
    client, _ = inproc
    r = client.get(f"/api/models/{model_id}/skill", params=query)
    assert r.status_code == status and says in r.text, r.text


def test_an_unknown_model_is_404_and_the_schema_says_what_may_fail(inproc):
    client, _ = inproc
    assert client.get("/api/models/987654/skill").status_code == 404
    responses = client.get("/openapi.json").json()["paths"]["/api/models/{model_id}/skill"]
    assert {"404", "409", "422"} <= set(responses["get"]["responses"])
