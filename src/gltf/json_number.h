// JSON text for glTF files. Values that are binary32 in the file (accessor min/max, key times) widened to double
// print with 17 digits ("26.682174682617188"); float_json() stores instead the double nearest to the float's
// shortest round-trip decimal ("26.682175"), and dump_json() prints every double in its shortest round-trip form
// (std::to_chars; nlohmann's own printer often falls back to 17 digits, e.g. 25.930199 as 25.930199000000002).
#pragma once
#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

namespace tdct::gltf {

// The float as a JSON number printed in the fewest significant digits that parse back to exactly `value` as
// binary32 (an integer when it is one, e.g. 2 and not 2.0; -0 stays -0.0). `value` must be finite.
nlohmann::json float_json(float value);

// An array of float_json values.
nlohmann::json float_array_json(const float* values, size_t count);

// The JSON text of `value`, as nlohmann's dump(indent) writes it (same key order, spacing and string escapes),
// except that floating-point numbers take the fewest digits that parse back to the same double (integral ones
// keep a ".0", so they read back as floating-point). Throws nlohmann's type_error on invalid UTF-8 strings.
std::string dump_json(const nlohmann::json& value, int indent = -1);

// `value` rounded to `digits` significant digits, for reported figures (errors, diagonals) that are not data.
double round_significant(double value, int digits);

}  // namespace tdct::gltf
