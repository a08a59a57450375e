#pragma once
// Independent pieces of work, numbered 0 .. count - 1, spread over threads: validate's scenarios
// (sim/monte_carlo.hpp), a tuning cost's training scenarios (tune/tuning_cost.hpp), compare's
// re-flights.
#include <functional>

namespace quadtune {

// Runs body(i) for every i in [0, count) on min(threads, count) threads, the calling thread one of
// them. Each worker takes the next index nobody has taken yet (flights differ in length: a crash
// ends one early), so a body must write only what belongs to its own index. Once a body throws, the
// workers take no further index; when all are done, the error of the lowest index that threw is
// rethrown. Every index below a failing one was taken before it and runs to its end, so which
// error that is does not depend on the timing.
void parallel_for(int count, int threads, const std::function<void(int)>& body);

}  // namespace quadtune
