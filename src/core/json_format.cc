#include "quadtune/core/json_format.hpp"

#include <cmath>
#include <map>
#include <stdexcept>

namespace quadtune {

namespace {
FieldFormat make_field(const std::string& key, FieldKind kind, const std::string& description) {
  FieldFormat f;
  f.key = key;
  f.kind = kind;
  f.description = description;
  return f;
}
}  // namespace

ObjectFormat::ObjectFormat(std::string description, std::string name)
    : name(std::move(name)), description(std::move(description)) {}

ObjectFormat& ObjectFormat::add(FieldFormat field) {
  for (const FieldFormat& f : fields)
    if (f.key == field.key) throw std::logic_error("format table: key \"" + field.key + "\" listed twice");
  fields.push_back(std::move(field));
  return *this;
}

ObjectFormat& ObjectFormat::constant(const std::string& key, const std::string& value, const std::string& description) {
  FieldFormat f = make_field(key, FieldKind::constant, description);
  f.choices = {value};
  return add(std::move(f));
}

ObjectFormat& ObjectFormat::string(const std::string& key, const std::string& description) {
  return add(make_field(key, FieldKind::string, description));
}

ObjectFormat& ObjectFormat::non_empty_string(const std::string& key, const std::string& description) {
  FieldFormat f = make_field(key, FieldKind::string, description);
  f.min_items = 1;
  f.min_message = "must not be empty";
  return add(std::move(f));
}

ObjectFormat& ObjectFormat::choice(const std::string& key, std::vector<std::string> allowed,
                                   const std::string& description) {
  FieldFormat f = make_field(key, FieldKind::choice, description);
  f.choices = std::move(allowed);
  return add(std::move(f));
}

ObjectFormat& ObjectFormat::boolean(const std::string& key, const std::string& description) {
  return add(make_field(key, FieldKind::boolean, description));
}

ObjectFormat& ObjectFormat::integer(const std::string& key, long lo, long hi, const std::string& description) {
  FieldFormat f = make_field(key, FieldKind::integer, description);
  f.lo = lo;
  f.hi = hi;
  return add(std::move(f));
}

ObjectFormat& ObjectFormat::number(const std::string& key, const Range& range, const std::string& description) {
  FieldFormat f = make_field(key, FieldKind::number, description);
  f.range = range;
  return add(std::move(f));
}

ObjectFormat& ObjectFormat::numbers(const std::string& key, std::size_t size, const Range& range,
                                    const std::string& description) {
  FieldFormat f = make_field(key, FieldKind::numbers, description);
  f.size = size;
  f.min_items = size == 0 ? 1 : 0;  // an array of numbers is never empty
  f.min_message = "must not be empty";
  f.range = range;
  return add(std::move(f));
}

ObjectFormat& ObjectFormat::integers(const std::string& key, std::size_t size, long lo, long hi,
                                     const std::string& description) {
  FieldFormat f = make_field(key, FieldKind::integers, description);
  f.size = size;
  f.lo = lo;
  f.hi = hi;
  return add(std::move(f));
}

ObjectFormat& ObjectFormat::strings(const std::string& key, const std::string& description) {
  return add(make_field(key, FieldKind::strings, description));
}

ObjectFormat& ObjectFormat::choices(const std::string& key, std::size_t size, std::vector<std::string> allowed,
                                    const std::string& description) {
  FieldFormat f = make_field(key, FieldKind::strings, description);
  f.size = size;
  f.choices = std::move(allowed);
  return add(std::move(f));
}

ObjectFormat& ObjectFormat::object(const std::string& key, FormatPtr format, const std::string& description) {
  FieldFormat f = make_field(key, FieldKind::object, description);
  f.format = std::move(format);
  return add(std::move(f));
}

ObjectFormat& ObjectFormat::objects(const std::string& key, FormatPtr format, const std::string& description) {
  FieldFormat f = make_field(key, FieldKind::objects, description);
  f.format = std::move(format);
  return add(std::move(f));
}

ObjectFormat& ObjectFormat::raw(const std::string& key, RawShape shape, const std::string& description,
                                const std::string& message) {
  FieldFormat f = make_field(key, FieldKind::raw, description);
  f.raw = shape;
  f.min_message = message;
  return add(std::move(f));
}

ObjectFormat& ObjectFormat::optional() {
  fields.back().required = false;
  return *this;
}

ObjectFormat& ObjectFormat::at_least(std::size_t n, const std::string& message) {
  fields.back().min_items = n;
  fields.back().min_message = message;
  return *this;
}

ObjectFormat& ObjectFormat::size_message(const std::string& message) {
  fields.back().size_message = message;
  return *this;
}

ObjectFormat& ObjectFormat::when(const std::string& key, const std::string& equals, ObjectFormat then) {
  cases.push_back(FormatCase{key, equals, false, std::move(then)});
  return *this;
}

ObjectFormat& ObjectFormat::when_present(const std::string& key, ObjectFormat then) {
  cases.push_back(FormatCase{key, std::nullopt, false, std::move(then)});
  return *this;
}

ObjectFormat& ObjectFormat::when_absent(const std::string& key, ObjectFormat then) {
  cases.push_back(FormatCase{key, std::nullopt, true, std::move(then)});
  return *this;
}

ObjectFormat& ObjectFormat::variants(const std::string& key, const std::string& description,
                                     std::vector<std::pair<std::string, ObjectFormat>> variants) {
  std::vector<std::string> names;
  for (const auto& v : variants) names.push_back(v.first);
  choice(key, names, description);
  for (auto& [value, then] : variants) when(key, value, std::move(then));
  return *this;
}

bool FormatCase::holds(const nlohmann::json& object) const {
  const auto it = object.find(key);
  if (!equals) return absent ? it == object.end() : it != object.end();
  return it != object.end() && it->is_string() && it->get_ref<const std::string&>() == *equals;
}

const FieldFormat* ObjectFormat::find(const nlohmann::json& object, const std::string& key) const {
  for (const FieldFormat& f : fields)
    if (f.key == key) return &f;
  for (const FormatCase& c : cases)
    if (c.holds(object))
      if (const FieldFormat* f = c.then.find(object, key)) return f;
  return nullptr;
}

ObjectFormat ObjectFormat::without(const std::string& key, const std::string& new_name) const {
  ObjectFormat copy = *this;
  copy.name = new_name;
  std::erase_if(copy.fields, [&](const FieldFormat& f) { return f.key == key; });
  for (FormatCase& c : copy.cases) c.then = c.then.without(key, c.then.name);
  return copy;
}

// ---------------------------------------------------------------------------------------------
// The JSON Schema of a format.

namespace {

using ojson = nlohmann::ordered_json;

class SchemaWriter {
 public:
  ojson defs = ojson::object();

