#include "quadtune/core/strict_json.hpp"

#include "quadtune/core/input_files.hpp"
#include "quadtune/core/json_format.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <map>
#include <mutex>
#include <sstream>

namespace quadtune {

namespace {
std::string format_number(double x) {
  std::ostringstream s;
  s.precision(10);
  s << x;
  return s.str();
}
std::string escape_pointer_token(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}
const char* type_name(const nlohmann::json& v) { return v.type_name(); }
}  // namespace

bool Range::contains(double x) const {
  if (!std::isfinite(x)) return false;
  const bool above = lo_closed ? x >= lo : x > lo;
  const bool below = hi_closed ? x <= hi : x < hi;
  return above && below;
}

std::string Range::describe() const {
  const bool lo_inf = std::isinf(lo), hi_inf = std::isinf(hi);
  if (lo_inf && hi_inf) return "must be a finite number";
  if (hi_inf) return std::string("must be ") + (lo_closed ? ">= " : "> ") + format_number(lo);
  if (lo_inf) return std::string("must be ") + (hi_closed ? "<= " : "< ") + format_number(hi);
  return std::string("must be in ") + (lo_closed ? "[" : "(") + format_number(lo) + ", " + format_number(hi) +
         (hi_closed ? "]" : ")");
}

namespace {
constexpr std::size_t kDescribeLimit = 60;  // characters of a value quoted in a message

// Appends a short rendering of `value` to `out`, stopping once `out` passes `limit` characters:
// no recursion deeper than a few levels and no full dump of a large value.
void describe_into(const nlohmann::json& value, std::string& out, std::size_t limit, int depth) {
  if (out.size() > limit) return;
  if (value.is_number_integer()) {
    out += value.dump();
  } else if (value.is_number()) {
    out += format_number(value.get<double>());
  } else if (value.is_string()) {
    const std::string& s = value.get_ref<const std::string&>();
    // Invalid UTF-8 from a cut is replaced, never thrown (dump's error handler).
    out += nlohmann::json(s.substr(0, limit + 1)).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  } else if (value.is_array() || value.is_object()) {
    const bool object = value.is_object();
    out += object ? '{' : '[';
    if (depth >= 4 && !value.empty()) {
      out += "...";
    } else {
      bool first = true;
      for (auto it = value.begin(); it != value.end() && out.size() <= limit; ++it) {
        if (!first) out += ',';
        first = false;
        if (object) {
          out += nlohmann::json(it.key().substr(0, limit + 1))
                     .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
          out += ':';
        }
        describe_into(*it, out, limit, depth + 1);
      }
    }
    out += object ? '}' : ']';
  } else {
    out += value.dump();  // null, true, false
  }
}

std::string cut(std::string text, std::size_t limit) {
  if (text.size() > limit) text = text.substr(0, limit - 3) + "...";
  return text;
}
}  // namespace

std::string describe_value(const nlohmann::json& value) {
  std::string text;
  describe_into(value, text, kDescribeLimit, 0);
  return cut(std::move(text), kDescribeLimit);
}

// ---------------------------------------------------------------------------------------------
// Reading an input file: regular files only, bounded in size.

namespace {
std::string mebibytes(std::size_t bytes) {
  std::ostringstream s;
  s.precision(3);
  s << static_cast<double>(bytes) / double(1 << 20) << " MiB";
  return s.str();
}
const char* file_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}
[[noreturn]] void fail_kind(const std::string& path, mode_t mode) {
  throw InputError(path + ": is " + std::string(file_kind(mode)) + ", not a regular file: give the path of a file");
}
struct stat stat_or_fail(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int e = errno;
    throw InputError(path + ": cannot open the file: " + std::strerror(e));
  }
  return st;
}
}  // namespace

namespace {
std::mutex g_inputs_mutex;
std::vector<std::string> g_inputs;  // canonical paths, each once

// Remembers an input file that was found regular (input_files_read).
void note_input_file(const std::string& path) {
  std::error_code ec;
  const std::string canonical = std::filesystem::canonical(path, ec).string();
  if (ec) return;
  const std::lock_guard<std::mutex> lock(g_inputs_mutex);
  if (std::find(g_inputs.begin(), g_inputs.end(), canonical) == g_inputs.end()) g_inputs.push_back(canonical);
}
}  // namespace

