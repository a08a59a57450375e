#pragma once
// The rules of an options struct live in one function, `validate()`, that returns the first rule
// the values break (the way Ceres' Solver::Options::IsValid does). The file readers, the command
// line's overrides, the tests and the benchmarks all call it, so a file and the command line
// accept exactly the same values. A field is named as in the file format.
#include <optional>
#include <string>

#include "quadtune/core/strict_json.hpp"

namespace quadtune {

struct RuleViolation {
  std::string field;    // the key in the file format, e.g. "cvode_rtol"
  std::string message;  // "value 0.5 is out of range: must be in [1e-14, 0.01]"
};
using RuleCheck = std::optional<RuleViolation>;

// Finite and inside `range` (NaN and infinities break every range).
// The allowed values of an integer option, [lo, hi].
struct IntegerRange {
  long lo;
  long hi;
};

RuleCheck check_number(const std::string& field, double value, const Range& range);
RuleCheck check_integer(const std::string& field, long value, long lo, long hi);
inline RuleCheck check_integer(const std::string& field, long value, IntegerRange range) {
  return check_integer(field, value, range.lo, range.hi);
}

// Reports a broken rule of a section read by `reader` at the field's JSON path.
inline void enforce(const RuleCheck& check, const JsonReader& reader) {
  if (check) reader.fail(check->field, check->message);
}

}  // namespace quadtune
