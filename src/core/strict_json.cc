#include "quadtune/core/strict_json.hpp"

#include <cmath>
#include <fstream>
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

std::string describe_value(const nlohmann::json& value) {
  if (value.is_number()) return format_number(value.get<double>());
  std::string text = value.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

JsonReader::JsonReader(const nlohmann::json& object, std::string file, std::string pointer)
    : object_(&object), file_(std::move(file)), pointer_(std::move(pointer)) {
  if (!object.is_object())
    throw InputError(file_ + ": " + (pointer_.empty() ? "/" : pointer_) + ": must be a JSON object, got " +
                     type_name(object));
}

nlohmann::json JsonReader::parse_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the file");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path + ": not valid JSON: " + e.what());
  }
}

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
  if (it == object_->end()) fail(key, "missing required key");
  read_.insert(key);
  return *it;
}

double JsonReader::number(const std::string& key, const Range& range) {
  const nlohmann::json& v = require(key);
  if (!v.is_number()) fail(key, std::string("must be a number, got ") + type_name(v) + " " + describe_value(v));
  const double x = v.get<double>();
  if (!range.contains(x)) fail(key, "value " + describe_value(v) + " is out of range: " + range.describe());
  return x;
}

long JsonReader::integer(const std::string& key, long lo, long hi) {
  const nlohmann::json& v = require(key);
  if (!v.is_number_integer())
    fail(key, std::string("must be an integer, got ") + type_name(v) + " " + describe_value(v));
  const long x = v.get<long>();
  if (x < lo || x > hi)
    fail(key, "value " + std::to_string(x) + " is out of range: must be an integer in [" + std::to_string(lo) + ", " +
                  std::to_string(hi) + "]");
  return x;
}

bool JsonReader::boolean(const std::string& key) {
  const nlohmann::json& v = require(key);
  if (!v.is_boolean()) fail(key, std::string("must be true or false, got ") + type_name(v) + " " + describe_value(v));
  return v.get<bool>();
}

std::string JsonReader::string(const std::string& key) {
  const nlohmann::json& v = require(key);
  if (!v.is_string()) fail(key, std::string("must be a string, got ") + type_name(v) + " " + describe_value(v));
  return v.get<std::string>();
}

std::size_t JsonReader::choice(const std::string& key, const std::vector<std::string>& allowed) {
  const std::string s = string(key);
  for (std::size_t i = 0; i < allowed.size(); ++i)
    if (allowed[i] == s) return i;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
  fail(key, "value \"" + s + "\" is not allowed: must be one of " + list);
}

std::vector<double> JsonReader::numbers(const std::string& key, std::size_t size, const Range& range) {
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
  const nlohmann::json& v = require(key);
  if (!v.is_array()) fail(key, std::string("must be an array of strings, got ") + type_name(v));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_string()) fail_at(pointer(key) + "/" + std::to_string(i), std::string("must be a string, got ") + type_name(v[i]));
    out.push_back(v[i].get<std::string>());
  }
  return out;
}

JsonReader JsonReader::object(const std::string& key) {
  const nlohmann::json& v = require(key);
  if (!v.is_object()) fail(key, std::string("must be a JSON object, got ") + type_name(v));
  return JsonReader(v, file_, pointer(key));
}

std::vector<JsonReader> JsonReader::objects(const std::string& key) {
  const nlohmann::json& v = require(key);
  if (!v.is_array()) fail(key, std::string("must be an array of objects, got ") + type_name(v));
  std::vector<JsonReader> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_object()) fail_at(pointer(key) + "/" + std::to_string(i), std::string("must be a JSON object, got ") + type_name(v[i]));
    out.emplace_back(v[i], file_, pointer(key) + "/" + std::to_string(i));
  }
  return out;
}

const nlohmann::json& JsonReader::raw(const std::string& key) { return require(key); }

void JsonReader::finish() const {
  for (auto it = object_->begin(); it != object_->end(); ++it)
    if (read_.count(it.key()) == 0) fail(it.key(), "unknown key (check its spelling against the format's schema)");
}

}  // namespace quadtune
