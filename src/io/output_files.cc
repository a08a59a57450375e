#include "quadtune/io/output_files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "quadtune/core/input_files.hpp"
#include "quadtune/core/strict_json.hpp"

namespace quadtune {
namespace fs = std::filesystem;

namespace {

std::string pid_suffix() { return ".tmp." + std::to_string(::getpid()); }

// The hidden sibling ".<name><tag>.tmp.<pid>" of the target t (the staging directory, or the old
// target moved aside).
std::string hidden_sibling(const fs::path& t, const char* tag) {
  std::string name = ".";
  name += t.filename().string();
  name += tag;
  name += pid_suffix();
  return (t.parent_path() / name).string();
}

// What lstat/stat say a path is.
enum class Kind { missing, directory, regular, symlink, special };
Kind kind_of(const std::string& path, bool follow) {
  struct stat st {};
  if ((follow ? ::stat(path.c_str(), &st) : ::lstat(path.c_str(), &st)) != 0) return Kind::missing;
  if (S_ISLNK(st.st_mode)) return Kind::symlink;
  if (S_ISDIR(st.st_mode)) return Kind::directory;
  if (S_ISREG(st.st_mode)) return Kind::regular;
  return Kind::special;
}

// The target without trailing slashes or "." components; "", ".", ".." and "/" are refused.
fs::path normalised_target(const std::string& target, const std::string& option) {
  if (target.empty()) throw InputError(option + ": an empty path: give the output directory");
  std::string raw = target;
  while (raw.size() > 1 && raw.back() == '/') raw.pop_back();
  const std::string leaf = fs::path(raw).filename().string();  // as given: "a/.." is not "a"'s parent
  if (leaf.empty() || leaf == "." || leaf == ".." || raw == "/")
    throw InputError(option + ": \"" + target + "\" must name a directory of its own, not \".\", \"..\" or \"/\" "
                     "(docs/formats.md §0.1)");
  return fs::path(raw).lexically_normal();
}

// The nearest of `path` and its parents that exists ("." for a relative path none of whose
// components exist).
fs::path existing_ancestor(fs::path path) {
  for (;;) {
    if (path.empty()) return ".";
    if (kind_of(path.string(), true) != Kind::missing || path == path.parent_path()) return path;
    path = path.parent_path();
  }
}

// The place an output goes (`parent`, or the nearest of its parents that exists: the missing ones
// are made) must be a directory this process may write in.
void check_writable_place(const fs::path& parent, const std::string& target, const std::string& option) {
  const fs::path place = existing_ancestor(parent);
  if (kind_of(place.string(), true) != Kind::directory)
    throw InputError(option + ": " + target + ": " + place.string() + " is not a directory");
  if (::access(place.c_str(), W_OK | X_OK) != 0)
    throw InputError(option + ": " + target + ": cannot write in " + place.string() + ": " + std::strerror(errno) +
                     " (the output's place must be writable)");
}

// A directory another file system (or a bind mount) is mounted on: rename(2) cannot replace it
// (EBUSY), so the run could not put its results there at the end.
bool is_mount_point(const fs::path& dir) {
#ifdef STATX_ATTR_MOUNT_ROOT
  struct statx sx {};
  if (::statx(AT_FDCWD, dir.c_str(), 0, STATX_BASIC_STATS, &sx) == 0 && (sx.stx_attributes_mask & STATX_ATTR_MOUNT_ROOT))
    return (sx.stx_attributes & STATX_ATTR_MOUNT_ROOT) != 0;
#endif
  struct stat here {}, parent {};  // a kernel before 5.8: another device than the parent's
  return ::stat(dir.c_str(), &here) == 0 && ::stat((dir / "..").c_str(), &parent) == 0 && here.st_dev != parent.st_dev;
}

// The first input file of this run (input_files_read) inside the directory `dir`, other than
// `carried_over`; "" when there is none.
std::string input_inside(const fs::path& dir, const std::string& carried_over) {
  std::error_code ec;
  const std::string prefix = fs::canonical(dir, ec).string() + "/";
  const std::string kept = carried_over.empty() ? std::string() : fs::weakly_canonical(carried_over, ec).string();
  if (prefix == "/") return "";
  for (const std::string& input : input_files_read())
    if (input.compare(0, prefix.size(), prefix) == 0 && input != kept) return input;
  return "";
}

// The rules of an existing target directory t (docs/formats.md §0.1).
void check_existing_directory(const fs::path& t, const std::string& target, bool force, const std::string& option,
                              bool replaceable, const std::string& carried_over) {
  if (is_mount_point(t))
    throw InputError(option + ": " + target + " is a mount point: it cannot be replaced; give a directory inside it "
                     "(docs/formats.md §0.1)");
  std::error_code ec;
  const bool empty = fs::is_empty(t, ec);
  if (ec) throw InputError(option + ": " + target + ": cannot read the directory: " + ec.message());
  if (!empty && !force && !replaceable)
    throw InputError(option + ": " + target + " exists and is not empty: give --force to replace it (the whole "
                     "directory is replaced by the new run's; docs/formats.md §0.1)");
  if (const std::string input = input_inside(t, carried_over); !input.empty())
    throw InputError(option + ": " + target + " holds " + input + ", an input of this run, which replacing the "
                     "directory would delete: give another directory (docs/formats.md §0.1)");
}

// The directory the target resolves to (a symbolic link to a directory is followed), after the
// rules of docs/formats.md §0.1. Returns "" when it does not exist.
fs::path checked_target(const std::string& target, bool force, const std::string& option, bool replaceable,
                        const std::string& carried_over) {
  fs::path t = normalised_target(target, option);
  Kind k = kind_of(t.string(), false);
  if (k == Kind::symlink) {
    k = kind_of(t.string(), true);
    if (k == Kind::missing)
      throw InputError(option + ": " + target + " is a symbolic link to nothing: give a directory");
    if (k == Kind::directory) {
      std::error_code ec;
      t = fs::canonical(t, ec);
      if (ec) throw InputError(option + ": " + target + ": cannot resolve the symbolic link: " + ec.message());
    }
  }
  switch (k) {
    case Kind::missing:
      return {};
    case Kind::special:
      throw InputError(option + ": " + target + " is a special file (FIFO, device or socket) or a link to one: give a "
                       "directory (docs/formats.md §0.1)");
    case Kind::regular:
      throw InputError(option + ": " + target + " is a file (or a link to one), not a directory: give a directory "
                       "(docs/formats.md §0.1)");
    default:
      break;
  }
  check_existing_directory(t, target, force, option, replaceable, carried_over);
  return t;
}

// Removes every regular file under dir whose name ends in this process's ".tmp.<pid>".
void remove_own_temporaries(const fs::path& dir) {
  const std::string suffix = pid_suffix();
  std::error_code ec;
  std::vector<fs::path> stray;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      stray.push_back(it->path());
  }
  for (const fs::path& p : stray) fs::remove(p, ec);
}

}  // namespace

