#include "quadtune/io/gain_export.hpp"

#include <charconv>
#include <cstdio>
#include <set>
#include <sstream>
#include <stdexcept>

#include "quadtune/runtime/gain_set_file.hpp"

namespace quadtune {
namespace {

using Json = nlohmann::ordered_json;

// The shortest text that reads back as the same double (or float): std::to_chars.
std::string shortest(double value, ExportScalar scalar) {
  char buffer[64];
  const auto r = scalar == ExportScalar::float32 ? std::to_chars(buffer, buffer + sizeof buffer, static_cast<float>(value))
                                                 : std::to_chars(buffer, buffer + sizeof buffer, value);
  if (r.ec != std::errc()) throw std::logic_error("export: a number has no text form");
  std::string text(buffer, r.ptr);
  // A floating literal in C++ and YAML alike needs a point: 1 -> 1.0, 1e-05 -> 1.0e-05.
  if (text.find('.') == std::string::npos) {
    const std::size_t e = text.find('e');
    text.insert(e == std::string::npos ? text.size() : e, ".0");
  }
  return text;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

const std::set<std::string>& cpp_keywords() {
  static const std::set<std::string> words = {
      "alignas", "alignof", "and", "asm", "auto", "bool", "break", "case", "catch", "char", "class", "const",
      "constexpr", "continue", "default", "delete", "do", "double", "else", "enum", "explicit", "export",
      "extern", "false", "float", "for", "friend", "goto", "if", "inline", "int", "long", "mutable",
      "namespace", "new", "not", "operator", "or", "private", "protected", "public", "register", "return",
      "short", "signed", "sizeof", "static", "struct", "switch", "template", "this", "throw", "true", "try",
      "typedef", "typename", "union", "unsigned", "using", "virtual", "void", "volatile", "while", "xor",
      // C++11 to C++20, and the alternative tokens the list above lacked
      "and_eq", "bitand", "bitor", "char8_t", "char16_t", "char32_t", "co_await", "co_return", "co_yield", "compl",
      "concept", "const_cast", "consteval", "constinit", "decltype", "dynamic_cast", "noexcept", "not_eq", "nullptr",
      "or_eq", "reinterpret_cast", "requires", "static_assert", "static_cast", "thread_local", "typeid", "wchar_t",
      "xor_eq"};
  return words;
}

// A JSON key as a member name (keys are identifiers; a keyword gets a trailing underscore).
std::string member(const std::string& key) {
  if (!is_identifier(key)) throw std::logic_error("export: key " + key + " is not an identifier");
  return cpp_keywords().count(key) ? key + "_" : key;
}

// Every number of the tree (but the provenance record's) rounded to the nearest float.
void round_numbers(Json& j) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key() != "provenance") round_numbers(it.value());
  } else if (j.is_array()) {
    for (Json& e : j) round_numbers(e);
  } else if (j.is_number_float()) {
    j = static_cast<double>(static_cast<float>(j.get<double>()));
  }
}

// The C++ types, initialiser and field visits of one JSON object, recursively.
class HeaderWriter {
 public:
  explicit HeaderWriter(ExportScalar scalar) : scalar_(scalar) {}

  // Declares the struct for `object` (nested structs first) and returns its name.
  std::string declare(const Json& object, const std::string& type) {
    std::ostringstream body;
    for (auto it = object.begin(); it != object.end(); ++it) {
      const Json& v = it.value();
      const std::string name = member(it.key());
      if (v.is_object()) {
        body << "  " << declare(v, type + "_" + it.key()) << " " << name << ";\n";
      } else if (v.is_array()) {
        body << "  " << element_type(v, it.key()) << " " << name << "[" << v.size() << "];\n";
      } else if (!v.is_null()) {
        body << "  " << scalar_type(v) << " " << name << ";\n";
      }
    }
    types_ << "struct " << type << " {\n" << body.str() << "};\n\n";
    return type;
  }

  // The brace initialiser of `object`, with each field named in a comment.
  std::string initialiser(const Json& object, const std::string& indent) const {
    std::ostringstream out;
    out << "{\n";
    for (auto it = object.begin(); it != object.end(); ++it) {
      const Json& v = it.value();
      if (v.is_null()) continue;
      out << indent << "  ";
      if (v.is_object()) {
        out << initialiser(v, indent + "  ");
      } else if (v.is_array()) {
        out << "{";
        for (std::size_t i = 0; i < v.size(); ++i) out << (i ? ", " : "") << value(v[i]);
        out << "}";
      } else {
        out << value(v);
      }
      out << ",  // " << it.key() << "\n";
    }
    out << indent << "}";
    return out.str();
  }

