"""Host-side telemetry assembly (no LCM): gaps, duplicates and order are counted by
sequence number, so a recording proves what it lost."""

import numpy as np

from rths.link.client import CHANNELS, _assemble, with_recv_buf


def batch(first, n, nc=32):
    data = np.arange(first, first + n, dtype=float)[:, None] * np.ones((1, nc))
    return (first, n, nc, data.astype(">f8").tobytes())


def test_consecutive_batches_lose_nothing():
    r = _assemble([batch(0, 64), batch(64, 64), batch(128, 10)])
    assert len(r) == 138 and r.lost == 0 and r.gaps == [] and r.batches == 3
    assert np.array_equal(r.seq, np.arange(138))
    assert np.array_equal(r.column(CHANNELS[0]), np.arange(138.0))


def test_gaps_counted_reordered_and_duplicates_dropped():
    # batch 64..127 lost, 200..209 lost; one batch arrives twice and out of order
    r = _assemble([batch(0, 64), batch(128, 72), batch(210, 5), batch(128, 72)])
    assert r.lost == 64 + 10
    assert r.gaps == [(64, 64), (200, 10)]
    assert r.duplicates == 72
    assert np.all(np.diff(r.seq) > 0)
    assert np.array_equal(r.data[:, 0], r.seq.astype(float))  # rows follow their seq


def test_channel_table_is_the_schemas():
    from rths import _schema
    assert CHANNELS[:3] == ["t", "tick", "state"] and len(CHANNELS) == len(_schema.CHANNELS)
    assert "act0.cmd" in CHANNELS and "act7.cmd" in CHANNELS and "tick_ns" in CHANNELS


def test_recv_buf_added_to_udpm_urls_only():
    assert with_recv_buf("udpm://239.255.76.67:7667?ttl=0").endswith("&recv_buf_size=8388608")
    assert with_recv_buf("udpm://239.255.76.67:7667?ttl=0&x=1").endswith("&recv_buf_size=8388608")
    assert with_recv_buf("udpm://x:1?ttl=0&recv_buf_size=5") == "udpm://x:1?ttl=0&recv_buf_size=5"
    assert with_recv_buf("memq://") == "memq://"