void write_file_atomically(const std::string& path, const std::string& content) {
  const std::string tmp = path + pid_suffix();
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp);
    out << content;
    out.flush();
    if (!out) {
      out.close();
      std::remove(tmp.c_str());
      throw std::runtime_error("cannot write " + tmp);
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + ec.message());
  }
}

void ensure_directory(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw std::runtime_error("cannot create directory " + path + ": " + ec.message());
}

void check_output_file(const std::string& path, bool force, const std::string& option) {
  if (path.empty()) throw InputError(option + ": an empty path: give the file to write");
  if (path.back() == '/') throw InputError(option + ": " + path + " names a directory: give a file's path");
  const Kind k = kind_of(path, true);
  if (k == Kind::missing && kind_of(path, false) == Kind::symlink)
    throw InputError(option + ": " + path + " is a symbolic link to nothing: remove it or give another path");
  if (k == Kind::special)
    throw InputError(option + ": " + path + " is a special file (FIFO, device or socket) or a link to one: give a "
                     "regular file's path (docs/formats.md §0.1)");
  if (k == Kind::directory) throw InputError(option + ": " + path + " is a directory, not a file");
  if (k == Kind::regular) {
    std::error_code ec;
    for (const std::string& input : input_files_read())
      if (fs::equivalent(path, input, ec))
        throw InputError(option + ": " + path + " is an input of this run (" + input + "): give another path");
    if (!force) throw InputError(option + ": " + path + " exists; give --force to overwrite it (docs/formats.md §0.1)");
  }
  check_writable_place(fs::path(path).parent_path(), path, option);
}

void write_output_file(const std::string& path, const std::string& content) {
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) ensure_directory(parent.string());
  write_file_atomically(path, content);
}

void check_output_place(const std::string& dir, const std::string& option) {
  if (dir.empty()) throw InputError(option + ": an empty path: give the output directory");
  const Kind k = kind_of(dir, true);
  if (k == Kind::missing && kind_of(dir, false) == Kind::symlink)
    throw InputError(option + ": " + dir + " is a symbolic link to nothing: give a directory");
  if (k == Kind::special)
    throw InputError(option + ": " + dir + " is a special file (FIFO, device or socket) or a link to one: give a "
                     "directory (docs/formats.md §0.1)");
  if (k == Kind::regular)
    throw InputError(option + ": " + dir + " is a file (or a link to one), not a directory: give a directory "
                     "(docs/formats.md §0.1)");
  check_writable_place(k == Kind::directory ? fs::path(dir) : fs::path(dir).parent_path(), dir, option);
}

