#pragma once
// The format of a JSON object as data: its keys, each with its kind and rule (a Range, integer
// bounds, the allowed strings, an array length, required or optional), and the keys that exist
// only when another key has a given value (a discriminated union: "type": "wind" brings the wind's
// keys). Each loader states its formats once, in a table beside the function that reads them, and
// reads through a JsonReader bound to the table (core/strict_json.hpp): the reader applies the
// table's rule to every key, and json_schema() writes the same table as a JSON Schema (draft
// 2020-12), which `quadtune schema` prints (docs/formats.md, "Schemas"). Rules between values that
// a schema cannot state (the triangle inequality of inertia, say) stay in the loader's code and are
// named in the format's description.
#include <cstddef>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "quadtune/core/strict_json.hpp"

namespace quadtune {

enum class FieldKind {
  constant,  // a string that must equal `choices[0]` (a format tag)
  string,    // any string; min_items > 0: at least that many characters
  choice,    // a string from `choices`
  boolean,
  integer,   // an integer literal in [lo, hi]
  number,    // a finite number within `range`
  numbers,   // an array of numbers within `range`
  integers,  // an array of integer values in [lo, hi]
  strings,   // an array of strings (from `choices` when given)
  object,    // an object of format `format`
  objects,   // an array of objects of format `format`
  raw,       // a value the loader reads itself, of shape `raw`
};

// The shapes of a raw value, checked by the reader.
enum class RawShape { any, null_or_object, non_empty_array };

struct ObjectFormat;
using FormatPtr = std::shared_ptr<const ObjectFormat>;

struct FieldFormat {
  std::string key;
  FieldKind kind = FieldKind::number;
  std::string description;  // for people: meaning and unit
  bool required = true;
  Range range = Range::any();          // number, numbers
  long lo = 0, hi = 0;                 // integer, integers
  std::vector<std::string> choices;    // constant, choice, strings
  std::size_t size = 0;                // arrays: exactly this many elements (0: any)
  std::string size_message;            // the message when the length differs ({got}: the length)
  std::size_t min_items = 0;           // arrays: at least this many; string: at least this many characters
  std::string min_message;             // the message when shorter ({got}: the length), or of a raw value's shape
  FormatPtr format;                    // object, objects
  RawShape raw = RawShape::any;        // raw
};

// Keys that exist when `key` has the value `equals` (or, without a value, when `key` is present,
// or absent if `absent`).
struct FormatCase;

struct ObjectFormat {
  std::string name;         // its name under "$defs" when several places use it; empty: written inline
  std::string description;
  std::vector<FieldFormat> fields;
  std::vector<FormatCase> cases;

  explicit ObjectFormat(std::string description = "", std::string name = "");

  // Adding a key (each returns *this, so a table reads as one expression).
  ObjectFormat& constant(const std::string& key, const std::string& value, const std::string& description);
  ObjectFormat& string(const std::string& key, const std::string& description);
  ObjectFormat& non_empty_string(const std::string& key, const std::string& description);
  ObjectFormat& choice(const std::string& key, std::vector<std::string> allowed, const std::string& description);
  ObjectFormat& boolean(const std::string& key, const std::string& description);
  ObjectFormat& integer(const std::string& key, long lo, long hi, const std::string& description);
  ObjectFormat& number(const std::string& key, const Range& range, const std::string& description);
  ObjectFormat& numbers(const std::string& key, std::size_t size, const Range& range, const std::string& description);
  ObjectFormat& integers(const std::string& key, std::size_t size, long lo, long hi, const std::string& description);
  ObjectFormat& strings(const std::string& key, const std::string& description);
  ObjectFormat& choices(const std::string& key, std::size_t size, std::vector<std::string> allowed,
                        const std::string& description);
  ObjectFormat& object(const std::string& key, FormatPtr format, const std::string& description);
  ObjectFormat& objects(const std::string& key, FormatPtr format, const std::string& description);
  // A raw value; `message` follows the value when its shape is wrong ("must be a non-empty array").
  ObjectFormat& raw(const std::string& key, RawShape shape, const std::string& description, const std::string& message);

  // Modifying the key added last.
  ObjectFormat& optional();
  ObjectFormat& at_least(std::size_t n, const std::string& message);    // min_items, min_message
  ObjectFormat& size_message(const std::string& message);

  // Keys that depend on another key.
  ObjectFormat& when(const std::string& key, const std::string& equals, ObjectFormat then);
  ObjectFormat& when_present(const std::string& key, ObjectFormat then);
  ObjectFormat& when_absent(const std::string& key, ObjectFormat then);
  // A discriminated union: `key` is a choice among the variants' values, and each variant's keys
  // exist when it is chosen. choice(key) returns the variant's index in `variants`.
  ObjectFormat& variants(const std::string& key, const std::string& description,
                         std::vector<std::pair<std::string, ObjectFormat>> variants);

  // The field `key` as it applies to `object` (the cases whose condition `object` meets), or null.
  const FieldFormat* find(const nlohmann::json& object, const std::string& key) const;
  // A copy without `key` (in its fields and its cases' fields), named `name`.
  ObjectFormat without(const std::string& key, const std::string& name) const;

 private:
  ObjectFormat& add(FieldFormat field);
};

struct FormatCase {
  std::string key;
  std::optional<std::string> equals;
  bool absent = false;
  ObjectFormat then;

  bool holds(const nlohmann::json& object) const;
};

inline FormatPtr share(ObjectFormat format) { return std::make_shared<const ObjectFormat>(std::move(format)); }

// The JSON Schema (draft 2020-12) of a file whose top-level object has `format`: every format with
// a name goes under "$defs" once and is referred to by "$ref"; keys of a case go into
// "allOf": [{"if": ..., "then": ...}], and "unevaluatedProperties": false refuses unknown keys.
nlohmann::ordered_json json_schema(const ObjectFormat& format, const std::string& title);

// The text `quadtune schema` writes: json_schema() indented by two spaces, with a final newline.
std::string json_schema_text(const ObjectFormat& format, const std::string& title);

}  // namespace quadtune
