#!/usr/bin/env python3
"""Writes must_fail/: streams derived from the golden v1.0 streams that every decoder must reject.

Each file breaks one rule of the bitstream (extension_spec/EXT_tdct_compression, "Appendix: Bitstream"); the
tracks_* files break the keyed-track stream's header (golden_v1_0_tracks.tdct; "Appendix: Keyed-track stream").
Track streams whose payload breaks the format with a valid CRC are written by make_track_corpus (C++: they need
the range coder).
Run from the repository root: tests/fuzz/make_must_fail.py
"""
import os
import struct
import zlib

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
GOLDEN = os.path.join(ROOT, "tests", "codec", "golden", "golden_v1_0_grid.tdct")
GOLDEN_TRACKS = os.path.join(ROOT, "tests", "codec", "golden", "golden_v1_0_tracks.tdct")
TRACK_HEADER = 24
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "must_fail")

HEADER = 40
CHANNEL = 8
LAYER = 12


def main():
    golden = open(GOLDEN, "rb").read()
    channels, layers = golden[22], golden[23]
    layer_table = HEADER + channels * CHANNEL
    payload = layer_table + layers * LAYER
    layer0_size = struct.unpack_from("<I", golden, layer_table + 4)[0]

    def patched(offset, fmt, value):
        s = bytearray(golden)
        struct.pack_into(fmt, s, offset, value)
        return bytes(s)

    def flipped(offset):
        s = bytearray(golden)
        s[offset] ^= 0x5A
        return bytes(s)

    cases = {
        "empty": b"",
        "truncated_magic": golden[:3],
        "truncated_header": golden[:HEADER - 1],
        "truncated_tables": golden[:payload - 1],
        "truncated_layer0": golden[:payload + layer0_size - 1],
        "bad_magic": patched(0, "<B", ord("X")),
        "bad_version_major": patched(4, "<B", 2),
        "bad_stream_type": patched(6, "<B", 1),
        "bad_flags": patched(7, "<B", 1),
        "zero_vertices": patched(8, "<I", 0),
        "oversized_vertex_count": patched(8, "<I", (1 << 24) + 1),
        "huge_vertex_count": patched(8, "<I", 0xFFFFFFFF),
        "oversized_frame_count": patched(12, "<I", (1 << 16) + 1),
        "zero_frames": patched(12, "<I", 0),
        "block_longer_than_sequence": patched(16, "<H", 4095),
        "zero_clusters": patched(18, "<H", 0),
        "oversized_cluster_count": patched(18, "<H", 1025),
        "bad_affine_step": patched(20, "<B", 25),
        "bad_affine_predictor": patched(21, "<B", 3),
        "zero_channels": patched(22, "<B", 0),
        "oversized_channel_count": patched(22, "<B", 4),
        "zero_layers": patched(23, "<B", 0),
        "oversized_layer_count": patched(23, "<B", 65),
        "nan_scale": patched(36, "<f", float("nan")),
        "negative_scale": patched(36, "<f", -1.0),
        "bad_channel_type": patched(HEADER, "<B", 3),
        "zero_channel_step": patched(HEADER + 4, "<f", 0.0),
        "layer0_first_band_nonzero": patched(layer_table, "<H", 1),
        "oversized_layer0_size": patched(layer_table + 4, "<I", 0xFFFFFFFF),
        "bad_crc_layer0": patched(layer_table + 8, "<I", struct.unpack_from("<I", golden, layer_table + 8)[0] ^ 1),
        "corrupt_layer0_byte": flipped(payload + layer0_size // 2),
    }
    cases.update(track_cases(open(GOLDEN_TRACKS, "rb").read()))
    os.makedirs(OUT, exist_ok=True)
    for name, data in sorted(cases.items()):
        with open(os.path.join(OUT, name + ".tdct"), "wb") as f:
            f.write(data)
    print(f"{len(cases)} streams in {OUT}")


def track_cases(golden):
    payload_size = struct.unpack_from("<I", golden, 12)[0]
    assert len(golden) == TRACK_HEADER + payload_size

    def patched(offset, fmt, value):
        s = bytearray(golden)
        struct.pack_into(fmt, s, offset, value)
        return bytes(s)

    def with_crc(s):
        s = bytearray(s)
        struct.pack_into("<I", s, 16, zlib.crc32(s[TRACK_HEADER:]) & 0xFFFFFFFF)
        return bytes(s)

    def flipped(offset):
        s = bytearray(golden)
        s[offset] ^= 0x5A
        return bytes(s)

    return {
        "tracks_truncated_type": golden[:7],
        "tracks_truncated_header": golden[:TRACK_HEADER - 1],
        "tracks_header_only": golden[:TRACK_HEADER],
        "tracks_truncated_descriptors": golden[:TRACK_HEADER + 2],
        "tracks_truncated_payload": golden[:-1],
        "tracks_bad_flags": patched(7, "<B", 1),
        "tracks_bad_version_major": patched(4, "<B", 2),
        "tracks_zero_tracks": patched(8, "<I", 0),
        "tracks_oversized_track_count": patched(8, "<I", (1 << 14) + 1),
        "tracks_oversized_payload_size": patched(12, "<I", 0xFFFFFFFF),
        "tracks_short_payload_size": with_crc(patched(12, "<I", payload_size - 1)[:-1]),
        "tracks_bad_crc": patched(16, "<I", struct.unpack_from("<I", golden, 16)[0] ^ 1),
        "tracks_reserved_nonzero": patched(20, "<I", 1),
        "tracks_corrupt_payload_byte": flipped(TRACK_HEADER + payload_size // 2),
        # More tracks announced than the payload describes; the CRC is valid.
        "tracks_track_count_past_descriptors": patched(8, "<I", 400),
    }


if __name__ == "__main__":
    main()