  ojson object_schema(const ObjectFormat& f) {
    ojson s = body(f);
    ojson out;
    if (s.contains("description")) out["description"] = s["description"];
    out["type"] = "object";
    for (auto it = s.begin(); it != s.end(); ++it)
      if (it.key() != "description") out[it.key()] = it.value();
    out["unevaluatedProperties"] = false;  // sees the keys of every case that applies
    return out;
  }

  ojson reference(const FormatPtr& format) {
    if (format->name.empty()) return object_schema(*format);
    const auto [it, inserted] = names_.emplace(format->name, format.get());
    if (!inserted && it->second != format.get())
      throw std::logic_error("format table: two different formats are named \"" + format->name + "\"");
    if (inserted) {
      defs[format->name] = nullptr;  // keeps the order of first use, and stops a recursion
      defs[format->name] = object_schema(*format);
    }
    return {{"$ref", "#/$defs/" + format->name}};
  }

 private:
  // required, properties and the cases: what an object's schema and a case's "then" share.
  ojson body(const ObjectFormat& f) {
    ojson s;
    if (!f.description.empty()) s["description"] = f.description;
    ojson required = ojson::array(), properties = ojson::object();
    for (const FieldFormat& field : f.fields) {
      if (field.required) required.push_back(field.key);
      properties[field.key] = field_schema(field);
    }
    if (!required.empty()) s["required"] = required;
    if (!properties.empty()) s["properties"] = properties;
    ojson all = ojson::array();
    for (const FormatCase& c : f.cases) all.push_back({{"if", condition(c)}, {"then", body(c.then)}});
    if (!all.empty()) s["allOf"] = all;
    return s;
  }

