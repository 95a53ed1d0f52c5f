#include "gltf/json_number.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

namespace tdct::gltf {

nlohmann::json float_json(float value) {
  if (!std::isfinite(value)) throw std::invalid_argument("float_json: value is not finite");
  char text[64];
  const auto result = std::to_chars(text, text + sizeof(text) - 1, value);  // shortest round-trip binary32 form
  *result.ptr = '\0';
  // An integer written without exponent is shortest as a JSON integer ("2", not "2.0"); -0 stays a double.
  if (!std::strpbrk(text, ".e") && !(value == 0 && std::signbit(value)))
    return nlohmann::json(static_cast<int64_t>(value));
  // The decimal has at most 9 significant digits, so the nearest double prints back as the same decimal.
  return nlohmann::json(std::strtod(text, nullptr));
}

nlohmann::json float_array_json(const float* values, size_t count) {
  nlohmann::json out = nlohmann::json::array();
  for (size_t i = 0; i < count; ++i) out.push_back(float_json(values[i]));
  return out;
}

namespace {

void append_double(std::string& out, double value) {
  if (!std::isfinite(value)) {  // as nlohmann writes them
    out += "null";
    return;
  }
  char text[64];
  const auto end = std::to_chars(text, text + sizeof(text), value).ptr;  // shortest round-trip binary64 form
  out.append(text, end);
  if (!std::memchr(text, '.', size_t(end - text)) && !std::memchr(text, 'e', size_t(end - text))) out += ".0";
}

void append_indent(std::string& out, int indent, int depth) {
  if (indent < 0) return;
  out += '\n';
  out.append(size_t(indent) * size_t(depth), ' ');
}

void append_json(std::string& out, const nlohmann::json& value, int indent, int depth) {
  switch (value.type()) {
    case nlohmann::json::value_t::object: {
      if (value.empty()) {
        out += "{}";
        return;
      }
      out += '{';
      bool first = true;
      for (auto it = value.begin(); it != value.end(); ++it) {
        if (!first) out += ',';
        first = false;
        append_indent(out, indent, depth + 1);
        out += nlohmann::json(it.key()).dump();  // nlohmann's string escapes
        out += indent < 0 ? ":" : ": ";
        append_json(out, it.value(), indent, depth + 1);
      }
      append_indent(out, indent, depth);
      out += '}';
      return;
    }
    case nlohmann::json::value_t::array: {
      if (value.empty()) {
        out += "[]";
        return;
      }
      out += '[';
      for (size_t i = 0; i < value.size(); ++i) {
        if (i) out += ',';
        append_indent(out, indent, depth + 1);
        append_json(out, value[i], indent, depth + 1);
      }
      append_indent(out, indent, depth);
      out += ']';
      return;
    }
    case nlohmann::json::value_t::number_float:
      append_double(out, value.get<double>());
      return;
    default:  // strings, integers, booleans, null, binary: nlohmann's own text
      out += value.dump();
      return;
  }
}

}  // namespace

std::string dump_json(const nlohmann::json& value, int indent) {
  std::string out;
  append_json(out, value, indent, 0);
  return out;
}

double round_significant(double value, int digits) {
  if (!std::isfinite(value) || value == 0) return value;
  char text[64];
  std::snprintf(text, sizeof(text), "%.*g", digits, value);
  return std::strtod(text, nullptr);
}

}  // namespace tdct::gltf
