// The one strict, bounded JSON parse behind every loader (docs/formats.md, section 0): duplicate
// keys, nesting depth, number overflow, input size and non-regular files are each an InputError
// naming the file, the JSON pointer and the position; no message echoes a large value whole. That
// each loader reads through it is tested beside the loader (tests/io/test_problem_file.cc,
// tests/io/test_airframe_file.cc, tests/runtime/test_gain_set_file.cc).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <future>

#include "quadtune/core/strict_json.hpp"
#include "test_support.hpp"

namespace quadtune {
namespace {

using nlohmann::json;
using test::nested_arrays;
using test::write_temp_file;

json parse_text(const std::string& text) { return parse_json_text(text, "t.json"); }

// ---- duplicate keys --------------------------------------------------------------------------

TEST(StrictJson, RefusesADuplicateKeyAtTopLevelWithBothPositions) {
  QUADTUNE_EXPECT_INPUT_ERROR([] { parse_text("{\"a\": 1,\n  \"b\": 2,\n  \"a\": 3}"); }, "t.json: /a: ",
                              "duplicate key \"a\"", "at line 3, column 3", "first at line 1, column 2");
}

TEST(StrictJson, RefusesANestedDuplicateKeyWithItsPointer) {
  const std::string text = "{\"flight\": {\"crash\": [0, {\"k\": 1,\n \"k\": 2}]}}";
  QUADTUNE_EXPECT_INPUT_ERROR([&] { parse_text(text); }, "t.json: /flight/crash/1/k: ", "duplicate key \"k\"",
                              "at line 2, column 2", "first at line 1, column 27");
}

TEST(StrictJson, FindsTheKeyPositionPastEscapedQuotes) {
  // The second key a"b (an escaped quote inside) begins at its opening quote, column 13.
  QUADTUNE_EXPECT_INPUT_ERROR([] { parse_text(R"({"a\"b": 1, "a\"b": 2})"); }, "duplicate key \"a\"b\"",
                              "at line 1, column 13", "first at line 1, column 2");
}

TEST(StrictJson, AcceptsTheSameKeyInSiblingObjectsAndKeepsTheValue) {
  const json j = parse_text(R"({"x": [{"a": 1}, {"a": 2.5, "b": {"a": "s"}}], "a": null})");
  EXPECT_EQ(j["x"][0]["a"], 1);
  EXPECT_EQ(j["x"][1]["a"], 2.5);
  EXPECT_EQ(j["x"][1]["b"]["a"], "s");
  EXPECT_TRUE(j["a"].is_null());
  EXPECT_EQ(j, json::parse(R"({"x": [{"a": 1}, {"a": 2.5, "b": {"a": "s"}}], "a": null})"));
}

// ---- nesting depth ---------------------------------------------------------------------------

TEST(StrictJson, RefusesA100000DeepArrayUnderAKeyWithAMessage) {
  // About 87 000 levels overflow the stack in nlohmann's recursive copy and dump (issue 12).
  const std::string path = write_temp_file("deep.json", "{\"name\": " + nested_arrays(100000) + "}");
  QUADTUNE_EXPECT_INPUT_ERROR([&] { JsonReader::parse_file(path); }, path + ": /name/0/0/0/",
                              "nested deeper than 64 levels");
}

TEST(StrictJson, AcceptsExactly64LevelsAndRefuses65) {
  // The top-level object is level 1.
  EXPECT_NO_THROW(parse_text("{\"a\": " + nested_arrays(63) + "}"));
  QUADTUNE_EXPECT_INPUT_ERROR([] { parse_text("{\"a\": " + nested_arrays(64) + "}"); }, "nested deeper than 64");
  EXPECT_NO_THROW(parse_text(nested_arrays(64)));
  QUADTUNE_EXPECT_INPUT_ERROR([] { parse_text(nested_arrays(65)); }, "nested deeper than 64");
}

// ---- numbers ---------------------------------------------------------------------------------

TEST(StrictJson, ANumberOverflowingADoubleNamesFileAndPointer) {
  const std::string path = write_temp_file("overflow.json", "{\"flight\": {\"duration_s\": 1e400}}");
  const std::string message = test::input_error_message([&] { JsonReader::parse_file(path); });
  EXPECT_NE(message.find(path + ": /flight/duration_s: number 1e400"), std::string::npos) << message;
  EXPECT_NE(message.find("overflows a double"), std::string::npos) << message;
  EXPECT_EQ(message.find("json.exception"), std::string::npos) << message;
  QUADTUNE_EXPECT_INPUT_ERROR([] { parse_text("[1, -1e400]"); }, "t.json: /1: number -1e400", "overflows");
}

TEST(StrictJson, AnIntegerLiteralBeyond64BitsIsRefusedNotRounded) {
  QUADTUNE_EXPECT_INPUT_ERROR([] { parse_text("{\"n\": {\"count\": 123456789012345678901}}"); },
                              "t.json: /n/count: integer 123456789012345678901", "does not fit in a 64-bit integer");
  QUADTUNE_EXPECT_INPUT_ERROR([] { parse_text("[-9223372036854775809]"); }, "/0: integer -9223372036854775809");
  // Within 64 bits, and doubles in exponent or decimal form, are numbers as usual.
  const json j = parse_text("[18446744073709551615, -9223372036854775808, 1e300, 2.5, 1E2]");
  EXPECT_EQ(j[0].get<std::uint64_t>(), 18446744073709551615u);
  EXPECT_EQ(j[1].get<std::int64_t>(), std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(j[2].get<double>(), 1e300);
}

TEST(StrictJson, AnUnsignedIntegerAboveLongIsOutOfRangeNotNegative) {
  const json j = parse_text("{\"count\": 18446744073709551615}");
  JsonReader r(j, "t.json");
  const std::string message = test::input_error_message([&] { r.integer("count", 1, 100000); });
  EXPECT_NE(message.find("t.json: /count: value 18446744073709551615 is out of range"), std::string::npos) << message;
  EXPECT_EQ(message.find("-1"), std::string::npos) << message;
}

// ---- syntax ----------------------------------------------------------------------------------

TEST(StrictJson, ASyntaxErrorNamesFilePositionAndPointerWithoutLibraryPrefix) {
  const std::string message = test::input_error_message([] { parse_text("{\"a\": {\"b\": tru}}"); });
  EXPECT_NE(message.find("t.json: not valid JSON at line 1, column"), std::string::npos) << message;
  EXPECT_NE(message.find("/a/b"), std::string::npos) << message;
  EXPECT_EQ(message.find("json.exception"), std::string::npos) << message;
  QUADTUNE_EXPECT_INPUT_ERROR([] { parse_text("{\"a\": 1} x"); }, "t.json: not valid JSON");
  QUADTUNE_EXPECT_INPUT_ERROR([] { parse_text(""); }, "t.json: not valid JSON");
}

TEST(StrictJson, ASyntaxErrorInAHugeStringIsCutInTheMessage) {
  const std::string message = test::input_error_message([] { parse_text("[\"" + std::string(1 << 20, 'x')); });
  EXPECT_NE(message.find("t.json: not valid JSON"), std::string::npos) << message;
  EXPECT_LT(message.size(), 400u) << message.substr(0, 400);
}

// ---- files -----------------------------------------------------------------------------------

TEST(StrictJson, RefusesADirectoryNamingIt) {
  const std::string dir = test::temp_path("a_directory.json");
  std::filesystem::create_directories(dir);
  QUADTUNE_EXPECT_INPUT_ERROR([&] { JsonReader::parse_file(dir); }, dir + ": is a directory, not a regular file");
}

TEST(StrictJson, RefusesAFifoWithoutBlocking) {
  const std::string fifo = test::temp_path("fifo.json");
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto result = std::async(std::launch::async, [&] { return test::input_error_message([&] { JsonReader::parse_file(fifo); }); });
  if (result.wait_for(std::chrono::seconds(20)) != std::future_status::ready) {
    // Release the blocked reader (a writer that opens and closes gives it end of file), then fail.
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
    ADD_FAILURE() << "reading a FIFO blocked";
  }
  const std::string message = result.get();
  EXPECT_NE(message.find(fifo + ": is a FIFO (named pipe), not a regular file"), std::string::npos) << message;
  ::unlink(fifo.c_str());
}

TEST(StrictJson, RefusesADeviceWithoutReadingIt) {
  QUADTUNE_EXPECT_INPUT_ERROR([] { JsonReader::parse_file("/dev/zero"); }, "/dev/zero: is a character device");
}

TEST(StrictJson, RefusesAnOversizedFileBeforeReadingIt) {
  const std::string path = write_temp_file("huge.json", "[]");
  std::filesystem::resize_file(path, kMaxInputFileBytes + 1);  // sparse: nothing written
  QUADTUNE_EXPECT_INPUT_ERROR([&] { JsonReader::parse_file(path); }, path + ": the file is 16 MiB",
                              "more than the limit of 16 MiB");
  std::filesystem::remove(path);
  // At the limit a file is read (and here fails as JSON, which it is not).
  const std::string small = write_temp_file("small.json", "[1, 2, 3]");
  EXPECT_EQ(read_input_file(small, 9), "[1, 2, 3]");
  QUADTUNE_EXPECT_INPUT_ERROR([&] { read_input_file(small, 8); }, small + ": the file is", "more than the limit");
}

TEST(StrictJson, AMissingFileIsAnInputErrorNamingIt) {
  QUADTUNE_EXPECT_INPUT_ERROR([] { JsonReader::parse_file("/nonexistent/x.json"); },
                              "/nonexistent/x.json: cannot open the file");
}

// ---- describe_value --------------------------------------------------------------------------

TEST(StrictJson, DescribeValueCutsHugeAndDeepValues) {
  EXPECT_EQ(describe_value(json(-1.5)), "-1.5");
  EXPECT_EQ(describe_value(json(std::int64_t{9007199254740993})), "9007199254740993");  // exact, not 9.007e15
  EXPECT_EQ(describe_value(json::parse(R"({"a": [1, 2]})")), R"({"a":[1,2]})");

  EXPECT_LE(describe_value(json(std::string(10 << 20, 'x'))).size(), 60u);
  json wide = json::array();
  for (int i = 0; i < 200000; ++i) wide.push_back(i);
  EXPECT_LE(describe_value(wide).size(), 60u);
  // Built iteratively: 200 000 levels, deeper than a recursive dump survives.
  json deep = json::array();
  json* inner = &deep;
  for (int i = 0; i < 200000; ++i) {
    inner->push_back(json::array());
    inner = &inner->back();
  }
  const std::string d = describe_value(deep);
  EXPECT_LE(d.size(), 60u);
  EXPECT_EQ(d.substr(0, 5), "[[[[[");
  // A cut through a multi-byte character does not throw.
  std::string utf8;
  for (int i = 0; i < 100; ++i) utf8 += "\xc3\xa9";  // é
  EXPECT_NO_THROW(describe_value(json(utf8)));
  EXPECT_LE(describe_value(json(utf8)).size(), 60u);
}

// "Did you mean": the nearest spelling within a few edits.
TEST(StrictJson, NearestSpellingAllowsAFewEditsByLength) {
  const std::vector<std::string> keys = {"mass_kg", "inertia_kgm2", "gravity_mps2", "rotors"};
  EXPECT_EQ(nearest_spelling("mas_kg", keys), "mass_kg");          // one deletion
  EXPECT_EQ(nearest_spelling("intertia_kgm", keys), "inertia_kgm2"); // two edits in 12 characters
  EXPECT_EQ(nearest_spelling("rotrs", keys), "rotors");
  EXPECT_EQ(nearest_spelling("rtr", keys), "");                    // three edits in 3 characters: no guess
  EXPECT_EQ(nearest_spelling("colour", keys), "");
  EXPECT_EQ(nearest_spelling("sinsu", {"sines", "hold", "step"}), "sines");
}

}  // namespace
}  // namespace quadtune
