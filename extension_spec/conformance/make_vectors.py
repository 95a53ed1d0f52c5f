#!/usr/bin/env python3
"""Builds the EXT_tdct_compression conformance vectors and their manifest, deterministically.

usage: make_vectors.py GLTF_TDCT   (the converter binary, e.g. build/converter/gltf-tdct)

Every vector is `gltf-tdct compress` of a committed source (sources/*.gltf, gltf_samples/) with pinned options.
For each vector the manifest records: the coding paths it covers, read back from the stream bytes (motion stream
header and channel records, keyed-track descriptors) and the glTF JSON, never assumed from the options; the
SHA-256 of every accessor the extension gives values to, as our decoder (`gltf-tdct decompress`) decodes it; the
same for every shorter layer prefix (`--layers J`) and, for files with levels of detail, every single level written
out (`--level l`). The script fails when the vectors together miss a path of REQUIRED_PATHS, so a change to the
encoder that stops choosing a path shows up here. tests/spec/check_conformance.py checks the manifest against our
decoder and the spec's reference decoder (ctest -R conformance_vectors).
"""
import json, os, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
import gltf_io  # noqa: E402

# name, source (relative to the repository root), compress options. -j 1 is not needed for determinism (the output
# is the same for every thread count) but keeps the generator light on shared machines.
VECTORS = [
    ("wave_default", "extension_spec/conformance/sources/morph_wave.gltf", []),
    ("wave_k4_plain", "extension_spec/conformance/sources/morph_wave.gltf",
     ["--no-draco", "--clusters", "4", "--block-length", "16"]),
    ("wave_k1_affine", "extension_spec/conformance/sources/morph_wave.gltf", ["--no-draco", "--clusters", "1"]),
    ("wave_paper", "extension_spec/conformance/sources/morph_wave.gltf", ["--preset", "paper", "--no-draco"]),
    ("wave_lod_draco", "extension_spec/conformance/sources/morph_wave.gltf", ["--lod", "2"]),
    ("wave_lod_plain", "extension_spec/conformance/sources/morph_wave.gltf", ["--lod", "2", "--no-draco", "--clusters", "4"]),
    ("walk_default", "extension_spec/conformance/sources/morph_walk.gltf", []),
    ("walk_quantized_plain", "extension_spec/conformance/sources/morph_walk_quantized.gltf", ["--no-draco"]),
    ("pair_default", "extension_spec/conformance/sources/morph_pair.gltf", []),
    ("morph_cube", "gltf_samples/AnimatedMorphCube/AnimatedMorphCube.gltf", []),
    ("wave_basis_plain", "extension_spec/conformance/sources/morph_wave.gltf",
     ["--no-draco", "--clusters", "4", "--transform", "basis"]),
    ("walk_basis_blocks", "extension_spec/conformance/sources/morph_walk.gltf",
     ["--transform", "basis", "--clusters", "2", "--block-length", "16"]),
    ("tracks", "extension_spec/conformance/sources/tracks.gltf", ["--keep-static"]),
]

REQUIRED_PATHS = [
    "base.draco", "base.plain", "base.normalized",
    "channel.POSITION", "channel.NORMAL", "channel.TANGENT",
    "predictor.affine", "predictor.linear", "predictor.none",
    "coefficients.unpredicted", "coefficients.from_previous", "transform.dct", "transform.basis",
    "affine_predictor.identity", "affine_predictor.delta", "affine_predictor.extrapolate",
    "clusters.one", "clusters.one_affine", "clusters.many", "blocks.one_frame",
    "layers.one", "layers.many", "ranges.one", "ranges.many", "ranges.map_shares", "file.several_streams", "blocks.many", "blocks.short_last",
    "lod.level_order", "lod.base_order",
    "times.uniform", "times.delta", "times.raw",
    "values.constant", "values.dct", "quaternions.constant", "quaternions.constant_not_unit", "quaternions.dct",
    "cubicspline", "weights",
]

PREDICTORS = {0: "affine", 1: "linear", 2: "none"}
AFFINE_PREDICTORS = {0: "identity", 1: "delta", 2: "extrapolate"}
CHANNELS = {0: "POSITION", 1: "NORMAL", 2: "TANGENT"}
TIMES_CODINGS = {0: "uniform", 1: "delta", 2: "raw"}
VALUE_CODINGS = {0: "constant", 1: "dct"}