void OutputDirectory::check(const std::string& target, bool force, const std::string& option, bool replaceable,
                            const std::string& carried_over) {
  checked_target(target, force, option, replaceable, carried_over);
}

OutputDirectory::OutputDirectory(const std::string& target, bool force, const std::string& option, bool replaceable,
                                 const std::string& carried_over)
    : target_(target), replace_(force || replaceable) {
  const fs::path real = checked_target(target, force, option, replaceable, carried_over);
  const fs::path t = real.empty() ? normalised_target(target, option) : real;
  real_target_ = t.string();
  fs::path parent = t.parent_path();
  if (parent.empty()) parent = ".";
  // The parents that do not exist yet are made (and removed again if the run writes nothing).
  std::vector<fs::path> missing;
  for (fs::path p = parent; !p.empty() && kind_of(p.string(), true) == Kind::missing; p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    if (::mkdir(it->c_str(), 0777) != 0 && errno != EEXIST)
      throw InputError(option + ": " + target + ": cannot create the directory " + it->string() + ": " +
                       std::strerror(errno) + " (the output directory's place must be writable)");
    created_parents_.push_back(it->string());
  }
  if (kind_of(parent.string(), true) != Kind::directory)
    throw InputError(option + ": " + target + ": " + parent.string() + " is not a directory");
  staging_ = hidden_sibling(parent / t.filename(), "");
  std::error_code ec;
  fs::remove_all(staging_, ec);  // a leftover of a killed process that had our pid
  if (::mkdir(staging_.c_str(), 0777) != 0) {
    const std::string why = std::strerror(errno);
    for (auto it = created_parents_.rbegin(); it != created_parents_.rend(); ++it) fs::remove(*it, ec);
    throw InputError(option + ": " + target + ": cannot write in " + parent.string() + ": " + why +
                     " (the output directory's place must be writable)");
  }
}

OutputDirectory::~OutputDirectory() { discard(); }

void OutputDirectory::discard() {
  if (settled_) return;
  settled_ = true;
  std::error_code ec;
  fs::remove_all(staging_, ec);
  for (auto it = created_parents_.rbegin(); it != created_parents_.rend(); ++it) fs::remove(*it, ec);  // if empty
}

void OutputDirectory::commit() {
  if (settled_) return;
  remove_own_temporaries(staging_);
  if (replace_ && kind_of(real_target_, false) == Kind::directory) {
    exchange_into_target();
    return;
  }
  // rename(2) replaces an empty directory only: a target another run filled while this one ran
  // (two runs on one new --out) stays as it is, and this run's results go beside it.
  if (::rename(staging_.c_str(), real_target_.c_str()) == 0) {
    settled_ = true;
    return;
  }
  const int error = errno;
  if (error != ENOTEMPTY && error != EEXIST && error != ENOTDIR)
    throw std::runtime_error("cannot rename " + staging_ + " to " + target_ + ": " + std::strerror(error));
  keep_beside_target();
}

void OutputDirectory::exchange_into_target() {
  // An atomic exchange where the file system offers it (Linux renameat2), else two renames.
  std::error_code ec;
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, real_target_.c_str(), RENAME_EXCHANGE) == 0) {
    settled_ = true;
    fs::remove_all(staging_, ec);  // now the old run's directory
    return;
  }
  const std::string old = hidden_sibling(real_target_, ".old");
  if (::rename(real_target_.c_str(), old.c_str()) != 0)
    throw std::runtime_error("cannot move " + target_ + " aside to " + old + ": " + std::strerror(errno));
  if (::rename(staging_.c_str(), real_target_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::rename(old.c_str(), real_target_.c_str());
    throw std::runtime_error("cannot rename " + staging_ + " to " + target_ + ": " + why);
  }
  settled_ = true;
  fs::remove_all(old, ec);
}

void OutputDirectory::keep_beside_target() {
  const std::string kept = real_target_ + "." + std::to_string(::getpid());
  const bool moved = ::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, kept.c_str(), RENAME_NOREPLACE) == 0;
  settled_ = true;  // the results stay, wherever they are
  throw std::runtime_error(target_ + " was filled by another run while this one ran; it is left as it is and this "
                           "run's results are in " + (moved ? kept : staging_) + " (docs/formats.md §0.1)");
}

}  // namespace quadtune