std::vector<std::string> input_files_read() {
  const std::lock_guard<std::mutex> lock(g_inputs_mutex);
  return g_inputs;
}

void require_regular_file(const std::string& path) {
  const struct stat st = stat_or_fail(path);
  if (!S_ISREG(st.st_mode)) fail_kind(path, st.st_mode);
  note_input_file(path);
}

std::string read_input_file(const std::string& path, std::size_t max_bytes) {
  const auto too_large = [&](const std::string& size) {
    return InputError(path + ": the file is " + size + ", more than the limit of " + mebibytes(max_bytes) +
                      " for an input file");
  };
  // stat before open: opening a FIFO would block until a writer comes.
  const struct stat st = stat_or_fail(path);
  if (!S_ISREG(st.st_mode)) fail_kind(path, st.st_mode);
  if (static_cast<std::uintmax_t>(st.st_size) > max_bytes) throw too_large(mebibytes(static_cast<std::size_t>(st.st_size)));
  // O_NONBLOCK: should the path be replaced by a FIFO between stat and open, open does not block.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    throw InputError(path + ": cannot open the file: " + std::strerror(e));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat opened {};
  if (::fstat(fd, &opened) != 0 || !S_ISREG(opened.st_mode)) fail_kind(path, opened.st_mode);
  note_input_file(path);
  std::string bytes;
  bytes.reserve(static_cast<std::size_t>(opened.st_size));
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      throw InputError(path + ": cannot read the file: " + std::strerror(e));
    }
    if (n == 0) break;
    if (bytes.size() + static_cast<std::size_t>(n) > max_bytes) throw too_large("growing and already above it");
    bytes.append(buffer, static_cast<std::size_t>(n));
  }
  return bytes;
}

// ---------------------------------------------------------------------------------------------
// Strict JSON parsing: nlohmann's SAX parser (iterative, so no recursion to overflow) drives a
// builder that checks duplicate keys, depth and numbers with the JSON pointer and position at hand.

namespace {

// A char iterator that records how many bytes the parser has consumed: the position of a key.
class CountingIterator {
 public:
  using iterator_category = std::forward_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  CountingIterator(const char* p, const char* base, std::size_t* consumed) : p_(p), base_(base), consumed_(consumed) {}
  reference operator*() const { return *p_; }
  CountingIterator& operator++() {
    ++p_;
    if (consumed_ != nullptr) *consumed_ = static_cast<std::size_t>(p_ - base_);
    return *this;
  }
  CountingIterator operator++(int) {
    CountingIterator old = *this;
    ++*this;
    return old;
  }
  bool operator==(const CountingIterator& other) const { return p_ == other.p_; }
  bool operator!=(const CountingIterator& other) const { return p_ != other.p_; }

 private:
  const char* p_;
  const char* base_;
  std::size_t* consumed_;
};

class StrictBuilder {
 public:
  using json = nlohmann::json;

  StrictBuilder(const std::string& text, const std::string& file) : text_(text), file_(file) {}

  json take() { return std::move(root_); }
  std::size_t* consumed() { return &consumed_; }

  bool null() { return add(json(nullptr)); }
  bool boolean(bool v) { return add(json(v)); }
  bool number_integer(json::number_integer_t v) { return add(json(v)); }
  bool number_unsigned(json::number_unsigned_t v) { return add(json(v)); }
  bool number_float(json::number_float_t v, const std::string& literal) {
    // nlohmann reads an integer literal beyond 64 bits as a double, silently rounding it.
    if (literal.find_first_of(".eE") == std::string::npos) {
      const std::size_t at = text_.rfind(literal, consumed_);
      fail(current_pointer(), "integer " + cut(literal, 40) + " (" + position(at == std::string::npos ? consumed_ : at) +
                                  ") does not fit in a 64-bit integer");
    }
    return add(json(v));
  }
  bool string(std::string& v) { return add(json(std::move(v))); }
  bool binary(json::binary_t&) { return add(json(nullptr)); }  // never produced by the JSON parser

