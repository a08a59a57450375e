#pragma once
// The journal of a tuning run (docs/formats.md §9): every evaluation's whole result, bit for bit,
// appended as it is made to <out>/tuning_journal.bin, so that `quadtune tune --resume DIR` can
// replay an interrupted run to the point it reached (the seeded optimizers ask for the same points
// again) and fly on from there, ending on the bytes an uninterrupted run writes.
//
// Layout: the line "quadtune tuning journal v1", one line of JSON (the fingerprint: SHA-256 of
// the problem file, the starting gain set, the training set and the effective options), then one
// record per evaluation: 'R', a little-endian u32 payload length, the payload, its u64 FNV-1a
// checksum. A record cut short by a kill (or failing its checksum) ends the journal there.
#include <cstddef>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadtune/tune/tuner.hpp"

namespace quadtune {

inline constexpr const char* kJournalFile = "tuning_journal.bin";
// The largest journal --resume reads (docs/formats.md §9): a regular file of at most 1 GiB.
inline constexpr std::size_t kMaxJournalBytes = std::size_t{1} << 30;

// An earlier run's journal, read whole. Throws InputError naming the file when it is not a journal.
struct JournalRecord {
  nlohmann::json fingerprint;
  std::vector<JournalEntry> entries;
  bool cut_short = false;  // the last record was incomplete (a killed run) and was dropped
};
JournalRecord read_journal(const std::string& path);

// Writes a journal, replaying `earlier` first (TuningRun takes entries back with next()).
class JournalFile final : public EvaluationJournal {
 public:
  JournalFile(const std::string& path, const nlohmann::json& fingerprint, std::vector<JournalEntry> earlier = {});
  ~JournalFile() override;
  JournalFile(const JournalFile&) = delete;
  JournalFile& operator=(const JournalFile&) = delete;
  bool next(JournalEntry& entry) override;
  void append(const JournalEntry& entry) override;

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<JournalEntry> earlier_;
  std::size_t at_ = 0;
};

// The first fingerprint field in which two journals differ ("" when none).
std::string fingerprint_difference(const nlohmann::json& recorded, const nlohmann::json& now);

}  // namespace quadtune
