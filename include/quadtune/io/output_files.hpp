#pragma once
// Result files appear whole or not at all: each is written to a temporary beside its target and
// renamed into place, so an interrupted or failed run never leaves a half-written file.
//
// A command's output directory (--out of tune, validate, merge and compare) follows the rules of
// docs/formats.md §0.1, checked before any work is done: it must name a directory, not ".", ".."
// or "/"; an existing one that is not empty is replaced only with --force; a special file (FIFO,
// device, socket), a regular file or a symbolic link to one of them is refused, and so are a mount
// point and a directory that holds an input of the run, even with --force. The run writes
// into a staging directory beside the target (".<name>.tmp.<pid>") and commit() swaps it in whole,
// so nothing of an older run survives beside the new files and an interrupted run leaves the old
// directory as it was.
#include <string>
#include <vector>

namespace quadtune {

void write_file_atomically(const std::string& path, const std::string& content);
// Creates the directory (and parents) if needed; an error names it.
void ensure_directory(const std::string& path);

// The target of an output file (init-gains, schema, export, a shard), checked before the work
// (docs/formats.md §0.1): refused (InputError, naming `option` and the path) when it is empty,
// ends in '/', is a directory, a special file or a dangling link, is an input of this run
// (core/strict_json.hpp input_files_read, even with force), exists and force is false, or when
// its place (the nearest existing parent) is not a directory this process may write in.
void check_output_file(const std::string& path, bool force, const std::string& option);
// Writes a file checked by check_output_file: its missing parents are made, then it is written
// by temporary and rename.
void write_output_file(const std::string& path, const std::string& content);
// A directory a command writes its files into in place (simulate): refused when it is empty, a
// file, a special file or a dangling link, or when it (or the nearest existing parent) is not a
// directory this process may write in.
void check_output_place(const std::string& dir, const std::string& option);

class OutputDirectory {
 public:
  // Checks `target` (the rules above; InputError naming `option`, the path and the rule) and
  // creates the staging directory beside it, which also proves the place writable. replaceable:
  // the target may be replaced without --force (tune --resume DIR continues the run in DIR).
  // A target that holds an input of this run (core/strict_json.hpp input_files_read) is refused,
  // even with --force, but for `carried_over`, the input the run has read whole and writes anew
  // (DIR/tuning_journal.bin of tune --resume DIR); so is a mount point (rename cannot replace it).
  OutputDirectory(const std::string& target, bool force, const std::string& option, bool replaceable = false,
                  const std::string& carried_over = "");
  // Checks only, creating nothing: every process of an MPI job agrees before rank 0 creates.
  static void check(const std::string& target, bool force, const std::string& option, bool replaceable = false,
                    const std::string& carried_over = "");
  ~OutputDirectory();  // discard()
  // Removes an uncommitted staging directory with everything in it (and the parents made for it).
  void discard();
  OutputDirectory(const OutputDirectory&) = delete;
  OutputDirectory& operator=(const OutputDirectory&) = delete;

  // Where the run writes its files now (the staging directory).
  const std::string& path() const { return staging_; }
  // Where they will be: the target as given, for messages.
  const std::string& target() const { return target_; }
  // Removes stray temporaries of this process (*.tmp.<pid>), then puts the staging directory in
  // the target's place. With force or replaceable an existing target is exchanged atomically and
  // then removed; else only a missing or empty target is replaced: one that another run filled
  // meanwhile stays, this run's directory is renamed to "<target>.<pid>" beside it and
  // std::runtime_error says so.
  void commit();

 private:
  void exchange_into_target();
  [[noreturn]] void keep_beside_target();

  std::string target_, real_target_, staging_;
  std::vector<std::string> created_parents_;
  bool replace_ = false;
  bool settled_ = false;
};

}  // namespace quadtune