  bool start_object(std::size_t) { return open(json::object(), true); }
  bool start_array(std::size_t) { return open(json::array(), false); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }

  bool key(std::string& k) {
    Frame& f = frames_.back();
    // The parser has just read the key's closing quote: find its opening quote.
    const std::size_t start = key_start(consumed_);
    const auto [it, inserted] = f.seen.emplace(k, start);
    if (!inserted)
      fail(pointer_of(frames_.size() - 1).append("/").append(token(k)),
           "duplicate key \"" + cut(k, 40) + "\" at " + position(start) + " (first at " + position(it->second) +
               "): a key may appear only once in an object");
    f.key = std::move(k);
    return true;
  }

  bool parse_error(std::size_t at, const std::string& last_token, const nlohmann::detail::exception& ex) {
    if (ex.id == 406)  // out_of_range.406: number overflow
      fail(current_pointer(), "number " + cut(last_token, 40) + " (" + position(at - std::min(at, last_token.size())) +
                                  ") is too large: it overflows a double (about 1.8e308)");
    // "[json.exception.parse_error.101] parse error at line 1, column 2: syntax error ..." -> "syntax error ..."
    std::string what = ex.what();
    if (const std::size_t c = what.find("column "); c != std::string::npos)
      if (const std::size_t colon = what.find(": ", c); colon != std::string::npos) what = what.substr(colon + 2);
    if (what.rfind("[json.exception.", 0) == 0)
      if (const std::size_t close = what.find("] "); close != std::string::npos) what = what.substr(close + 2);
    throw InputError(file_ + ": not valid JSON at " + position(at == 0 ? 0 : at - 1) + " (in " + current_pointer() +
                     "): " + cut(what, 200));
  }

 private:
  struct Frame {
    json* value;
    bool object;
    std::string key;                            // the key whose value comes next (objects)
    std::map<std::string, std::size_t> seen;    // key -> byte offset of its opening quote
  };

