#!/usr/bin/env python3
"""Writes must_fail_gltf/: small glTF files that each break one rule of glTF 2.0, and expected.tsv, the exit code
and a fragment of the message every command that loads a file (compress, decompress, info, compare) must give.
check_must_fail_gltf.sh runs them (ctest: must_fail_gltf). The libFuzzer target fuzz_gltf_compress uses them as
seeds too.

The base document is valid and compresses: a triangle with two morph targets on nodes[0] (children 1 -> 2), a
weights channel and a translation channel sharing one key-time accessor, a skin over nodes 1 and 2 with
inverseBindMatrices. Each case is the base with one change.
Run from the repository root: tests/fuzz/make_must_fail_gltf.py
"""
import base64
import copy
import json
import os
import shutil
import struct

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "must_fail_gltf")


class Bin:
    def __init__(self):
        self.data = bytearray()
        self.views = []

    def view(self, payload, **extra):
        while len(self.data) % 4:
            self.data.append(0)
        self.views.append(dict(buffer=0, byteOffset=len(self.data), byteLength=len(payload), **extra))
        self.data += payload
        return len(self.views) - 1


def floats(values):
    return struct.pack("<%df" % len(values), *values)


def base_document():
    b = Bin()
    accessors = []

    def acc(view, count, type_, ctype=5126, **extra):
        accessors.append(dict(bufferView=view, count=count, type=type_, componentType=ctype, **extra))
        return len(accessors) - 1

    position = acc(b.view(floats([0, 0, 0, 1, 0, 0, 0, 1, 0])), 3, "VEC3", min=[0, 0, 0], max=[1, 1, 0])
    indices = acc(b.view(struct.pack("<3H", 0, 1, 2)), 3, "SCALAR", 5123)
    target0 = acc(b.view(floats([0, 0, 0.5, 0, 0, 0.25, 0, 0, 0])), 3, "VEC3", min=[0, 0, 0], max=[0, 0, 0.5])
    target1 = acc(b.view(floats([0.1, 0, 0, 0, 0.1, 0, 0, 0, 0])), 3, "VEC3", min=[0, 0, 0], max=[0.1, 0.1, 0])
    times = acc(b.view(floats([0, 0.5, 1])), 3, "SCALAR", min=[0], max=[1])
    weights = acc(b.view(floats([0, 0, 1, 0.5, 0, 1])), 6, "SCALAR")
    translation = acc(b.view(floats([0, 0, 0, 0, 1, 0, 0, 0, 0])), 3, "VEC3")
    identity = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
    inverse_bind = acc(b.view(floats(identity * 2)), 2, "MAT4")
    doc = {
        "asset": {"version": "2.0", "generator": "make_must_fail_gltf.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "children": [1]}, {"children": [2], "translation": [0, 1, 0]}, {}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": position}, "indices": indices,
                                    "targets": [{"POSITION": target0}, {"POSITION": target1}]}],
                    "weights": [0, 0]}],
        "skins": [{"joints": [1, 2], "inverseBindMatrices": inverse_bind}],
        "animations": [{"samplers": [{"input": times, "output": weights, "interpolation": "LINEAR"},
                                     {"input": times, "output": translation}],
                        "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}},
                                     {"sampler": 1, "target": {"node": 1, "path": "translation"}}]}],
        "accessors": accessors,
        "bufferViews": b.views,
    }
    return doc, b.data


