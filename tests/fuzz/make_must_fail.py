#!/usr/bin/env python3
"""Writes must_fail/: streams derived from the golden v1.0 stream that every decoder must reject.

Each file breaks one rule of the bitstream (extension_spec/EXT_tdct_compression, "Appendix: Bitstream").
Run from the repository root: tests/fuzz/make_must_fail.py
"""
import os
import struct

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
GOLDEN = os.path.join(ROOT, "tests", "codec", "golden", "golden_v1_0_grid.tdct")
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
    os.makedirs(OUT, exist_ok=True)
    for name, data in sorted(cases.items()):
        with open(os.path.join(OUT, name + ".tdct"), "wb") as f:
            f.write(data)
    print(f"{len(cases)} streams in {OUT}")


if __name__ == "__main__":
    main()