  // Inserts v where the parser is and returns where it went.
  json* place(json v) {
    if (frames_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    Frame& f = frames_.back();
    if (f.object) {
      json& slot = (*f.value)[f.key];
      slot = std::move(v);
      return &slot;
    }
    f.value->push_back(std::move(v));
    return &f.value->back();
  }
  bool add(json v) {
    place(std::move(v));
    return true;
  }
  bool open(json container, bool object) {
    if (frames_.size() >= kMaxJsonDepth)
      fail(current_pointer(), "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels of arrays and objects (at " +
                                  position(consumed_ == 0 ? 0 : consumed_ - 1) + ")");
    json* where = place(std::move(container));
    frames_.push_back(Frame{where, object, {}, {}});
    return true;
  }
  bool close() {
    frames_.pop_back();
    return true;
  }

  static std::string token(const std::string& key) { return cut(escape_pointer_token(key), 40); }
  // The pointer of frame i's container (frames 0..i-1 give the tokens).
  std::string pointer_of(std::size_t i) const {
    std::string p;
    for (std::size_t j = 0; j < i; ++j) {
      p += '/';  // (p += "/" + token trips GCC 12's -Wrestrict false positive)
      p += child_token(frames_[j]);
    }
    return p;
  }
  static std::string child_token(const Frame& f) {
    return f.object ? token(f.key) : std::to_string(f.value->size() - (f.value->empty() ? 0 : 1));
  }
  // The pointer of the value the parser is about to read.
  std::string current_pointer() const {
    if (frames_.empty()) return "/";
    std::string p = pointer_of(frames_.size() - 1);
    const Frame& f = frames_.back();
    p += '/';
    p += f.object ? token(f.key) : std::to_string(f.value->size());
    return p;
  }
  std::size_t key_start(std::size_t end) const {
    // end is one past the closing quote; walk back to an opening quote not escaped by a backslash.
    std::size_t i = end >= 2 ? end - 2 : 0;
    while (i > 0) {
      if (text_[i] == '"') {
        std::size_t slashes = 0;
        while (i > slashes && text_[i - 1 - slashes] == '\\') ++slashes;
        if (slashes % 2 == 0) break;
      }
      --i;
    }
    return i;
  }
  std::string position(std::size_t offset) const {
    offset = std::min(offset, text_.size());
    std::size_t line = 1, line_start = 0;
    for (std::size_t i = 0; i < offset; ++i)
      if (text_[i] == '\n') {
        ++line;
        line_start = i + 1;
      }
    return "line " + std::to_string(line) + ", column " + std::to_string(offset - line_start + 1);
  }
  [[noreturn]] void fail(const std::string& pointer, const std::string& message) const {
    throw InputError(file_ + ": " + cut(pointer, 300) + ": " + message);
  }

  const std::string& text_;
  const std::string& file_;
  json root_;
  std::vector<Frame> frames_;
  std::size_t consumed_ = 0;
};

}  // namespace

nlohmann::json parse_json_text(const std::string& text, const std::string& file) {
  StrictBuilder builder(text, file);
  const char* base = text.data();
  CountingIterator first(base, base, builder.consumed()), last(base + text.size(), base, nullptr);
  nlohmann::json::sax_parse(first, last, &builder);  // errors throw InputError from the builder
  return builder.take();
}

JsonReader::JsonReader(const nlohmann::json& object, std::string file, std::string pointer, const ObjectFormat* format)
    : object_(&object), format_(format), file_(std::move(file)), pointer_(std::move(pointer)) {
  if (!object.is_object())
    throw InputError(file_ + ": " + (pointer_.empty() ? "/" : pointer_) + ": must be a JSON object, got " +
                     type_name(object));
}

JsonReader JsonReader::bound_to(const ObjectFormat& format) const {
  JsonReader r = *this;
  r.format_ = &format;
  return r;
}

nlohmann::json JsonReader::parse_file(const std::string& path) { return parse_json_text(read_input_file(path), path); }

std::string JsonReader::pointer(const std::string& key) const { return pointer_ + "/" + escape_pointer_token(key); }

void JsonReader::fail(const std::string& key, const std::string& message) const {
  fail_at(pointer(key), message);
}

void JsonReader::fail_at(const std::string& full_pointer, const std::string& message) const {
  throw InputError(file_ + ": " + full_pointer + ": " + message);
}

bool JsonReader::has(const std::string& key) const { return object_->contains(key); }

const nlohmann::json& JsonReader::require(const std::string& key) {
  auto it = object_->find(key);
  if (it == object_->end()) {
    // A key of the object the table does not know, spelt like this one, is probably it.
    std::vector<std::string> unknown;
    for (auto k = object_->begin(); k != object_->end(); ++k) {
      bool known = false;
      if (format_ != nullptr)
        for (const FieldFormat& f : format_->fields) known = known || f.key == k.key();
      if (!known) unknown.push_back(k.key());
    }
    const std::string near = nearest_spelling(key, unknown);
    fail(key, near.empty() ? "missing required key" : "missing required key (is \"" + near + "\" a misspelling of it?)");
  }
  read_.insert(key);
  return *it;
}

// ---------------------------------------------------------------------------------------------
// A reader bound to a format table (core/json_format.hpp).

namespace {
const char* kind_name(FieldKind k) {
  switch (k) {
    case FieldKind::constant: return "constant";
    case FieldKind::string: return "string";
    case FieldKind::choice: return "choice";
    case FieldKind::boolean: return "boolean";
    case FieldKind::integer: return "integer";
    case FieldKind::number: return "number";
    case FieldKind::numbers: return "numbers";
    case FieldKind::integers: return "integers";
    case FieldKind::strings: return "strings";
    case FieldKind::object: return "object";
    case FieldKind::objects: return "objects";
    case FieldKind::raw: return "raw";
  }
  return "?";
}
// A table's message with "{got}" replaced by a length.
std::string with_count(std::string message, std::size_t n) {
  if (const std::size_t at = message.find("{got}"); at != std::string::npos) message.replace(at, 5, std::to_string(n));
  return message;
}
// "\"cw\" or \"ccw\"", or "one of \"a\", \"b\", \"c\"".
std::string alternatives(const std::vector<std::string>& allowed) {
  if (allowed.size() == 2) return "\"" + allowed[0] + "\" or \"" + allowed[1] + "\"";
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "one of \"" : ", \"") + a + "\"";
  return list;
}
std::string integer_interval(long lo, long hi) {
  std::string s = "[";  // (one + chain trips GCC 12's -Wrestrict false positive)
  s += std::to_string(lo);
  s += ", ";
  s += std::to_string(hi);
  s += "]";
  return s;
}
}  // namespace

