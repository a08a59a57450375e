#pragma once
// Strict reading of every quadtune file format: a required key that is missing, a key nobody
// reads, a wrong type or a value outside its rule is an InputError whose message names the file,
// the JSON path (RFC 6901 pointer), the value and the rule. Loading never fills in a silent default.
#include <cstddef>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace quadtune {

// Bad user input. The command line reports it and exits with status 2, writing nothing.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bounds on every input file (docs/formats.md, section 0): a file larger than this, or JSON nested
// deeper, is refused with a message before any work is done.
inline constexpr std::size_t kMaxInputFileBytes = std::size_t{16} << 20;  // 16 MiB
inline constexpr std::size_t kMaxJsonDepth = 64;                          // nested arrays and objects

// The whole contents of a regular file of at most `max_bytes`. A missing or unreadable file, a
// directory, a FIFO, a device or a socket, or a larger file is an InputError naming the file. The
// kind of file is checked before it is opened, so a FIFO never blocks and /dev/zero is not read.
std::string read_input_file(const std::string& path, std::size_t max_bytes = kMaxInputFileBytes);

// An InputError naming `path` unless it is a regular file (checked without opening it).
void require_regular_file(const std::string& path);

// Parses JSON text read from `file`, strictly: a key twice in one object (naming the key, its
// JSON pointer and both line:column positions), nesting deeper than kMaxJsonDepth, a number that
// overflows a double or an integer literal that does not fit in 64 bits, and any syntax error are
// InputErrors naming the file, the JSON pointer and the position. Never echoes more than a short
// cut of the input. Every file quadtune reads goes through this (JsonReader::parse_file).
nlohmann::json parse_json_text(const std::string& text, const std::string& file);

// The candidate nearest to `word` in edit distance (Levenshtein), if it is within 1 edit for words
// of up to 4 characters, 2 up to 8, 3 beyond; else empty. For "did you mean" in messages.
std::string nearest_spelling(const std::string& word, const std::vector<std::string>& candidates);

// An interval of allowed real values, each end open or closed.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_closed = false;
  bool hi_closed = false;

  static Range positive(double hi = std::numeric_limits<double>::infinity()) { return {0.0, hi, false, true}; }
  static Range non_negative(double hi = std::numeric_limits<double>::infinity()) { return {0.0, hi, true, true}; }
  static Range closed(double lo, double hi) { return {lo, hi, true, true}; }
  static Range open(double lo, double hi) { return {lo, hi, false, false}; }
  static Range left_open(double lo, double hi) { return {lo, hi, false, true}; }
  static Range any() { return {}; }

  bool contains(double x) const;
  std::string describe() const;  // "must be in (0, 10]"
};

struct ObjectFormat;  // core/json_format.hpp
struct FieldFormat;
enum class FieldKind;

// Reads one JSON object. Bound to an ObjectFormat (core/json_format.hpp), it takes every key's
// kind and rule from the format's table: number(key) checks the table's Range, object(key) returns
// a reader bound to the nested format, and asking for a key the table does not list is a
// std::logic_error (a loader out of step with its table). Unbound, the caller gives each rule.
class JsonReader {
 public:
  JsonReader(const nlohmann::json& object, std::string file, std::string pointer = "",
             const ObjectFormat* format = nullptr);

  // read_input_file + parse_json_text: every rule of both is an InputError naming the file.
  static nlohmann::json parse_file(const std::string& path);

  // The same object read with `format`'s rules (the keys already read stay read).
  JsonReader bound_to(const ObjectFormat& format) const;
  const ObjectFormat* format() const { return format_; }

  bool has(const std::string& key) const;

  // A bound reader: the rule of `key` is the format table's.
  double number(const std::string& key);
  long integer(const std::string& key);
  std::size_t choice(const std::string& key);  // the index of the value in the table's choices
  std::vector<double> numbers(const std::string& key);
  std::vector<long> integers(const std::string& key);

  // An unbound reader: the caller gives the rule.
  double number(const std::string& key, const Range& range);
  long integer(const std::string& key, long lo, long hi);
  // A string that must be one of `allowed`; returns its index in `allowed`.
  std::size_t choice(const std::string& key, const std::vector<std::string>& allowed);
  // An array of exactly `size` numbers (size 0: any non-empty length), each within `range`.
  std::vector<double> numbers(const std::string& key, std::size_t size, const Range& range);

  // Either. Bound, these also apply the table's rule: a constant, a non-empty string, the allowed
  // strings and the length of an array, the format of an object, the shape of a raw value.
  bool boolean(const std::string& key);
  std::string string(const std::string& key);
  std::vector<std::string> strings(const std::string& key);
  JsonReader object(const std::string& key);
  std::vector<JsonReader> objects(const std::string& key);
  // The raw value, for readers that handle a sub-tree themselves (marks the key as read).
  const nlohmann::json& raw(const std::string& key);

  // Every key must have been read: an unknown key (a typo, say) is an error.
  void finish() const;

  std::string pointer(const std::string& key) const;
  const std::string& file() const { return file_; }
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
  [[noreturn]] void fail_at(const std::string& full_pointer, const std::string& message) const;

 private:
  const nlohmann::json& require(const std::string& key);
  double read_number(const std::string& key, const Range& range);
  long read_integer(const std::string& key, long lo, long hi);
  std::size_t read_choice(const std::string& key, const std::vector<std::string>& allowed);
  std::vector<double> read_numbers(const std::string& key, std::size_t size, const Range& range);
  // The table's field `key`, which must be of one of `kinds`; null when unbound.
  const FieldFormat* field(const std::string& key, std::initializer_list<FieldKind> kinds) const;
  void check_length(const std::string& key, const nlohmann::json& array, const FieldFormat& f) const;
  const nlohmann::json* object_;
  const ObjectFormat* format_ = nullptr;
  std::string file_;
  std::string pointer_;
  std::set<std::string> read_;
};

// "-1.5" for numbers (integers exactly), the JSON text for anything else, cut to about 60
// characters without ever serialising a large or deeply nested value whole; used in error messages.
std::string describe_value(const nlohmann::json& value);

}  // namespace quadtune
