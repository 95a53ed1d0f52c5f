// `compress --bake-skin`: skinned primitives become morph-target key-frame animations, the form the TDCT path
// compresses (../shared/corpus/classic/cow.glb's layout).
//
// For every node of the default scene that carries both a mesh and a skin, every primitive of its mesh is
// evaluated as a loader shows it (scene::SceneEvaluator: hierarchy, samplers, morphs, skinning) at the key
// times that move it, for every animation, and rewritten in the node's own space (the inverse of the node's
// world matrix at that pose), so that after the skin is removed the loader shows the same world positions:
//   - all animations' frames are concatenated into one target list (a mesh has one target list, and one node
//     cannot switch meshes per animation without another extension); frame 0 = animation 0's first key is the
//     base, every other frame f is target f - 1 (POSITION delta, and NORMAL delta when the primitive has normals);
//   - each animation gets one STEP weights channel on the node with one key per baked frame of that animation,
//     one-hot on that frame's target (all zeros for the base). The outputs are sparse accessors (zeros plus the
//     one 1.0 per key): dense one-hot weights would grow with the square of the total frame count;
//   - node.skin, node.weights, mesh.weights, extras.targetNames, JOINTS_n / WEIGHTS_n and the old morph targets
//     of the baked primitives are removed, as are weights channels that targeted the node (they would no longer
//     match the target count) and skins no node uses any more. Accessors left unreferenced lose their data.
//   - Everything else is kept: the skeleton nodes and all their TRS channels (still valid, cheap, and they may
//     carry other meshes or application attachments), other animations and non-skinned meshes.
// Between keys the baked mesh holds the last key's pose (STEP), as the key-frame form does. Without an animation
// the mesh is baked in its static pose, without targets. TANGENT is not baked (it keeps the bind-pose values).
#pragma once
#include <string>
#include <vector>

#include "gltf/document.h"

namespace tdct::gltf {

struct BakeSkinResult {
  int nodes_baked = 0;
  int primitives_baked = 0;
  int frames = 0;  // the most frames (base + targets) of one baked mesh
  std::vector<std::string> warnings;
};

// Rewrites `doc` in place. Throws ConvertError: kExitBadInput on an inconsistent skin or animation or non-finite
// results, kExitUnsupported on a mesh shared by several nodes of which one is skinned, a singular node matrix, or
// more frames than a TDCT stream holds.
BakeSkinResult bake_skins(Document& doc);

}  // namespace tdct::gltf