const FieldFormat* JsonReader::field(const std::string& key, std::initializer_list<FieldKind> kinds) const {
  if (format_ == nullptr) return nullptr;
  const FieldFormat* f = format_->find(*object_, key);
  const std::string where = "format table of " + (pointer_.empty() ? std::string("/") : pointer_) + " (" + file_ + ")";
  if (f == nullptr) throw std::logic_error(where + " lists no key \"" + key + "\" here");
  for (FieldKind k : kinds)
    if (f->kind == k) return f;
  throw std::logic_error(where + ": key \"" + key + "\" is a " + kind_name(f->kind) + ", read as another kind");
}

void JsonReader::check_length(const std::string& key, const nlohmann::json& array, const FieldFormat& f) const {
  if (f.size != 0 && array.size() != f.size)
    fail(key, f.size_message.empty() ? "must have exactly " + std::to_string(f.size) + " elements, got " +
                                           std::to_string(array.size())
                                     : with_count(f.size_message, array.size()));
  if (array.size() < f.min_items) fail(key, with_count(f.min_message, array.size()));
}

namespace {
[[noreturn]] void unbound(const std::string& key) {
  throw std::logic_error("JsonReader: \"" + key + "\" read without a rule by a reader bound to no format table");
}
[[noreturn]] void rule_twice(const std::string& key) {
  throw std::logic_error("JsonReader: \"" + key + "\" read with a rule of its own by a reader bound to a format table");
}
}  // namespace

double JsonReader::number(const std::string& key) {
  const FieldFormat* f = field(key, {FieldKind::number});
  if (f == nullptr) unbound(key);
  return read_number(key, f->range);
}

long JsonReader::integer(const std::string& key) {
  const FieldFormat* f = field(key, {FieldKind::integer});
  if (f == nullptr) unbound(key);
  return read_integer(key, f->lo, f->hi);
}

std::size_t JsonReader::choice(const std::string& key) {
  const FieldFormat* f = field(key, {FieldKind::choice});
  if (f == nullptr) unbound(key);
  return read_choice(key, f->choices);
}

std::vector<double> JsonReader::numbers(const std::string& key) {
  const FieldFormat* f = field(key, {FieldKind::numbers});
  if (f == nullptr) unbound(key);
  return read_numbers(key, f->size, f->range);
}

std::vector<long> JsonReader::integers(const std::string& key) {
  const FieldFormat* f = field(key, {FieldKind::integers});
  if (f == nullptr) unbound(key);
  const nlohmann::json& v = require(key);
  if (!v.is_array()) fail(key, std::string("must be an array of integers, got ") + type_name(v));
  check_length(key, v, *f);
  std::vector<long> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::string where = pointer(key) + "/" + std::to_string(i);
    if (!v[i].is_number()) fail_at(where, std::string("must be a number, got ") + type_name(v[i]) + " " + describe_value(v[i]));
    const double x = v[i].get<double>();
    if (x != std::floor(x)) fail_at(where, "value " + describe_value(v[i]) + " must be an integer");
    if (x < static_cast<double>(f->lo) || x > static_cast<double>(f->hi))
      fail_at(where, "value " + describe_value(v[i]) + " is out of range: must be an integer in " +
                         integer_interval(f->lo, f->hi));
    out.push_back(static_cast<long>(x));
  }
  return out;
}

double JsonReader::number(const std::string& key, const Range& range) {
  if (format_ != nullptr) rule_twice(key);
  return read_number(key, range);
}

