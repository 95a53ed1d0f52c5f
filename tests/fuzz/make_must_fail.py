#!/usr/bin/env python3
"""Writes must_fail/: streams derived from the golden streams that every decoder must reject.

Each file breaks one rule of the bitstream (extension_spec/EXT_tdct_compression, "Appendix: Bitstream"): the plain
names break the version 1.0 golden mesh stream (golden_v1_0_grid.tdct), the v2_* files the version 2.0 one
(golden_v2_0_grid.tdct, three vertex ranges); the tracks_* files break the keyed-track stream's header
(golden_v1_0_tracks.tdct; "Appendix: Keyed-track stream").
Track streams whose payload breaks the format with a valid CRC are written by make_track_corpus (C++: they need
the range coder).
Run from the repository root: tests/fuzz/make_must_fail.py
"""
import os
import struct
import zlib

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
GOLDEN = os.path.join(ROOT, "tests", "codec", "golden", "golden_v1_0_grid.tdct")
GOLDEN_V2 = os.path.join(ROOT, "tests", "codec", "golden", "golden_v2_0_grid.tdct")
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
        "bad_version_major": patched(4, "<B", 3),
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
    cases.update(v2_cases(open(GOLDEN_V2, "rb").read()))
    cases.update(track_cases(open(GOLDEN_TRACKS, "rb").read()))
    os.makedirs(OUT, exist_ok=True)
    for name, data in sorted(cases.items()):
        with open(os.path.join(OUT, name + ".tdct"), "wb") as f:
            f.write(data)
    print(f"{len(cases)} streams in {OUT}")


def v2_cases(golden):
    """Version 2.0: the range table, range starts, layer records (entropy_coder) and substream records."""
    assert golden[4] == 2
    V, channels, layers = struct.unpack_from("<I", golden, 8)[0], golden[22], golden[23]
    R = struct.unpack_from("<H", golden, 40)[0]
    assert R >= 3
    starts = 44
    layer_table = starts + 4 * (R - 1) + channels * CHANNEL
    layer_record = 4 + 8 * R
    payload = layer_table + layers * layer_record

    def substream_record(j, r):
        return layer_table + j * layer_record + 4 + 8 * r

    sizes = [[struct.unpack_from("<I", golden, substream_record(j, r))[0] for r in range(R)] for j in range(layers)]
    layer0_end = payload + sum(sizes[0])

    def patched(offset, fmt, value):
        s = bytearray(golden)
        struct.pack_into(fmt, s, offset, value)
        return bytes(s)

    def crc_flipped(j, r):
        at = substream_record(j, r) + 4
        return patched(at, "<I", struct.unpack_from("<I", golden, at)[0] ^ 1)

    return {
        "v2_truncated_range_table": golden[:starts - 1],
        "v2_truncated_range_starts": golden[:starts + 4 * (R - 1) - 1],
        "v2_truncated_tables": golden[:payload - 1],
        "v2_truncated_layer0": golden[:layer0_end - 1],  # the last range's layer-0 substream is one byte short
        "v2_zero_ranges": patched(40, "<H", 0),
        "v2_oversized_range_count": patched(40, "<H", 65),
        "v2_range_table_reserved": patched(42, "<H", 1),
        "v2_range_start_zero": patched(starts, "<I", 0),
        "v2_range_starts_not_increasing": patched(starts + 4, "<I", struct.unpack_from("<I", golden, starts)[0]),
        "v2_range_start_past_vertices": patched(starts + 4 * (R - 2), "<I", V),
        "v2_unknown_entropy_coder": patched(layer_table + 2, "<H", 1),
        "v2_unknown_entropy_coder_last_layer": patched(layer_table + (layers - 1) * layer_record + 2, "<H", 0xFFFF),
        "v2_layer0_first_band_nonzero": patched(layer_table, "<H", 1),
        "v2_oversized_substream_size": patched(substream_record(0, 1), "<I", 0xFFFFFFFF),
        "v2_bad_crc_first_substream": crc_flipped(0, 0),
        "v2_bad_crc_map_share_substream": crc_flipped(0, R - 1),  # a range past any level: its maps are needed
        "v2_bad_crc_last_substream": crc_flipped(layers - 1, R - 1),
        "v2_corrupt_substream_byte": (lambda s: s[:payload + sizes[0][0] + 2] + bytes([s[payload + sizes[0][0] + 2] ^ 0x5A])
                                      + s[payload + sizes[0][0] + 3:])(golden),
        "v2_swapped_substream_sizes": patched(substream_record(0, 1), "<I", sizes[0][2]) if sizes[0][1] != sizes[0][2]
                                      else crc_flipped(0, 1),
    }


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
