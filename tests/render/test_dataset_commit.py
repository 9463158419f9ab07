"""Atomic sample commit, recovery after an interrupted run, and verify, on a local folder and on
an fsspec memory:// store (synthetic files; no rendering)."""
import dataclasses
import json
import uuid

import pytest

from render.dataset.card import build_card, check_resumable, write_card
from render.dataset.commit import commit_sample, recover
from render.dataset.manifest import MANIFEST, Record, dataset_hash, read_manifest
from render.dataset.store import Store
from render.dataset.verify import verify


def files_of(i):
    return {"sample.json": json.dumps({"i": i}).encode(), "cam/frame.png": bytes(range(256)) * (i + 1)}


def record(i, status="ok"):
    return Record(id=f"s{i:06d}", index=i, seed=100 + i, status=status, parameters={"bmi": 20.0 + i}, attempts=1,
                  reason=None if status == "ok" else "veins[0]: outside the fat", info={"render_s": 0.1 * i})


@pytest.fixture(params=["local", "file-url", "memory"])
def store(request, tmp_path):
    url = {"local": str(tmp_path / "ds"), "file-url": (tmp_path / "ds").as_uri(),
           "memory": f"memory://veinbench-test-{uuid.uuid4().hex}"}[request.param]
    s = Store(url)
    s.makedirs()
    write_card(s, build_card({"master_seed": 0}, 3, {"name": "veinbench", "version": "0"}, {}))
    yield s
    s.remove("")


def finish(store, n=3, skipped=()):
    for i in range(n):
        commit_sample(store, record(i, "skipped" if i in skipped else "ok"), files_of(i))
    records, _ = read_manifest(store)
    counts = {"ok": n - len(skipped), "skipped": len(skipped)}
    write_card(store, build_card({"master_seed": 0}, n, {"name": "veinbench", "version": "0"}, {}, counts))
    return records


def test_committed_samples_verify_clean_and_hash_ignores_completion_order(store):
    records = finish(store, skipped=(1,))
    assert verify(store.url) == []
    assert [r.id for r in records] == ["s000000", "s000001", "s000002"]
    assert records[0].files["cam/frame.png"]["size"] == 256 and not store.exists("s000001")
    assert dataset_hash(records) == dataset_hash(records[::-1])
    changed = [records[0], records[1], dataclasses.replace(records[2], files={})]
    assert dataset_hash(changed) != dataset_hash(records)


def test_verify_names_a_truncated_an_extra_and_a_missing_file(store):
    finish(store)
    path = store.path("s000002/cam/frame.png")
    data = store.read_bytes("s000002/cam/frame.png")
    with store.fs.open(path, "wb") as f:
        f.write(data[:100])
    with store.fs.open(store.path("s000000/stray.txt"), "wb") as f:
        f.write(b"x")
    store.remove("s000001/sample.json")
    problems = verify(store.url)
    assert "s000002/cam/frame.png: 100 bytes, the manifest says 768 (truncated or changed)" in problems
    assert "s000000/stray.txt: not in the manifest" in problems
    assert "s000001/sample.json: missing" in problems
    assert len(problems) == 3


def test_verify_reports_a_changed_byte_and_an_unfinished_run(store):
    commit_sample(store, record(0), files_of(0))
    data = bytearray(store.read_bytes("s000000/sample.json"))
    data[0] ^= 1
    with store.fs.open(store.path("s000000/sample.json"), "wb") as f:
        f.write(bytes(data))
    problems = verify(store.url)
    assert "s000000/sample.json: sha256 differs from the manifest" in problems
    assert any(p.startswith("2 of 3 samples not generated yet (first: s000001)") for p in problems)


def test_recover_discards_half_done_work_and_keeps_intact_samples(store):
    finish(store, n=2)
    # a crash after a folder rename but before its manifest line, another in the middle of a
    # temporary folder, a third in the middle of writing a manifest line
    store.write_tree("s000005", files_of(5), ".tmp-s000005-1")
    store.makedirs(".tmp-s000004-99/cam")
    store.write_bytes(".tmp-s000004-99/cam/frame.png", b"half")
    store.append_line(MANIFEST, record(3).to_line())  # a line whose folder never appeared
    with store.fs.open(store.path(MANIFEST), "ab") as f:
        f.write(b'{"id": "s0000')
    assert read_manifest(store)[1] == [f"{MANIFEST} line 4: incomplete (no newline at the end)"]
    kept = recover(store)
    assert sorted(kept) == ["s000000", "s000001"]
    assert sorted(store.listdir()) == ["dataset.json", MANIFEST, "s000000", "s000001"]
    records, problems = read_manifest(store)
    assert problems == [] and [r.id for r in records] == ["s000000", "s000001"]
    assert verify(store.url) == []


def test_recover_redoes_a_sample_whose_file_no_longer_matches(store):
    finish(store, n=2)
    with store.fs.open(store.path("s000001/cam/frame.png"), "wb") as f:
        f.write(b"corrupt")
    assert sorted(recover(store)) == ["s000000"]
    assert not store.exists("s000001")


def test_resume_refuses_other_settings_naming_the_setting():
    card = build_card({"master_seed": 0, "vary": [{"name": "bmi", "low": 18, "high": 40}]}, 3, {}, {})
    check_resumable(card, {"master_seed": 0, "vary": [{"name": "bmi", "low": 18.0, "high": 40.0}]})
    with pytest.raises(ValueError, match="master_seed: the folder was generated with 0, this run asks for 1"):
        check_resumable(card, {"master_seed": 1, "vary": card["settings"]["vary"]})