  static ojson condition(const FormatCase& c) {
    if (c.equals) return {{"properties", {{c.key, {{"const", *c.equals}}}}}, {"required", {c.key}}};
    ojson present = {{"required", {c.key}}};
    return c.absent ? ojson{{"not", present}} : present;
  }

  static void add_bounds(ojson& s, const Range& r) {
    if (std::isfinite(r.lo)) s[r.lo_closed ? "minimum" : "exclusiveMinimum"] = r.lo;
    if (std::isfinite(r.hi)) s[r.hi_closed ? "maximum" : "exclusiveMaximum"] = r.hi;
  }

  static void add_length(ojson& s, const FieldFormat& f) {
    if (f.size != 0) {
      s["minItems"] = f.size;
      s["maxItems"] = f.size;
    } else if (f.min_items != 0) {
      s["minItems"] = f.min_items;
    }
  }

  // The schema of each element of an array field.
  ojson item_schema(const FieldFormat& f) {
    if (f.kind == FieldKind::objects) return reference(f.format);
    if (f.kind == FieldKind::strings) return f.choices.empty() ? ojson{{"type", "string"}} : ojson{{"enum", f.choices}};
    if (f.kind == FieldKind::integers) return {{"type", "integer"}, {"minimum", f.lo}, {"maximum", f.hi}};
    ojson item = {{"type", "number"}};
    add_bounds(item, f.range);
    return item;
  }

  ojson field_schema(const FieldFormat& f) {
    ojson s;
    if (!f.description.empty()) s["description"] = f.description;
    switch (f.kind) {
      case FieldKind::constant:
        s["const"] = f.choices.at(0);
        break;
      case FieldKind::string:
        s["type"] = "string";
        if (f.min_items != 0) s["minLength"] = f.min_items;
        break;
      case FieldKind::choice:
        s["enum"] = f.choices;
        break;
      case FieldKind::boolean:
        s["type"] = "boolean";
        break;
      case FieldKind::integer:
        s["type"] = "integer";
        s["minimum"] = f.lo;
        s["maximum"] = f.hi;
        break;
      case FieldKind::number:
        s["type"] = "number";
        add_bounds(s, f.range);
        break;
      case FieldKind::numbers:
      case FieldKind::integers:
      case FieldKind::strings:
      case FieldKind::objects:
        s["type"] = "array";
        add_length(s, f);
        s["items"] = item_schema(f);
        break;
      case FieldKind::object:
        s.update(reference(f.format));
        break;
      case FieldKind::raw:
        if (f.raw == RawShape::null_or_object) s["type"] = {"null", "object"};
        if (f.raw == RawShape::non_empty_array) {
          s["type"] = "array";
          s["minItems"] = 1;
        }
        break;
    }
    return s;
  }

  std::map<std::string, const ObjectFormat*> names_;
};

}  // namespace

nlohmann::ordered_json json_schema(const ObjectFormat& format, const std::string& title) {
  SchemaWriter writer;
  const ojson root = writer.object_schema(format);
  ojson s;
  s["$schema"] = "https://json-schema.org/draft/2020-12/schema";
  s["title"] = title;
  s["$comment"] = "Generated by `quadtune schema` from the loaders' format tables: do not edit (docs/formats.md).";
  for (auto it = root.begin(); it != root.end(); ++it) s[it.key()] = it.value();
  if (!writer.defs.empty()) s["$defs"] = writer.defs;
  return s;
}

std::string json_schema_text(const ObjectFormat& format, const std::string& title) {
  return json_schema(format, title).dump(2) + "\n";
}

}  // namespace quadtune
