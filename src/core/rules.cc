#include "quadtune/core/rules.hpp"

namespace quadtune {

RuleCheck check_number(const std::string& field, double value, const Range& range) {
  if (range.contains(value)) return std::nullopt;
  return RuleViolation{field, "value " + describe_value(value) + " is out of range: " + range.describe()};
}

RuleCheck check_integer(const std::string& field, long value, long lo, long hi) {
  if (value >= lo && value <= hi) return std::nullopt;
  return RuleViolation{field, "value " + std::to_string(value) + " is out of range: must be an integer in [" +
                                  std::to_string(lo) + ", " + std::to_string(hi) + "]"};
}

}  // namespace quadtune
