// Whole files (issue 16): exporters often give every sampler of an animation its own key-time accessor although
// most hold the same times (RobotExpressive: 221 input accessors, 14 distinct). Each costs an accessor in the
// JSON (with the min/max the spec requires on sampler inputs), its data, and a key-time track in the keyed-track
// stream. Sharing one accessor between the samplers that have the same times is what the glTF spec allows and
// what gltfpack writes.
#pragma once
#include <cstdint>

#include "gltf/document.h"

namespace tdct::gltf {

struct SharedKeyTimes {
  uint32_t removed_accessors = 0;  // duplicate key-time accessors the samplers no longer use, taken out
  bool skipped_unknown_extension = false;  // an extension that could name accessors: nothing renumbered
};

// Points every sampler of an animation whose input holds exactly the same key times (bytes, count) as an earlier
// input of the same animation at that earlier accessor, and removes the accessors that leave unreferenced,
// renumbering every accessor reference (meshes, skins, animations). Only accessors the samplers of one animation
// alone use, without a name, extras or extensions of their own, are merged, so nothing the user wrote is lost;
// sharing stays within an animation (the keyed-track stream codes one animation's accessors). A file with an
// extension that might name accessors (any not known to this function) is left as it is.
SharedKeyTimes share_identical_key_times(Document& doc);

}  // namespace tdct::gltf
