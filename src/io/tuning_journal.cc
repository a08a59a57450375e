#include "quadtune/io/tuning_journal.hpp"

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "quadtune/core/strict_json.hpp"

namespace quadtune {
namespace {

constexpr const char* kMagic = "quadtune tuning journal v1";

std::uint64_t fnv1a(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ULL;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

// Bytes as the machine holds them: the journal is read back by the same build on the same
// machine (docs/formats.md §9), never exchanged.
class Out {
 public:
  template <typename T>
  void put(const T& v) {
    bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void put(const std::vector<double>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    bytes.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
  }
  std::string bytes;
};

class In {
 public:
  explicit In(const std::string& b) : bytes_(b) {}
  template <typename T>
  void get(T& v) {
    take(&v, sizeof v);
  }
  void get(std::vector<double>& v) {
    std::uint64_t n = 0;
    get(n);
    if (n > (bytes_.size() - at_) / sizeof(double)) throw std::runtime_error("truncated");
    v.resize(static_cast<std::size_t>(n));
    take(v.data(), v.size() * sizeof(double));
  }
  bool done() const { return at_ == bytes_.size(); }

 private:
  void take(void* out, std::size_t n) {
    if (n == 0) return;  // an empty vector's data() may be null: memcpy must not see it (UBSan)
    if (n > bytes_.size() - at_) throw std::runtime_error("truncated");
    std::memcpy(out, bytes_.data() + at_, n);
    at_ += n;
  }
  const std::string& bytes_;
  std::size_t at_ = 0;
};

std::string encode(const JournalEntry& e) {
  Out o;
  o.put(static_cast<std::uint8_t>(e.kind));
  o.put(static_cast<std::uint8_t>(e.gradient));
  o.put(static_cast<std::uint8_t>(e.time_up));
  o.put(e.elapsed_s);
  o.put(e.stage_elapsed_s);
  o.put(e.theta);
  const Evaluation& v = e.evaluation;
  o.put(v.cost);
  o.put(v.terms.track);
  o.put(v.terms.effort);
  o.put(v.terms.chatter);
  o.put(v.terms.saturation);
  o.put(v.terms.crash);
  o.put(static_cast<std::int32_t>(v.crashed));
  o.put(v.gradient);
  o.put(e.residuals);
  o.put(e.jacobian);
  return o.bytes;
}

JournalEntry decode(const std::string& payload) {
  In in(payload);
  JournalEntry e;
  std::uint8_t kind = 0, gradient = 0, time_up = 0;
  in.get(kind);
  in.get(gradient);
  in.get(time_up);
  if (kind > 1) throw std::runtime_error("unknown kind");
  e.kind = static_cast<JournalEntry::Kind>(kind);
  e.gradient = gradient != 0;
  e.time_up = time_up != 0;
  in.get(e.elapsed_s);
  in.get(e.stage_elapsed_s);
  in.get(e.theta);
  Evaluation& v = e.evaluation;
  in.get(v.cost);
  in.get(v.terms.track);
  in.get(v.terms.effort);
  in.get(v.terms.chatter);
  in.get(v.terms.saturation);
  in.get(v.terms.crash);
  std::int32_t crashed = 0;
  in.get(crashed);
  v.crashed = crashed;
  in.get(v.gradient);
  in.get(e.residuals);
  in.get(e.jacobian);
  if (!in.done()) throw std::runtime_error("trailing bytes");
  return e;
}

}  // namespace

JournalRecord read_journal(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw InputError(path + ": cannot read the tuning journal (is this a tune's output directory?)");
  // The loaders' rules (core/strict_json.hpp): a regular file, at most kMaxJournalBytes.
  const std::string bytes = read_input_file(path, kMaxJournalBytes);
  const std::size_t line1 = bytes.find('\n');
  if (line1 == std::string::npos || bytes.compare(0, line1, kMagic) != 0)
    throw InputError(path + ": not a tuning journal: the first line must be \"" + std::string(kMagic) + "\"");
  const std::size_t line2 = bytes.find('\n', line1 + 1);
  if (line2 == std::string::npos) throw InputError(path + ": line 2: the journal's fingerprint is missing");
  JournalRecord record;
  // The strict reader: its nesting cap and its messages (the file, the pointer, the position).
  record.fingerprint = parse_json_text(bytes.substr(line1 + 1, line2 - line1 - 1), path + " (line 2, the fingerprint)");
  if (!record.fingerprint.is_object()) throw InputError(path + ": line 2: the fingerprint must be a JSON object");
  std::size_t at = line2 + 1;
  while (at < bytes.size()) {
    std::uint32_t length = 0;
    if (bytes[at] != 'R' || bytes.size() - at < 1 + sizeof length) break;
    std::memcpy(&length, bytes.data() + at + 1, sizeof length);
    const std::size_t need = 1 + sizeof length + static_cast<std::size_t>(length) + sizeof(std::uint64_t);
    if (bytes.size() - at < need) break;
    const std::string payload = bytes.substr(at + 1 + sizeof length, length);
    std::uint64_t checksum = 0;
    std::memcpy(&checksum, bytes.data() + at + 1 + sizeof length + length, sizeof checksum);
    if (checksum != fnv1a(payload)) break;
    try {
      record.entries.push_back(decode(payload));
    } catch (const std::runtime_error&) {
      break;
    }
    at += need;
  }
  record.cut_short = at < bytes.size();
  return record;
}

JournalFile::JournalFile(const std::string& path, const nlohmann::json& fingerprint, std::vector<JournalEntry> earlier)
    : path_(path), earlier_(std::move(earlier)) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) throw std::runtime_error("cannot write the tuning journal " + path);
  const std::string header = std::string(kMagic) + "\n" + fingerprint.dump() + "\n";
  if (std::fwrite(header.data(), 1, header.size(), file_) != header.size() || std::fflush(file_) != 0)
    throw std::runtime_error("cannot write the tuning journal " + path);
}

JournalFile::~JournalFile() {
  if (file_) std::fclose(file_);
}

bool JournalFile::next(JournalEntry& entry) {
  if (at_ >= earlier_.size()) {
    earlier_.clear();  // replayed: the memory goes
    earlier_.shrink_to_fit();
    return false;
  }
  entry = std::move(earlier_[at_++]);
  return true;
}

void JournalFile::append(const JournalEntry& entry) {
  const std::string payload = encode(entry);
  const auto length = static_cast<std::uint32_t>(payload.size());
  const std::uint64_t checksum = fnv1a(payload);
  std::string record(1, 'R');
  record.append(reinterpret_cast<const char*>(&length), sizeof length);
  record += payload;
  record.append(reinterpret_cast<const char*>(&checksum), sizeof checksum);
  // Flushed at once: a signal or a kill loses at most the record being written.
  if (std::fwrite(record.data(), 1, record.size(), file_) != record.size() || std::fflush(file_) != 0)
    throw std::runtime_error("cannot write the tuning journal " + path_);
}

std::string fingerprint_difference(const nlohmann::json& recorded, const nlohmann::json& now) {
  for (auto it = now.begin(); it != now.end(); ++it)
    if (!recorded.contains(it.key()) || recorded.at(it.key()) != it.value()) return it.key();
  for (auto it = recorded.begin(); it != recorded.end(); ++it)
    if (!now.contains(it.key())) return it.key();
  return "";
}

}  // namespace quadtune
