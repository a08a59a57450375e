// Format tables (core/json_format.hpp): a reader bound to a table applies the table's rules with
// the messages of the unbound reader, refuses a key the table does not list as a programming
// error, sees the keys of a case only when its condition holds; json_schema() states the same
// rules as JSON Schema keywords.
#include "quadtune/core/json_format.hpp"

#include <stdexcept>

#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;

const ObjectFormat& shape_format() {
  static const FormatPtr point = share(ObjectFormat("A point.", "point").numbers("at", 2, Range::any(), "m"));
  static const ObjectFormat f =
      ObjectFormat("A shape.")
          .number("scale", Range::left_open(0.0, 10.0), "")
          .integer("count", 1, 4, "")
          .choices("spin", 2, {"cw", "ccw"}, "")
          .size_message("must list two spins, got {got}")
          .objects("points", point, "")
          .at_least(1, "needs a point")
          .variants("type", "", {{"circle", ObjectFormat().number("radius", Range::positive(), "")},
                                 {"square", ObjectFormat().number("side", Range::positive(), "").optional()}});
  return f;
}

json circle() {
  return json::parse(R"({"scale": 1, "count": 2, "spin": ["cw", "ccw"], "points": [{"at": [0, 1]}],
                         "type": "circle", "radius": 3})");
}

void read_shape(const json& j) {
  JsonReader r(j, "t.json", "", &shape_format());
  r.number("scale");
  r.integer("count");
  r.strings("spin");
  for (JsonReader p : r.objects("points")) {
    p.numbers("at");
    p.finish();
  }
  if (r.choice("type") == 0) r.number("radius");
  r.finish();
}

std::string rejection(const json& j) { return test::rejection([&] { read_shape(j); }); }

TEST(JsonFormat, ABoundReaderAppliesTheTablesRulesWithTheirMessages) {
  EXPECT_NO_THROW(read_shape(circle()));
  json j = circle();
  j["scale"] = 0;
  EXPECT_EQ(rejection(j), "t.json: /scale: value 0 is out of range: must be in (0, 10]");
  j = circle();
  j["count"] = 5;
  EXPECT_EQ(rejection(j), "t.json: /count: value 5 is out of range: must be an integer in [1, 4]");
  j = circle();
  j["spin"] = {"cw"};
  EXPECT_EQ(rejection(j), "t.json: /spin: must list two spins, got 1");
  j = circle();
  j["spin"][1] = "up";
  EXPECT_EQ(rejection(j), "t.json: /spin/1: value \"up\" must be \"cw\" or \"ccw\"");
  j = circle();
  j["points"] = json::array();
  EXPECT_EQ(rejection(j), "t.json: /points: needs a point");
  j = circle();
  j["points"][0]["at"] = {1};
  EXPECT_EQ(rejection(j), "t.json: /points/0/at: must have exactly 2 elements, got 1");
  j = circle();
  j["type"] = "square";
  EXPECT_EQ(rejection(j), "t.json: /radius: unknown key (check its spelling against the format's schema)");
}

TEST(JsonFormat, AKeyTheTableDoesNotListIsAProgrammingError) {
  const json j = circle();
  JsonReader r(j, "t.json", "", &shape_format());
  EXPECT_THROW(r.number("radious"), std::logic_error);
  EXPECT_THROW(r.number("scale", Range::any()), std::logic_error);  // the rule is the table's
  EXPECT_THROW(r.string("scale"), std::logic_error);                // a number read as a string
  const json square_json = json::parse(R"({"type": "square"})");
  JsonReader square(square_json, "t.json", "", &shape_format());
  EXPECT_THROW(square.number("radius"), std::logic_error);  // a circle's key
  JsonReader unbound(j, "t.json");
  EXPECT_THROW(unbound.number("scale"), std::logic_error);  // no table, no rule
}

TEST(JsonFormat, TheSchemaStatesTheTablesRules) {
  const nlohmann::ordered_json s = json_schema(shape_format(), "shape");
  EXPECT_EQ(s["$schema"], "https://json-schema.org/draft/2020-12/schema");
  EXPECT_EQ(s["type"], "object");
  EXPECT_EQ(s["unevaluatedProperties"], false);
  EXPECT_EQ(s["required"], nlohmann::ordered_json({"scale", "count", "spin", "points", "type"}));
  const auto& scale = s["properties"]["scale"];
  EXPECT_EQ(scale["exclusiveMinimum"], 0.0);
  EXPECT_EQ(scale["maximum"], 10.0);
  EXPECT_FALSE(scale.contains("minimum"));
  EXPECT_EQ(s["properties"]["count"]["minimum"], 1);
  EXPECT_EQ(s["properties"]["spin"]["minItems"], 2);
  EXPECT_EQ(s["properties"]["spin"]["items"]["enum"], nlohmann::ordered_json({"cw", "ccw"}));
  EXPECT_EQ(s["properties"]["points"]["minItems"], 1);
  EXPECT_EQ(s["properties"]["points"]["items"]["$ref"], "#/$defs/point");
  EXPECT_EQ(s["$defs"]["point"]["properties"]["at"]["maxItems"], 2);
  EXPECT_EQ(s["properties"]["type"]["enum"], nlohmann::ordered_json({"circle", "square"}));
  const auto& circle_case = s["allOf"][0];
  EXPECT_EQ(circle_case["if"]["properties"]["type"]["const"], "circle");
  EXPECT_EQ(circle_case["then"]["required"], nlohmann::ordered_json({"radius"}));
  EXPECT_FALSE(s["allOf"][1]["then"].contains("required"));  // the square's side is optional
}

}  // namespace
}  // namespace quadtune
