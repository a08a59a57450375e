#pragma once
// What `quadtune export` writes (docs/formats.md §8): a gain set as the runtime's JSON, as a
// self-contained C++ header for firmware without a file system, or as a ROS 2 parameter file, each
// carrying the export record (provenance.export: the gain set's and its validation record's
// SHA-256, the verdict, whether the gate was forced, whether odd ratios were snapped).
#include <string>

#include <nlohmann/json.hpp>

#include "quadtune/runtime/gains.hpp"

namespace quadtune {

enum class ExportScalar { float32, float64 };

struct ExportRecord {
  std::string tool;             // "quadtune 0.1.0 (<commit>)"
  std::string gain_set_file;    // as given
  std::string gain_set_sha256;  // of the file's bytes
  std::string validation_file;  // empty: none given
  std::string validation_sha256;
  std::string verdict = "none";  // the record's verdict: pass, fail, or none
  long validated_scenarios = 0;
  // The record's evidence (validation.json "evidence") and the bound the gate applied to it: the
  // record's failure_probability requirement, else the gate's default (docs/formats.md §8).
  long failed_scenarios = 0;
  double failure_probability_bound = 1.0;
  double confidence = 0.95;
  double required_bound = 0.05;
  std::string required_by;  // empty: no record was read
  bool forced = false;  // exported without a passing record for this gain set (--force)
  bool snapped = false; // exponents moved to odd ratios h/n (--snap): not the validated gains
  std::string snapped_from_sha256;

  nlohmann::ordered_json to_json() const;
};

// The gain set with provenance.export set to the record.
GainSet with_export_record(GainSet set, const ExportRecord& record);

// The gain set's values rounded to the scalar type (float: each number rounded to the nearest
// float, as firmware holds them).
GainSet rounded_to(const GainSet& set, ExportScalar scalar);

// A header for C++17 and later that includes nothing beyond the standard library: namespace `name`
// holds Scalar, the aggregate types, `inline constexpr Config kConfig`, for_each_field(config, f)
// and to_runtime<quadtune::GainSet>() (runtime/exported_gain_set.hpp). Doubles print with 17
// significant digits (round trip exact), floats with 9.
std::string cpp_header_text(const GainSet& set, ExportScalar scalar, const std::string& name);

// A ROS 2 parameter file: `node: ros__parameters:` with the gain set's fields as nested parameters
// (doubles always with a decimal point, homogeneous arrays), the export record under provenance.
std::string ros2_params_text(const GainSet& set, const std::string& node);

// Whether `name` is a C++ identifier that is not a keyword we would break (namespace or node names).
bool is_identifier(const std::string& name);
// Whether `name` may name the header's namespace: an identifier that is no C++ keyword, not std
// (nor stdN), posix or quadtune (the runtime's own), and not reserved (a leading '_', a "__").
bool is_namespace_name(const std::string& name);

}  // namespace quadtune
