"""The configuration schema's version on the link (issue 11, "Versions"): the target
announces RTHS_SCHEMA_VERSION in its status; a host of another schema version refuses to
configure it, naming both versions, and sends nothing."""
import pytest

from rths import schema
from rths.link import SchemaMismatch
from rths.schema import actuator_only_blob


def test_target_announces_its_schema_version(link):
    _, t = link
    assert t.status(timeout=3.0).schema_version == schema.SCHEMA_VERSION


def test_host_of_another_schema_refuses_to_upload(link, monkeypatch):
    _, t = link
    blob = actuator_only_blob(4096.0, 1.0, 0.01, [0.0], overrun_budget=10 ** 9)
    before = t.status(timeout=3.0)
    monkeypatch.setattr(schema, "SCHEMA_VERSION", schema.SCHEMA_VERSION + 1)
    with pytest.raises(SchemaMismatch) as e:
        t.upload(blob)
    msg = str(e.value)
    assert f"schema {schema.SCHEMA_VERSION - 1}" in msg and f"schema {schema.SCHEMA_VERSION}" in msg, msg
    after = t.status(timeout=3.0)
    assert after.staged_id == before.staged_id == 0 and after.upload_id == before.upload_id