  // f(pointer, value) lines for every field of `object`, the member path `access` (c.a.b).
  void visits(const Json& object, const std::string& pointer, const std::string& access, std::ostringstream& out) const {
    for (auto it = object.begin(); it != object.end(); ++it) {
      const Json& v = it.value();
      const std::string p = pointer + "/" + it.key();
      const std::string a = access + "." + member(it.key());
      if (v.is_object() && v.empty()) {
        out << "  f(\"" << p << "\", " << a << ");\n";  // an empty struct: an empty object
      } else if (v.is_object()) {
        visits(v, p, a, out);
      } else if (v.is_array()) {
        for (std::size_t i = 0; i < v.size(); ++i)
          out << "  f(\"" << p << "/" << i << "\", " << a << "[" << i << "]);\n";
      } else if (v.is_null()) {
        out << "  f(\"" << p << "\", nullptr);\n";
      } else {
        out << "  f(\"" << p << "\", " << a << ");\n";
      }
    }
  }

  std::string types() const { return types_.str(); }

 private:
  std::string scalar_type(const Json& v) const {
    if (v.is_string()) return "const char*";
    if (v.is_boolean()) return "bool";
    if (v.is_number_integer()) return "long";
    if (v.is_number_float()) return "Scalar";
    throw std::logic_error("export: unexpected JSON value " + v.dump());
  }
  std::string element_type(const Json& array, const std::string& key) const {
    if (array.empty()) throw std::logic_error("export: empty array " + key);
    const std::string t = scalar_type(array.front());
    for (const Json& e : array)
      if (e.is_object() || e.is_array() || e.is_null() || scalar_type(e) != t)
        throw std::logic_error("export: array " + key + " is not homogeneous");
    return t;
  }
  std::string value(const Json& v) const {
    if (v.is_string()) return quoted(v.get<std::string>());
    if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
    if (v.is_number_integer()) return std::to_string(v.get<long long>()) + "L";
    const std::string text = shortest(v.get<double>(), scalar_);
    return scalar_ == ExportScalar::float32 ? text + "f" : text;
  }

  ExportScalar scalar_;
  std::ostringstream types_;
};

void yaml_tree(const Json& object, const std::string& indent, std::ostringstream& out) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    const Json& v = it.value();
    if (v.is_null()) continue;  // ROS 2 parameters have no null
    out << indent << it.key() << ":";
    if (v.is_object()) {
      out << "\n";
      yaml_tree(v, indent + "  ", out);
      continue;
    }
    auto scalar = [](const Json& e) {
      if (e.is_string()) return quoted(e.get<std::string>());
      if (e.is_boolean()) return std::string(e.get<bool>() ? "true" : "false");
      if (e.is_number_integer()) return std::to_string(e.get<long long>());
      return shortest(e.get<double>(), ExportScalar::float64);
    };
    if (v.is_array()) {
      out << " [";
      for (std::size_t i = 0; i < v.size(); ++i) out << (i ? ", " : "") << scalar(v[i]);
      out << "]\n";
    } else {
      out << " " << scalar(v) << "\n";
    }
  }
}

// What the exported files say in their opening comment.
std::string provenance_lines(const GainSet& set, const std::string& prefix) {
  const Json record = set.provenance.export_json.empty() ? Json::object() : Json::parse(set.provenance.export_json);
  std::ostringstream out;
  out << prefix << to_string(set.type) << " gain set, " << (set.mode == FlightMode::position ? "position" : "attitude")
      << " mode, for " << set.nominal.name << " at " << shortest(set.control_rate_hz, ExportScalar::float64) << " Hz\n";
  out << prefix << "problem: " << set.provenance.problem << " (SHA-256 " << set.provenance.problem_sha256 << ")\n";
  if (!record.empty()) {
    out << prefix << "exported by " << record.value("tool", "") << " from " << record.value("gain_set_file", "")
        << " (SHA-256 " << record.value("gain_set_sha256", "") << ")\n";
    const Json& validation = record.at("validation");
    out << prefix << "validation: " << validation.value("verdict", "none");
    if (validation.value("file", "") != "")
      out << " over " << validation.value("scenarios", 0L) << " scenarios, record " << validation.value("file", "")
          << " (SHA-256 " << validation.value("sha256", "") << ")";
    out << "\n";
    if (validation.contains("evidence")) {
      const Json& e = validation.at("evidence");
      char line[320];
      std::snprintf(line, sizeof line,
                    "evidence: %ld of %ld scenarios failed: a scenario fails with probability at most %.3g at %.0f %% "
                    "confidence (Clopper-Pearson); %s asks at most %.3g\n",
                    e.value("failed_scenarios", 0L), validation.value("scenarios", 0L),
                    e.value("failure_probability_bound", 1.0), 100.0 * e.value("confidence", 0.0),
                    e.value("required_by", std::string()).c_str(), e.value("required_bound", 0.0));
      out << prefix << line;
    }
    if (record.value("forced", false))
      out << prefix << "FORCED: exported with --force, without a passing validation record for this gain set\n";
    if (record.value("snapped", false))
      out << prefix << "SNAPPED: exponents moved to odd ratios h/n; these are not the validated gains\n";
  }
  return out.str();
}

}  // namespace