def embed(doc, data):
    doc = copy.deepcopy(doc)
    doc["buffers"] = [{"byteLength": len(data),
                       "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(data)).decode()}]
    return json.dumps(doc, indent=1).encode()


def glb(doc, data, bin_chunk=True):
    doc = copy.deepcopy(doc)
    doc["buffers"] = [{"byteLength": len(data)}]
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    data = bytes(data) + b"\0" * (-len(data) % 4)
    chunks = struct.pack("<II", len(text), 0x4E4F534A) + text
    if bin_chunk:
        chunks += struct.pack("<II", len(data), 0x004E4942) + data
    return struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks


CASES = []  # (name, exit code, message fragment, bytes)


def case(name, fragment, mutate=None, exit_code=2, raw=None, commands="all"):
    if raw is None:
        doc, data = base_document()
        if mutate:
            mutate(doc, data)
        raw = embed(doc, data)
    CASES.append((name, exit_code, fragment, raw, commands))


def patch_floats(accessor, values):
    """Overwrites an accessor's float data in place."""
    def mutate(doc, data):
        view = doc["bufferViews"][doc["accessors"][accessor]["bufferView"]]
        struct.pack_into("<%df" % len(values), data, view["byteOffset"], *values)
    return mutate


def set_path(path, value):
    def mutate(doc, data):
        obj = doc
        for key in path[:-1]:
            obj = obj[key]
        obj[path[-1]] = value
    return mutate


def both(*mutations):
    def mutate(doc, data):
        for m in mutations:
            m(doc, data)
    return mutate


def main():
    # The node hierarchy.
    case("node_cycle", "nodes[2].children: nodes[0] is its own ancestor",
         both(set_path(["nodes", 2, "children"], [0]), set_path(["scenes", 0, "nodes"], [])))
    case("node_cycle_two", "is its own ancestor (the node hierarchy has a cycle)",
         lambda d, b: d["nodes"].extend([{"children": [4]}, {"children": [3]}]))
    case("node_two_parents", "nodes[2] has two parents: nodes[0] and nodes[1]", set_path(["nodes", 0, "children"], [1, 2]))
    case("node_own_child", "nodes[2].children[0]: nodes[2] is its own child", set_path(["nodes", 2, "children"], [2]))
    case("node_child_missing", "nodes[2].children[0]: nodes[7] does not exist", set_path(["nodes", 2, "children"], [7]))
    case("node_child_negative", "nodes[2].children[0]: -1 is not a valid nodes index", set_path(["nodes", 2, "children"], [-1]))
    case("node_mesh_missing", "nodes[2].mesh: meshes[3] does not exist", set_path(["nodes", 2, "mesh"], 3))
    case("node_matrix_short", "nodes[2].matrix is not an array of 16 numbers", set_path(["nodes", 2, "matrix"], [1, 0, 0]))
    case("node_rotation_string", "nodes[2].rotation holds a non-number", set_path(["nodes", 2, "rotation"], [0, 0, 0, "1"]))
    case("node_weights_count", "nodes[0].weights has 3 entries, its mesh has 2 morph targets",
         set_path(["nodes", 0, "weights"], [0, 0, 0]))
    # Scenes.
    case("scene_node_missing", "scenes[0].nodes[1]: nodes[9] does not exist", set_path(["scenes", 0, "nodes"], [0, 9]))
    case("scene_node_not_root", "scenes[0].nodes[1]: nodes[1] is not a root node (it is a child of nodes[0])",
         set_path(["scenes", 0, "nodes"], [0, 1]))
    case("scene_index_missing", "scene: scenes[2] does not exist", set_path(["scene"], 2))
    # Meshes.
    case("mesh_no_primitives", "meshes[0].primitives is missing or empty", set_path(["meshes", 0, "primitives"], []))
    case("mesh_attribute_missing_accessor", "meshes[0].primitives[0].attributes.POSITION: accessors[40] does not exist",
         set_path(["meshes", 0, "primitives", 0, "attributes", "POSITION"], 40))
    case("mesh_attribute_count", "meshes[0].primitives[0].attributes.TEXCOORD_0 has 6 elements, POSITION has 3",
         set_path(["meshes", 0, "primitives", 0, "attributes", "TEXCOORD_0"], 5))
    case("mesh_target_count", "meshes[0].primitives[0].targets[1].POSITION has 6 elements, the base has 3",
         set_path(["meshes", 0, "primitives", 0, "targets", 1, "POSITION"], 5))
    case("mesh_weights_count", "meshes[0].weights has 1 entries for 2 morph targets", set_path(["meshes", 0, "weights"], [0]))
    case("mesh_mode", "meshes[0].primitives[0].mode 9 is not 0..6", set_path(["meshes", 0, "primitives", 0, "mode"], 9))
    def index_out_of_range(doc, data):
        struct.pack_into("<H", data, doc["bufferViews"][1]["byteOffset"] + 2, 7)
    case("indices_out_of_range", "meshes[0].primitives[0].indices: accessors[1] value 1 is 7, the primitive has 3 vertices",
         index_out_of_range)
    case("indices_float", "meshes[0].primitives[0].indices: accessors[4] is not a SCALAR of unsigned",
         set_path(["meshes", 0, "primitives", 0, "indices"], 4))
    # Skins.
    case("skin_joint_missing", "skins[0].joints[1]: nodes[8] does not exist", set_path(["skins", 0, "joints"], [1, 8]))
    case("skin_joint_twice", "skins[0].joints[1]: nodes[1] is listed twice", set_path(["skins", 0, "joints"], [1, 1]))
    case("skin_no_joints", "skins[0].joints is missing or empty", set_path(["skins", 0, "joints"], []))
    case("skin_inverse_bind_count", "skins[0].inverseBindMatrices: accessors[7] has 2 matrices for 3 joints",
         set_path(["skins", 0, "joints"], [0, 1, 2]))
    case("skin_inverse_bind_type", "skins[0].inverseBindMatrices: accessors[6] is not a float MAT4",
         set_path(["skins", 0, "inverseBindMatrices"], 6))
    global skinned_joints

    def skinned_joints(joint_values):
        def mutate(doc, data):
            while len(data) % 4:
                data.append(0)
            doc["bufferViews"].append({"buffer": 0, "byteOffset": len(data), "byteLength": 12})
            data += bytes(joint_values)
            doc["bufferViews"].append({"buffer": 0, "byteOffset": len(data), "byteLength": 48})
            data += floats([1, 0, 0, 0] * 3)
            n = len(doc["bufferViews"])
            doc["accessors"].append({"bufferView": n - 2, "count": 3, "type": "VEC4", "componentType": 5121})
            doc["accessors"].append({"bufferView": n - 1, "count": 3, "type": "VEC4", "componentType": 5126})
            attributes = doc["meshes"][0]["primitives"][0]["attributes"]
            attributes["JOINTS_0"] = len(doc["accessors"]) - 2
            attributes["WEIGHTS_0"] = len(doc["accessors"]) - 1
            doc["nodes"][0]["skin"] = 0
        return mutate
    case("skin_joint_value_out_of_range", "meshes[0].primitives[0].attributes.JOINTS_0: joint 5 does not exist in "
         "skins[0] (2 joints), used by nodes[0]", skinned_joints([0, 0, 0, 0, 1, 0, 0, 0, 5, 0, 0, 0]))
    case("skin_skeleton_missing", "skins[0].skeleton: nodes[5] does not exist", set_path(["skins", 0, "skeleton"], 5))
    # Animation samplers: output counts for every interpolation, key times.
    case("sampler_weights_count", "animations[0].samplers[0]: output has 5 values, 2 targets x 3 keys need 6 (LINEAR",
         lambda d, b: d["accessors"][5].update(count=5))
    case("sampler_translation_count", "animations[0].samplers[1]: output has 2 values, 3 keys need 3 (LINEAR",
         lambda d, b: d["accessors"][6].update(count=2))
    case("sampler_step_count", "animations[0].samplers[1]: output has 2 values, 3 keys need 3 (STEP",
         both(set_path(["animations", 0, "samplers", 1, "interpolation"], "STEP"), lambda d, b: d["accessors"][6].update(count=2)))
    case("sampler_cubic_count", "animations[0].samplers[1]: output has 3 values, 3 x 3 keys need 9 (CUBICSPLINE",
         set_path(["animations", 0, "samplers", 1, "interpolation"], "CUBICSPLINE"))
    case("sampler_cubic_weights_count", "animations[0].samplers[0]: output has 6 values, 3 x 2 targets x 3 keys need 18",
         set_path(["animations", 0, "samplers", 0, "interpolation"], "CUBICSPLINE"))
    case("sampler_interpolation", "animations[0].samplers[1].interpolation \"SMOOTH\" is not LINEAR, STEP or CUBICSPLINE",
         set_path(["animations", 0, "samplers", 1, "interpolation"], "SMOOTH"))
    case("sampler_input_type", "animations[0].samplers[1].input: accessors[6] is not a float SCALAR",
         set_path(["animations", 0, "samplers", 1, "input"], 6))
    case("sampler_output_type", "animations[0].samplers[1].output is SCALAR, animations[0].channels[1] (translation) needs VEC3",
         set_path(["animations", 0, "samplers", 1, "output"], 4))
    case("key_times_decreasing", "animations[0].samplers[0].input: accessors[4] key time 2 (0.25) is not greater than key time 1 (0.5)",
         patch_floats(4, [0, 0.5, 0.25]))
    case("key_times_repeated", "key time 2 (0.5) is not greater than key time 1 (0.5)", patch_floats(4, [0, 0.5, 0.5]))
    case("key_times_negative", "accessors[4] key time 0 is -1 (key times are finite and non-negative)",
         patch_floats(4, [-1, 0.5, 1]))
    case("key_times_nan", "accessors[4] key time 1 is nan", patch_floats(4, [0, float("nan"), 1]))
    case("channel_sampler_missing", "animations[0].channels[1].sampler: samplers[4] does not exist",
         set_path(["animations", 0, "channels", 1, "sampler"], 4))
    case("channel_node_missing", "animations[0].channels[1].target.node: nodes[11] does not exist",
         set_path(["animations", 0, "channels", 1, "target", "node"], 11))
    case("channel_path", "animations[0].channels[1].target.path \"position\" is not translation",
         set_path(["animations", 0, "channels", 1, "target", "path"], "position"))
    case("channel_duplicate", "animations[0].channels[1]: nodes[0].weights is already animated by another channel",
         set_path(["animations", 0, "channels", 1], {"sampler": 0, "target": {"node": 0, "path": "weights"}}))
    case("channel_weights_no_targets", "animations[0].channels[1]: weights of nodes[1], which has no morph targets",
         set_path(["animations", 0, "channels", 1], {"sampler": 0, "target": {"node": 1, "path": "weights"}}))
    # Accessors, bufferViews, buffers.
    case("accessor_bufferview_missing", "accessors[4]: bufferViews[30] does not exist",
         lambda d, b: d["accessors"][4].update(bufferView=30))
    case("accessor_byteoffset_beyond", "accessors[4]: byteOffset 64 is beyond bufferViews[4]",
         lambda d, b: d["accessors"][4].update(byteOffset=64))
    case("accessor_out_of_view", "accessors[4]: 3 elements do not fit in bufferView 4",
         lambda d, b: d["accessors"][4].update(byteOffset=4))
    case("accessor_misaligned", "accessors[0]: byteOffset 2 is not a multiple of the component size 4",
         both(lambda d, b: d["accessors"][0].update(byteOffset=2), lambda d, b: d["bufferViews"][0].update(byteLength=38)))
    case("accessor_view_misaligned", "accessors[2]: bufferViews[2].byteOffset 50 + byteOffset 0 is not a multiple",
         lambda d, b: d["bufferViews"][2].update(byteOffset=50, byteLength=34) or d["accessors"][2].update(count=2))
    case("accessor_count_zero", "accessors[6]: count is 0", lambda d, b: d["accessors"][6].update(count=0))
    case("accessor_component_type", "accessors[6]: unknown componentType 5130", lambda d, b: d["accessors"][6].update(componentType=5130))
    case("accessor_type", "unknown accessor type \"VEC5\"", lambda d, b: d["accessors"][6].update(type="VEC5"))
    case("accessor_unbacked_huge", "accessors[6]: count 4000000000 without bufferView is implausibly large",
         lambda d, b: d["accessors"][6].update(count=4000000000) or d["accessors"][6].pop("bufferView"))
    case("accessor_unbacked_budget", "accessors[8]: accessors without bufferView claim 72000000 bytes in total, more "
         "than the 67108864 allowed for a", lambda d, b: d["accessors"].append(
             {"count": 6000000, "type": "VEC3", "componentType": 5126}))
    def amplified(doc, data):
        doc["accessors"].append({"count": 5000000, "type": "VEC3", "componentType": 5126})  # 60 MB of zeros
        doc["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": 8}, {"POSITION": 8}]
        doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 8
        doc["meshes"][0]["primitives"][0].pop("indices")
    case("mesh_reference_budget", "meshes[0].primitives[0]: the meshes' accessor references add up to 180000000 bytes, "
         "more than the 67108864 allowed", amplified)
    case("bufferview_stride_small", "accessors[0]: byteStride 8 does not fit the element",
         lambda d, b: d["bufferViews"][0].update(byteStride=8))
    case("bufferview_stride_unaligned", "bufferViews[0]: byteStride 14 is not a multiple of 4 in [4, 252]",
         lambda d, b: d["bufferViews"][0].update(byteStride=14))
    case("bufferview_out_of_buffer", "bufferViews[3]: range", lambda d, b: d["bufferViews"][3].update(byteLength=4000))
    case("bufferview_buffer_missing", "bufferViews[3]: buffer 2 does not exist", lambda d, b: d["bufferViews"][3].update(buffer=2))
    def sparse(indices, values_count=2):
        def mutate(doc, data):
            while len(data) % 4:
                data.append(0)
            doc["bufferViews"].append({"buffer": 0, "byteOffset": len(data), "byteLength": 4 * len(indices)})
            data += struct.pack("<%dI" % len(indices), *indices)
            doc["bufferViews"].append({"buffer": 0, "byteOffset": len(data), "byteLength": 12 * values_count})
            data += floats([0.5] * 3 * values_count)
            doc["accessors"][2]["sparse"] = {"count": len(indices),
                                             "indices": {"bufferView": len(doc["bufferViews"]) - 2, "componentType": 5125},
                                             "values": {"bufferView": len(doc["bufferViews"]) - 1}}
        return mutate
    case("sparse_index_out_of_range", "accessors[2]: sparse index 3 is out of range (count 3)", sparse([0, 3]))
    case("sparse_index_not_increasing", "accessors[2].sparse: index 1 (0) is not greater than index 0 (2)", sparse([2, 0]))
    case("sparse_count_too_large", "accessors[2].sparse: count 4 is out of range", sparse([0, 1, 2, 2], 4))
    doc, data = base_document()
    short = json.loads(embed(doc, data))
    short["buffers"][0]["byteLength"] = len(data) + 100
    case("buffer_short", "buffers[0]: data URI holds %d bytes, byteLength is %d" % (len(data), len(data) + 100),
         raw=json.dumps(short).encode())
    # asset.version.
    case("asset_version_3", "asset.version \"3.0\": glTF major version 3 is not supported", set_path(["asset", "version"], "3.0"))
    case("asset_version_1", "asset.version \"1.0\": glTF major version 1 is not supported", set_path(["asset", "version"], "1.0"))
    case("asset_min_version", "asset.minVersion \"2.1\" is newer than the supported glTF 2.0", set_path(["asset", "minVersion"], "2.1"))
    case("asset_version_text", "asset.version is missing or not \"major.minor\"", set_path(["asset", "version"], "two"))
    case("asset_missing", "\"asset\" is missing", lambda d, b: d.pop("asset"))
    # JSON itself.
    case("json_truncated", "invalid JSON", raw=embed(*base_document())[:200])
    case("json_too_deep", "the JSON nests objects and arrays deeper than 512 levels",
         raw=b'{"extras": ' + b"[" * 600 + b"]" * 600 + b", " + embed(*base_document())[1:])
    case("json_not_object", "the JSON is not an object", raw=b"[1, 2, 3]")
    # External URIs: absolute paths and file: URLs are refused whatever --root says.
    def external(uri):
        def mutate(doc, data):
            pass
        doc, data = base_document()
        doc["buffers"] = [{"byteLength": len(data), "uri": uri}]
        return json.dumps(doc, indent=1).encode()
    case("uri_absolute", "buffers[0]: absolute path /etc/hostname is refused", raw=external("/etc/hostname"))
    case("uri_file", "buffers[0]: file: URI file:///etc/hostname is refused", raw=external("file:///etc/hostname"))
    case("uri_remote", "buffers[0]: URI https://example.com/a.bin is not supported", raw=external("https://example.com/a.bin"))
    case("uri_directory", "is not a regular file", raw=external("."))
    case("uri_missing_file", "does not exist", raw=external("no_such_buffer.bin"))
    # GLB containers.
    doc, data = base_document()
    good = glb(doc, data)
    case("glb_truncated", "GLB header length", raw=good[:-8])
    case("glb_version_1", "GLB version 1 is not supported", raw=good[:4] + struct.pack("<I", 1) + good[8:])
    case("glb_chunk_overrun", "GLB chunk 1 length", raw=good[:20 + struct.unpack_from("<I", good, 12)[0]] +
         struct.pack("<I", 1 << 20) + good[24 + struct.unpack_from("<I", good, 12)[0]:])
    json_length = struct.unpack_from("<I", good, 12)[0]
    case("glb_first_chunk_bin", "GLB first chunk is not JSON", raw=good[:16] + struct.pack("<I", 0x004E4942) + good[20:])
    case("glb_no_bin", "buffers[0] has no uri and there is no GLB BIN chunk", raw=glb(doc, data, bin_chunk=False))
    case("glb_two_json", "GLB chunk 1 is a second JSON chunk",
         raw=struct.pack("<III", 0x46546C67, 2, 12 + 2 * (8 + json_length)) + good[12:20 + json_length] * 2)
    case("glb_chunk_header_truncated", "GLB chunk 2 header is truncated",
         raw=good[:8] + struct.pack("<I", len(good) + 4) + good[12:] + b"\0\0\0\0")
    case("glb_unaligned_chunk", "GLB chunk 0 length 3 is not a multiple of 4",
         raw=struct.pack("<IIIII", 0x46546C67, 2, 12 + 8 + 3, 3, 0x4E4F534A) + b"{} ")
    # Extensions we cannot honour: "unsupported input", exit 3.
    case("extension_required_unknown", "requires extension KHR_unknown_thing",
         both(set_path(["extensionsUsed"], ["KHR_unknown_thing"]), set_path(["extensionsRequired"], ["KHR_unknown_thing"])),
         exit_code=3, commands="compress")  # decompress, info and compare pass such files through

    if os.path.isdir(OUT):
        shutil.rmtree(OUT)
    os.makedirs(OUT)
    with open(os.path.join(OUT, "expected.tsv"), "w") as manifest:
        manifest.write("# file\texit code\tmessage fragment\tcommands that must refuse the file (all: compress, "
                       "decompress, info, compare)\n")
        for name, exit_code, fragment, raw, commands in CASES:
            ext = ".glb" if raw[:4] == b"glTF" else ".gltf"
            with open(os.path.join(OUT, name + ext), "wb") as f:
                f.write(raw)
            manifest.write("%s%s\t%d\t%s\t%s\n" % (name, ext, exit_code, fragment, commands))
    # The valid base document, for the checker (it must compress) and as a fuzzer seed.
    os.makedirs(os.path.join(OUT, "valid"))
    with open(os.path.join(OUT, "valid", "base.gltf"), "wb") as f:
        f.write(embed(doc, data))
    with open(os.path.join(OUT, "valid", "base.glb"), "wb") as f:
        f.write(good)
    doc, data = base_document()
    skinned_joints([0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0])(doc, data)
    with open(os.path.join(OUT, "valid", "skinned.gltf"), "wb") as f:
        f.write(embed(doc, data))
    print("wrote %d cases to %s" % (len(CASES), OUT))


if __name__ == "__main__":
    main()
