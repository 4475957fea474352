"""The Parquet chunk store: exact round trips, metadata checks for --resume, atomic writes."""

from __future__ import annotations

import numpy as np
import pytest

from pidob_design.campaign.store import ChunkStore
from pidob_design.errors import UsageError

FINGERPRINT = "f" * 64


def _columns(rng: np.random.Generator, count: int = 6) -> dict[str, np.ndarray]:
    values = rng.standard_normal(count) * 10.0 ** rng.integers(-300, 300, count)
    values[1] = np.nan
    return {
        "cell": np.full(count, 3, dtype=np.int64),
        "sample": np.arange(count, dtype=np.int64),
        "noise_seed": rng.integers(0, 2**63 - 1, count, dtype=np.int64),
        "diverged": np.array([False, True] * (count // 2)),
        "max_error_after_transient.roll": values,
    }


def _manifest(fingerprint: str = FINGERPRINT) -> dict:
    return {"format": 1, "fingerprint": fingerprint, "chunks": 4}


def _meta(index: int, fingerprint: str = FINGERPRINT) -> dict:
    return {"fingerprint": fingerprint, "chunk": index, "cell": 3, "start": 0, "stop": 6}


def test_round_trip_is_bit_exact_with_types_and_metadata(tmp_path):
    rng = np.random.default_rng(4)
    store = ChunkStore(tmp_path)
    store.start(_manifest(), resume=False)
    columns = _columns(rng)
    store.write_chunk(2, columns, _meta(2))
    metadata, read = store.read_chunk(2)
    assert metadata == _meta(2)
    assert set(read) == set(columns)
    for name, value in columns.items():
        assert read[name].dtype == value.dtype, name
        np.testing.assert_array_equal(read[name], value, err_msg=name)
    assert [path.name for path in store.chunk_folder.iterdir()] == ["chunk-000002.parquet"]


def test_completed_counts_only_chunks_with_the_expected_metadata(tmp_path):
    rng = np.random.default_rng(5)
    store = ChunkStore(tmp_path)
    store.start(_manifest(), resume=False)
    store.write_chunk(0, _columns(rng), _meta(0))
    store.write_chunk(1, _columns(rng), _meta(1, fingerprint="0" * 64))
    store.chunk_path(2).write_bytes(b"PAR1 truncated")
    expected = {index: _meta(index) for index in range(4)}
    assert store.completed(expected) == {0}


def test_start_without_resume_clears_and_with_resume_keeps(tmp_path):
    rng = np.random.default_rng(6)
    store = ChunkStore(tmp_path)
    store.start(_manifest(), resume=False)
    store.write_chunk(0, _columns(rng), _meta(0))
    (store.chunk_folder / ".chunk-000001.parquet.tmp123").write_bytes(b"partial")
    store.start(_manifest(), resume=True)
    assert [path.name for path in store.chunk_folder.iterdir()] == ["chunk-000000.parquet"]
    store.start(_manifest(), resume=False)
    assert list(store.chunk_folder.iterdir()) == []
    assert store.read_manifest() == _manifest()


def test_resume_refuses_another_campaigns_folder(tmp_path):
    store = ChunkStore(tmp_path)
    store.start(_manifest(), resume=False)
    with pytest.raises(UsageError, match="different campaign"):
        store.start(_manifest("1" * 64), resume=True)


def test_read_all_concatenates_in_the_order_given_and_names_a_missing_chunk(tmp_path):
    rng = np.random.default_rng(7)
    store = ChunkStore(tmp_path)
    store.start(_manifest(), resume=False)
    first, second = _columns(rng), _columns(rng)
    store.write_chunk(0, first, _meta(0))
    store.write_chunk(1, second, _meta(1))
    joined = store.read_all([1, 0])
    np.testing.assert_array_equal(
        joined["noise_seed"], np.concatenate((second["noise_seed"], first["noise_seed"]))
    )
    with pytest.raises(UsageError, match="chunk 3 is missing"):
        store.read_all([0, 3])


def test_resume_refuses_a_folder_of_another_store_format(tmp_path):
    store = ChunkStore(tmp_path)
    store.start(_manifest(), resume=False)
    newer = {**_manifest(), "format": 2}
    with pytest.raises(UsageError) as caught:
        store.start(newer, resume=True)
    message = str(caught.value)
    assert "store format 1, this version writes format 2" in message
    assert "\n" not in message
    assert store.read_manifest() == _manifest()  # the refused resume rewrites nothing


def test_a_chunk_recorded_at_another_step_is_not_completed(tmp_path):
    rng = np.random.default_rng(8)
    store = ChunkStore(tmp_path)
    store.start(_manifest(), resume=False)
    auto = {"step": 0.004, "source": "auto", "tolerance": 1e-6, "estimated_error": 1.4e-7,
            "limited_by": "sampling"}  # fmt: skip
    store.write_chunk(0, _columns(rng), {**_meta(0), "step": auto})
    store.write_chunk(1, _columns(rng), {**_meta(1), "step": {**auto, "step": 0.002}})
    expected = {index: {**_meta(index), "step": auto} for index in range(2)}
    assert store.completed(expected) == {0}
    assert store.read_chunk(0)[0]["step"] == auto  # floats round-trip through JSON exactly