double JsonReader::read_number(const std::string& key, const Range& range) {
  const nlohmann::json& v = require(key);
  if (!v.is_number()) fail(key, std::string("must be a number, got ") + type_name(v) + " " + describe_value(v));
  const double x = v.get<double>();
  if (!range.contains(x)) fail(key, "value " + describe_value(v) + " is out of range: " + range.describe());
  return x;
}

long JsonReader::integer(const std::string& key, long lo, long hi) {
  if (format_ != nullptr) rule_twice(key);
  return read_integer(key, lo, hi);
}

long JsonReader::read_integer(const std::string& key, long lo, long hi) {
  const nlohmann::json& v = require(key);
  if (!v.is_number_integer())
    fail(key, std::string("must be an integer, got ") + type_name(v) + " " + describe_value(v));
  // An unsigned literal above the largest long would wrap to a negative number.
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<long>::max()))
    fail(key, "value " + v.dump() + " is out of range: must be an integer in [" + std::to_string(lo) + ", " +
                  std::to_string(hi) + "]");
  const long x = v.get<long>();
  if (x < lo || x > hi)
    fail(key, "value " + std::to_string(x) + " is out of range: must be an integer in [" + std::to_string(lo) + ", " +
                  std::to_string(hi) + "]");
  return x;
}

bool JsonReader::boolean(const std::string& key) {
  field(key, {FieldKind::boolean});
  const nlohmann::json& v = require(key);
  if (!v.is_boolean()) fail(key, std::string("must be true or false, got ") + type_name(v) + " " + describe_value(v));
  return v.get<bool>();
}

std::string JsonReader::string(const std::string& key) {
  const FieldFormat* f = field(key, {FieldKind::string, FieldKind::constant, FieldKind::choice});
  const nlohmann::json& v = require(key);
  if (!v.is_string()) fail(key, std::string("must be a string, got ") + type_name(v) + " " + describe_value(v));
  std::string s = v.get<std::string>();
  if (f != nullptr && f->kind == FieldKind::constant && s != f->choices.at(0))
    fail(key, "value " + describe_value(v) + " must be \"" + f->choices[0] + "\"");
  if (f != nullptr && f->kind == FieldKind::string && s.size() < f->min_items) fail(key, with_count(f->min_message, s.size()));
  return s;
}

std::size_t JsonReader::choice(const std::string& key, const std::vector<std::string>& allowed) {
  if (format_ != nullptr) rule_twice(key);
  return read_choice(key, allowed);
}

std::size_t JsonReader::read_choice(const std::string& key, const std::vector<std::string>& allowed) {
  const std::string s = string(key);
  for (std::size_t i = 0; i < allowed.size(); ++i)
    if (allowed[i] == s) return i;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
  const std::string near = nearest_spelling(s, allowed);
  fail(key, "value \"" + s + "\" is not allowed: " + (near.empty() ? "" : "did you mean \"" + near + "\"? ") +
                "must be one of " + list);
}

std::vector<double> JsonReader::numbers(const std::string& key, std::size_t size, const Range& range) {
  if (format_ != nullptr) rule_twice(key);
  return read_numbers(key, size, range);
}

std::vector<double> JsonReader::read_numbers(const std::string& key, std::size_t size, const Range& range) {
  const nlohmann::json& v = require(key);
  if (!v.is_array()) fail(key, std::string("must be an array of numbers, got ") + type_name(v));
  if (size != 0 && v.size() != size)
    fail(key, "must have exactly " + std::to_string(size) + " elements, got " + std::to_string(v.size()));
  if (size == 0 && v.empty()) fail(key, "must not be empty");
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::string where = pointer(key) + "/" + std::to_string(i);
    if (!v[i].is_number()) fail_at(where, std::string("must be a number, got ") + type_name(v[i]) + " " + describe_value(v[i]));
    const double x = v[i].get<double>();
    if (!range.contains(x)) fail_at(where, "value " + describe_value(v[i]) + " is out of range: " + range.describe());
    out.push_back(x);
  }
  return out;
}

