// The output directory (io/output_files.hpp, docs/formats.md §0.1) and the tuning journal
// (io/tuning_journal.hpp, §9): a committed run replaces the whole old directory, an uncommitted one
// leaves it as it was and removes its staging directory and the parents it made; stray
// temporaries of this process are not committed; the journal gives back every entry bit for bit
// and ends at a record cut short or failing its checksum.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "quadtune/core/strict_json.hpp"
#include "quadtune/io/output_files.hpp"
#include "quadtune/io/tuning_journal.hpp"

namespace quadtune {
namespace {
namespace fs = std::filesystem;

class OutputFiles : public testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("quadtune_output_files_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string at(const std::string& name) const { return (root_ / name).string(); }
  static void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
  std::vector<std::string> listing(const std::string& dir) const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  fs::path root_;
};

TEST_F(OutputFiles, CommitReplacesTheWholeOldDirectory) {
  fs::create_directories(at("out/sub"));
  write(at("out/stale.txt"), "old");
  write(at("out/sub/old.csv"), "old");
  EXPECT_THROW(OutputDirectory(at("out"), false, "--out"), InputError);  // not empty, no --force
  {
    OutputDirectory out(at("out"), true, "--out");
    EXPECT_NE(out.path(), at("out"));
    EXPECT_EQ(fs::path(out.path()).parent_path(), root_);
    write(out.path() + "/gains.json", "new");
    write(out.path() + "/figure.png.tmp." + std::to_string(::getpid()), "half");  // a stray temporary
    EXPECT_EQ(listing(at("out")), (std::vector<std::string>{"stale.txt", "sub"}));  // untouched until commit
    out.commit();
  }
  EXPECT_EQ(listing(at("out")), std::vector<std::string>{"gains.json"});
  EXPECT_EQ(listing(root_.string()), std::vector<std::string>{"out"});  // no staging or old directory left
}

TEST_F(OutputFiles, AnUncommittedRunLeavesNothing) {
  fs::create_directories(at("kept"));
  write(at("kept/result.txt"), "old");
  {
    OutputDirectory out(at("kept"), true, "--out");
    write(out.path() + "/gains.json", "new");
  }
  EXPECT_EQ(listing(at("kept")), std::vector<std::string>{"result.txt"});
  {
    OutputDirectory out(at("a/b/c"), false, "--out");  // parents made for it
    EXPECT_TRUE(fs::is_directory(at("a/b")));
  }
  EXPECT_EQ(listing(root_.string()), std::vector<std::string>{"kept"});  // and removed again
}

TEST_F(OutputFiles, RefusesWhatIsNotADirectoryOfItsOwn) {
  write(at("file"), "x");
  ASSERT_EQ(::mkfifo(at("fifo").c_str(), 0600), 0);
  fs::create_symlink(at("fifo"), at("fifo_link"));
  fs::create_directories(at("real"));
  write(at("real/x"), "x");
  fs::create_symlink(at("real"), at("dir_link"));
  for (const std::string& bad : {at("file"), at("fifo"), at("fifo_link"), at("file/sub"), std::string("."),
                                 std::string(".."), at("real/.."), std::string("/"), std::string("")})
    EXPECT_THROW(OutputDirectory(bad, true, "--out"), InputError) << bad;
  EXPECT_THROW(OutputDirectory::check(at("dir_link"), false, "--out"), InputError);  // not empty
  OutputDirectory linked(at("dir_link"), true, "--out");
  linked.commit();
  EXPECT_TRUE(fs::is_symlink(at("dir_link")));  // the link stays, its directory is replaced
  EXPECT_TRUE(listing(at("real")).empty());
  EXPECT_NO_THROW(OutputDirectory::check(at("kept_before"), false, "--out", false));
  write(at("kept_file"), "x");
  EXPECT_THROW(check_output_file(at("kept_file"), false, "--out"), InputError);
  EXPECT_NO_THROW(check_output_file(at("kept_file"), true, "--out"));
  EXPECT_THROW(check_output_file(at("fifo"), true, "--out"), InputError);
  EXPECT_NO_THROW(check_output_file(at("absent"), false, "--out"));
}

TEST_F(OutputFiles, TheJournalGivesBackEveryEntryBitForBit) {
  const nlohmann::json fingerprint = {{"problem_sha256", "ab"}, {"options_sha256", "cd"}};
  std::vector<JournalEntry> entries(3);
  entries[0].theta = {0.25, 1.0 / 3.0};
  entries[0].evaluation.cost = 0.1 + 0.2;
  entries[0].evaluation.terms.crash = 5e-324;  // a denormal
  entries[0].evaluation.crashed = 2;
  entries[0].time_up = true;
  entries[1].kind = JournalEntry::kResiduals;
  entries[1].gradient = true;
  entries[1].theta = {0.5, 0.75};
  entries[1].residuals = {1.0, -0.0};
  entries[1].jacobian = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), 1e300, 2.0};
  entries[1].evaluation.gradient = {1.5, -2.5};
  entries[2].theta = {0.125, 0.0};
  entries[2].elapsed_s = 12.5;
  entries[2].stage_elapsed_s = 1.25;
  const std::string path = at("journal.bin");
  {
    JournalFile journal(path, fingerprint);
    for (const JournalEntry& e : entries) journal.append(e);
  }
  const auto same = [](const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
  };
  JournalRecord read = read_journal(path);
  EXPECT_EQ(read.fingerprint, fingerprint);
  EXPECT_FALSE(read.cut_short);
  ASSERT_EQ(read.entries.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const JournalEntry &a = entries[i], &b = read.entries[i];
    EXPECT_EQ(a.kind, b.kind);
    EXPECT_EQ(a.gradient, b.gradient);
    EXPECT_EQ(a.time_up, b.time_up);
    EXPECT_TRUE(same(a.theta, b.theta));
    EXPECT_TRUE(same(a.residuals, b.residuals));
    EXPECT_TRUE(same(a.jacobian, b.jacobian));
    EXPECT_TRUE(same(a.evaluation.gradient, b.evaluation.gradient));
    EXPECT_TRUE(same({a.evaluation.cost, a.evaluation.terms.track, a.evaluation.terms.effort, a.evaluation.terms.chatter,
                      a.evaluation.terms.saturation, a.evaluation.terms.crash, a.elapsed_s, a.stage_elapsed_s},
                     {b.evaluation.cost, b.evaluation.terms.track, b.evaluation.terms.effort, b.evaluation.terms.chatter,
                      b.evaluation.terms.saturation, b.evaluation.terms.crash, b.elapsed_s, b.stage_elapsed_s}));
    EXPECT_EQ(a.evaluation.crashed, b.evaluation.crashed);
  }
  // A kill in the middle of the last record: the journal ends before it.
  const auto size = fs::file_size(path);
  fs::resize_file(path, size - 3);
  read = read_journal(path);
  EXPECT_TRUE(read.cut_short);
  EXPECT_EQ(read.entries.size(), 2u);
  // A flipped byte in the second record: its checksum fails, the journal ends before it.
  {
    JournalFile journal(path, fingerprint);
    for (const JournalEntry& e : entries) journal.append(e);
  }
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::size_t first_length = 0;
  std::memcpy(&first_length, bytes.data() + bytes.find('\n', bytes.find('\n') + 1) + 2, 4);
  const std::size_t record2 = bytes.find('\n', bytes.find('\n') + 1) + 1 + 1 + 4 + first_length + 8;
  bytes[record2 + 20] ^= 0x01;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  read = read_journal(path);
  EXPECT_EQ(read.entries.size(), 1u);
  EXPECT_TRUE(read.cut_short);
  // Not a journal at all.
  write(at("other.bin"), "hello\n{}\n");
  EXPECT_THROW(read_journal(at("other.bin")), InputError);
  EXPECT_THROW(read_journal(at("absent.bin")), InputError);
  EXPECT_EQ(fingerprint_difference(fingerprint, {{"problem_sha256", "ab"}, {"options_sha256", "ce"}}), "options_sha256");
  EXPECT_EQ(fingerprint_difference(fingerprint, fingerprint), "");
}

// A journal is an input too: the loaders' rules hold for it (docs/formats.md §9). A FIFO would block
// the read forever, a link to /dev/zero would be read without end, a fingerprint nested 200 000
// arrays deep overflowed the stack of the JSON library's recursive parser.
TEST_F(OutputFiles, TheJournalIsReadByTheLoadersRules) {
  const auto refusal = [](const std::string& path) -> std::string {
    try {
      read_journal(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "accepted";
  };
  const std::string fifo = at("fifo.bin");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(refusal(fifo).find("not a regular file"), std::string::npos) << refusal(fifo);
  const std::string zero = at("zero.bin");
  fs::create_symlink("/dev/zero", zero);
  EXPECT_NE(refusal(zero).find("not a regular file"), std::string::npos) << refusal(zero);
  const std::string deep = at("deep.bin");
  write(deep, "quadtune tuning journal v1\n" + std::string(200000, '[') + std::string(200000, ']') + "\n");
  EXPECT_NE(refusal(deep).find("nested deeper than"), std::string::npos) << refusal(deep);
  EXPECT_NE(refusal(deep).find("deep.bin (line 2, the fingerprint)"), std::string::npos) << refusal(deep);
}

}  // namespace
}  // namespace quadtune