bool is_identifier(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool letter = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
    if (!(letter || (i > 0 && c >= '0' && c <= '9'))) return false;
  }
  return true;
}

bool is_namespace_name(const std::string& name) {
  if (!is_identifier(name) || cpp_keywords().count(name) || name == "quadtune" || name == "posix") return false;
  // Reserved to the implementation: std and stdN, a leading underscore (at global scope), a "__".
  const bool std_n = name.rfind("std", 0) == 0 && name.find_first_not_of("0123456789", 3) == std::string::npos;
  return !std_n && name[0] != '_' && name.find("__") == std::string::npos;
}

nlohmann::ordered_json ExportRecord::to_json() const {
  Json j;
  j["tool"] = tool;
  j["gain_set_file"] = gain_set_file;
  j["gain_set_sha256"] = gain_set_sha256;
  j["validation"] = {{"verdict", verdict}, {"file", validation_file}, {"sha256", validation_sha256},
                     {"scenarios", validated_scenarios}};
  if (!required_by.empty())
    j["validation"]["evidence"] = {{"failed_scenarios", failed_scenarios},
                                   {"failure_probability_bound", failure_probability_bound},
                                   {"confidence", confidence},
                                   {"required_bound", required_bound},
                                   {"required_by", required_by}};
  j["forced"] = forced;
  j["snapped"] = snapped;
  j["snapped_from_sha256"] = snapped_from_sha256;
  return j;
}

GainSet with_export_record(GainSet set, const ExportRecord& record) {
  set.provenance.export_json = record.to_json().dump();
  return set;
}

GainSet rounded_to(const GainSet& set, ExportScalar scalar) {
  if (scalar == ExportScalar::float64) return set;
  Json j = gain_set_to_json(set);
  round_numbers(j);
  return read_gain_set(nlohmann::json::parse(j.dump()), "the gain set rounded to float");
}

std::string cpp_header_text(const GainSet& set, ExportScalar scalar, const std::string& name) {
  if (!is_namespace_name(name)) throw std::logic_error("export: bad namespace " + name);
  GainSet copy = rounded_to(set, scalar);
  copy.provenance.tuning_json.clear();  // the tuning record stays in the JSON; the header keeps its hashes
  const Json json = gain_set_to_json(copy);
  HeaderWriter writer(scalar);
  writer.declare(json, "Config");
  std::ostringstream visits;
  writer.visits(json, "", "c", visits);
  std::ostringstream out;
  out << "// " << name << ": a quadtune controller configuration for firmware without a file system.\n"
      << provenance_lines(copy, "// ")
      << "// Written by `quadtune export --format cpp-header` (docs/formats.md §8): do not edit by hand.\n"
      << "// Scalar: " << (scalar == ExportScalar::float32 ? "float (each value rounded to the nearest float)"
                                                            : "double (each value exact)")
      << ". Needs C++17 and the standard library only.\n"
      << "// The runtime's configuration, with quadtune's runtime library included first\n"
      << "// (quadtune/runtime/exported_gain_set.hpp), which checks every rule of the gain-set format:\n"
      << "//   const quadtune::GainSet set = " << name << "::to_runtime<quadtune::GainSet>();\n"
      << "#pragma once\n\n"
      << "#include <cstddef>\n\n"
      << "namespace " << name << " {\n\n"
      << "using Scalar = " << (scalar == ExportScalar::float32 ? "float" : "double") << ";\n\n"
      << writer.types()
      << "inline constexpr Config kConfig = " << writer.initialiser(json, "") << ";\n\n"
      << "// Calls f(json_pointer, value) for every field of the gain-set format, in file order.\n"
      << "template <typename F>\n"
      << "void for_each_field(const Config& c, F&& f) {\n"
      << visits.str() << "}\n\n"
      << "template <typename RuntimeConfig>\n"
      << "RuntimeConfig to_runtime() {\n"
      << "  return from_exported_fields(static_cast<RuntimeConfig*>(nullptr),\n"
      << "                              [](auto&& f) { for_each_field(kConfig, f); }, \"" << name
      << " (exported header)\");\n"
      << "}\n\n"
      << "}  // namespace " << name << "\n";
  return out.str();
}

std::string ros2_params_text(const GainSet& set, const std::string& node) {
  if (!is_identifier(node)) throw std::logic_error("export: bad node name " + node);
  GainSet copy = set;
  copy.provenance.tuning_json.clear();
  std::ostringstream out;
  out << provenance_lines(copy, "# ")
      << "# Written by `quadtune export --format ros2-params` (docs/formats.md §8): a ROS 2 parameter file.\n"
      << node << ":\n  ros__parameters:\n";
  yaml_tree(gain_set_to_json(copy), "    ", out);
  return out.str();
}

}  // namespace quadtune