std::vector<std::string> JsonReader::strings(const std::string& key) {
  const FieldFormat* f = field(key, {FieldKind::strings});
  const nlohmann::json& v = require(key);
  if (!v.is_array()) fail(key, std::string("must be an array of strings, got ") + type_name(v));
  if (f != nullptr) check_length(key, v, *f);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::string where = pointer(key) + "/" + std::to_string(i);
    if (!v[i].is_string()) fail_at(where, std::string("must be a string, got ") + type_name(v[i]));
    out.push_back(v[i].get<std::string>());
    if (f != nullptr && !f->choices.empty() &&
        std::find(f->choices.begin(), f->choices.end(), out.back()) == f->choices.end())
      fail_at(where, "value " + describe_value(v[i]) + " must be " + alternatives(f->choices));
  }
  return out;
}

JsonReader JsonReader::object(const std::string& key) {
  const FieldFormat* f = field(key, {FieldKind::object});
  const nlohmann::json& v = require(key);
  if (!v.is_object()) fail(key, std::string("must be a JSON object, got ") + type_name(v));
  return JsonReader(v, file_, pointer(key), f != nullptr ? f->format.get() : nullptr);
}

std::vector<JsonReader> JsonReader::objects(const std::string& key) {
  const FieldFormat* f = field(key, {FieldKind::objects});
  const nlohmann::json& v = require(key);
  if (!v.is_array()) fail(key, std::string("must be an array of objects, got ") + type_name(v));
  if (f != nullptr) check_length(key, v, *f);
  std::vector<JsonReader> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_object()) fail_at(pointer(key) + "/" + std::to_string(i), std::string("must be a JSON object, got ") + type_name(v[i]));
    out.emplace_back(v[i], file_, pointer(key) + "/" + std::to_string(i), f != nullptr ? f->format.get() : nullptr);
  }
  return out;
}

const nlohmann::json& JsonReader::raw(const std::string& key) {
  const FieldFormat* f = field(key, {FieldKind::raw, FieldKind::object});
  const nlohmann::json& v = require(key);
  if (f == nullptr) return v;
  const bool shaped = f->kind == FieldKind::object                ? v.is_object()
                      : f->raw == RawShape::null_or_object  ? v.is_null() || v.is_object()
                      : f->raw == RawShape::non_empty_array ? v.is_array() && !v.empty()
                                                            : true;
  if (!shaped)
    fail(key, f->kind == FieldKind::object ? std::string("must be a JSON object, got ") + type_name(v)
                                           : "value " + describe_value(v) + " " + f->min_message);
  return v;
}

void JsonReader::finish() const {
  for (auto it = object_->begin(); it != object_->end(); ++it) {
    if (read_.count(it.key()) != 0) continue;
    // The keys this object may hold and does not: the table's (its cases' too) and those read.
    std::vector<std::string> absent;
    auto consider = [&](const std::string& k) {
      if (!object_->contains(k)) absent.push_back(k);
    };
    if (format_ != nullptr) {
      for (const FieldFormat& f : format_->fields) consider(f.key);
      for (const FormatCase& c : format_->cases)
        for (const FieldFormat& f : c.then.fields) consider(f.key);
    }
    for (const std::string& k : read_) consider(k);
    const std::string near = nearest_spelling(it.key(), absent);
    fail(it.key(), near.empty() ? "unknown key (check its spelling against the format's schema)"
                                : "unknown key (did you mean \"" + near + "\"? check its spelling against the format's schema)");
  }
}

std::string nearest_spelling(const std::string& word, const std::vector<std::string>& candidates) {
  // Levenshtein distance, one row at a time.
  auto distance = [](const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
      std::size_t diagonal = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= b.size(); ++j) {
        const std::size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
        diagonal = up;
      }
    }
    return row[b.size()];
  };
  const std::size_t allowed = word.size() <= 4 ? 1 : word.size() <= 8 ? 2 : 3;
  std::string best;
  std::size_t best_distance = allowed + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = distance(word, c);
    if (d < best_distance) best = c, best_distance = d;
  }
  return best;
}

}  // namespace quadtune