def stream_paths(doc):
    """The coding paths the file uses, read from its stream bytes and JSON, and a summary per stream."""
    sys.path.insert(0, os.path.join(ROOT, "tests", "spec"))
    import reference_decoder as ref
    covers = set(); streams = []
    for m, p, prim in gltf_io.compressed_primitives(doc):
        ext = prim["extensions"][gltf_io.EXTENSION]
        h = gltf_io.motion_header(doc.view_bytes(ext["bufferView"]))
        covers.add("base.draco" if "KHR_draco_mesh_compression" in prim["extensions"] else "base.plain")
        if any(doc.json["accessors"][prim["attributes"][a]].get("normalized") for a in ext["channels"]):
            covers.add("base.normalized")
        for c, ch in enumerate(h["channels"]):
            covers.add("channel." + CHANNELS[ch["type"]])
            covers.add("predictor." + PREDICTORS[ch["predictor"]])
            covers.add("coefficients." + ("from_previous" if ch["coefficient_prediction"] else "unpredicted"))
            covers.add("transform." + ("basis" if ch["transform"] == 1 else "dct"))
        covers.add("affine_predictor." + AFFINE_PREDICTORS[h["affine_predictor"]])
        covers.add("clusters.one" if h["K"] == 1 else "clusters.many")
        if h["K"] == 1 and any(c["predictor"] == 0 for c in h["channels"]): covers.add("clusters.one_affine")
        if h["N"] == 1: covers.add("blocks.one_frame")
        covers.add("layers.one" if h["L"] == 1 else "layers.many")
        covers.add("ranges.one" if h["R"] == 1 else "ranges.many")  # format 2.0 vertex ranges
        if h["R"] > 1 and h["K"] > 1: covers.add("ranges.map_shares")  # the maps split over the ranges' substreams
        T = h["F"] - 1
        if T > h["N"]: covers.add("blocks.many")
        if T % h["N"]: covers.add("blocks.short_last")
        if h["flags"] & 0x02: covers.add("lod.level_order")
        elif "lod" in ext: covers.add("lod.base_order")
        streams.append(dict(where="meshes[%d].primitives[%d]" % (m, p), V=h["V"], F=h["F"], N=h["N"], K=h["K"],
                            layers=h["L"], flags=h["flags"], affine_predictor=AFFINE_PREDICTORS[h["affine_predictor"]],
                            channels=[dict(attribute=CHANNELS[c["type"]], predictor=PREDICTORS[c["predictor"]],
                                           coefficient_prediction=c["coefficient_prediction"],
                                           transform="basis" if c["transform"] == 1 else "dct") for c in h["channels"]],
                            draco="KHR_draco_mesh_compression" in prim["extensions"],
                            lod=ext.get("lod", {}).get("vertexCounts")))
    for i, anim in gltf_io.compressed_animations(doc):
        ext = anim["extensions"][gltf_io.EXTENSION]
        descriptors, decoded = ref.decode_tracks(doc.view_bytes(ext["bufferView"]))
        weights_outputs = {anim["samplers"][c["sampler"]]["output"] for c in anim["channels"]
                           if c["target"]["path"] == "weights"}
        tracks = []
        for a, d, values in zip(ext["accessors"], descriptors, decoded):
            if d["kind"] == 0: coding = "times." + TIMES_CODINGS[d["coding"]]
            else: coding = ("quaternions." if d["kind"] == 2 else "values.") + VALUE_CODINGS[d["coding"]]
            covers.add(coding)
            if d["groups"] == 3: covers.add("cubicspline")
            if coding == "quaternions.constant" and renormalised(values[:4]) != values[:4]:
                covers.add("quaternions.constant_not_unit")   # a decoder that renormalises constants fails here
            if a in weights_outputs: covers.add("weights")
            tracks.append(dict(accessor=a, coding=coding, groups=d["groups"], components=d["components"],
                               keys=d["keys"], block=d["block"], step_code=d["step"]))
        streams.append(dict(where="animations[%d]" % i, tracks=tracks))
    if sum(1 for s in streams if "tracks" not in s) > 1: covers.add("file.several_streams")
    return sorted(covers), streams


def renormalised(q):
    """The spec's renormalisation of a quaternion (Appendix: Keyed-track stream, Renormalisation), binary32."""
    import math
    x = [gltf_io.f32(c) for c in q]
    s = gltf_io.f32(gltf_io.f32(gltf_io.f32(gltf_io.f32(x[0] * x[0]) + gltf_io.f32(x[1] * x[1])) +
                                gltf_io.f32(x[2] * x[2])) + gltf_io.f32(x[3] * x[3]))
    if not (0 < s < math.inf): return [0.0, 0.0, 0.0, 1.0]
    r = gltf_io.f32(math.sqrt(s))
    return [gltf_io.f32(c / r) for c in x]


def run(args):
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)


def accessor_hashes(decoded_path, paths):
    """[[path, SHA-256 of its binary32 values], ...] in the order of `paths`."""
    doc = gltf_io.Gltf(decoded_path)
    return [[path, gltf_io.sha256_floats(doc.accessor_values(gltf_io.resolve(doc, path)))] for path in paths]


def joined_hash(decoded_path, paths):
    """One SHA-256 of the binary32 values of the accessors of `paths`, concatenated in that order."""
    doc = gltf_io.Gltf(decoded_path)
    return gltf_io.sha256_floats([x for path in paths for x in doc.accessor_values(gltf_io.resolve(doc, path))])


