#pragma once
// The processes one tuning job is spread over (`mpirun -n K quadtune tune`, docs/commands.md §5).
// Every process runs the same optimizer pipeline in lockstep; an evaluation flies only
// this process's share of the training scenarios (scenario s on process s mod K), and all_gather
// hands every process every share, bit for bit. Every process then sums the same numbers in the same
// order and takes the same next step, so the tuned gains are those of one process on any K.
// Decisions that depend on a clock (a stage's time budget) are agreed the same way: process 0's.
#include <string>
#include <vector>

namespace quadtune {

class ProcessGroup {
 public:
  virtual ~ProcessGroup() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Every process's bytes, in rank order, on every process (a collective: all must call it).
  virtual std::vector<std::string> all_gather(const std::string& mine) const = 0;
};

// One process: all_gather returns {mine}.
class SingleProcess final : public ProcessGroup {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  std::vector<std::string> all_gather(const std::string& mine) const override { return {mine}; }
};

// Process 0's value of a flag, on every process.
inline bool agreed_by_rank_zero(const ProcessGroup& group, bool mine) {
  if (group.size() == 1) return mine;
  return group.all_gather(std::string(1, mine ? '1' : '0')).front() == "1";
}

}  // namespace quadtune