def level_hashes(decoded_path, channels):
    """A single-level file's primitive (meshes[0].primitives[0]): its vertex count; one hash of the channels' base
    attributes (in `channels` order), one of its targets (target order, then `channels` order), one of its indices."""
    doc = gltf_io.Gltf(decoded_path)
    prim = doc.json["meshes"][0]["primitives"][0]
    attributes = [x for name in channels for x in doc.accessor_values(prim["attributes"][name])]
    targets = [x for target in prim["targets"] for name in channels for x in doc.accessor_values(target[name])]
    return dict(vertices=doc.json["accessors"][prim["attributes"]["POSITION"]]["count"],
                attributes=gltf_io.sha256_floats(attributes), targets=gltf_io.sha256_floats(targets),
                indices=gltf_io.sha256_indices(doc.accessor_values(prim["indices"], as_float=False)))


def write_readme_table(manifest):
    """Rewrites the vectors table of README.md from the manifest, so that it says what the vectors hold now."""
    begin, end = "<!-- vectors table: written by make_vectors.py -->", "<!-- end of vectors table -->"
    rows = ["| File | Source, options | Bytes | Streams | Paths |", "|---|---|---|---|---|"]
    for v in manifest["vectors"]:
        described = []
        for s in v["streams"]:
            if "tracks" in s:
                described.append("%s: %d tracks (%s)" % (s["where"], len(s["tracks"]), ", ".join(
                    t["coding"] + (" G=3" if t["groups"] == 3 else "") for t in s["tracks"])))
            else:
                described.append("%s: V=%d F=%d N=%d K=%d L=%d%s%s, %s" % (
                    s["where"], s["V"], s["F"], s["N"], s["K"], s["layers"], ", Draco" if s["draco"] else "",
                    ", lod %s" % s["lod"] if s["lod"] else "",
                    " ".join("%s:%s/%d" % (c["attribute"], c["predictor"], c["coefficient_prediction"])
                             for c in s["channels"])))
        rows.append("| `%s` | `%s` %s | %d | %s | %s |" % (
            v["file"], v["source"], "`%s`" % " ".join(v["options"]) if v["options"] else "(default options)",
            os.path.getsize(os.path.join(HERE, v["file"])), "; ".join(described), ", ".join(v["covers"])))
    path = os.path.join(HERE, "README.md")
    with open(path) as f:
        text = f.read()
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    with open(path, "w") as f:
        f.write(head + begin + "\n" + "\n".join(rows) + "\n" + end + tail)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    tool = os.path.abspath(sys.argv[1])
    out_dir = os.path.join(HERE, "vectors")
    os.makedirs(out_dir, exist_ok=True)
    for name in os.listdir(out_dir):
        if name.endswith(".glb"): os.remove(os.path.join(out_dir, name))
    manifest = dict(
        description="EXT_tdct_compression conformance vectors: see README.md. Hashes are SHA-256 of the accessor's "
                    "values as little-endian binary32 in element order (index accessors: little-endian u32).",
        required_paths=REQUIRED_PATHS, vectors=[])
    covered = set()
    with tempfile.TemporaryDirectory() as tmp:
        for name, source, options in VECTORS:
            glb = os.path.join(out_dir, name + ".glb")
            run([tool, "compress", os.path.join(ROOT, source), glb, "--quiet", "-j", "1"] + options)
            doc = gltf_io.Gltf(glb)
            covers, streams = stream_paths(doc)
            covered.update(covers)
            paths = [p for p, _ in gltf_io.decoded_accessor_paths(doc)]
            full = os.path.join(tmp, name + ".full.glb")
            run([tool, "decompress", glb, full, "--quiet"])
            entry = dict(file="vectors/%s.glb" % name, sha256=gltf_io.sha256_file(glb), source=source,
                         options=options, covers=covers, streams=streams, decoded=accessor_hashes(full, paths))
            layers = max([s["layers"] for s in streams if "layers" in s] or [1])
            target_paths = [p for p in paths if ".targets[" in p]
            prefixes = {}
            for j in range(1, layers):
                part = os.path.join(tmp, "%s.layers%d.glb" % (name, j))
                run([tool, "decompress", glb, part, "--quiet", "--layers", str(j)])
                prefixes[str(j)] = joined_hash(part, target_paths)
            if prefixes: entry["prefixes"] = prefixes
            lods = [s["lod"] for s in streams if s.get("lod")]
            if len(lods) > 1: sys.exit("make_vectors.py: %s: levels are checked on files with one primitive" % name)
            if lods:
                channels = [c["attribute"] for c in streams[0]["channels"]]
                levels = {}
                for l in range(len(lods[0]) - 1):
                    part = os.path.join(tmp, "%s.level%d.glb" % (name, l))
                    run([tool, "decompress", glb, part, "--quiet", "--level", str(l)])
                    levels[str(l)] = level_hashes(part, channels)
                entry["levels"] = levels
            manifest["vectors"].append(entry)
            print("%-16s %6d B  %s" % (name, os.path.getsize(glb), " ".join(covers)))
    write_readme_table(manifest)
    missing = [p for p in REQUIRED_PATHS if p not in covered]
    with open(os.path.join(HERE, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1); f.write("\n")
    if missing:
        sys.exit("make_vectors.py: no vector covers " + ", ".join(missing))


if __name__ == "__main__":
    main()
