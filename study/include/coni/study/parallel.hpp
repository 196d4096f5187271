#pragma once
// The study's one way of running independent flights in parallel, in-process: task(i) for
// every i in [0, count) on `jobs` threads, taking the next index as each finishes. Each task
// must build everything it mutates itself (its simulator, controller, window), so that a
// result depends only on its inputs, never on the jobs or the order.
#include <cstddef>
#include <functional>

namespace coni::study {

int availableCpus();  // the CPUs this process may use (its affinity mask)

// jobs <= 0: availableCpus(); never more threads than tasks. The first exception a task
// throws stops the others from starting new tasks and is rethrown here after they finish.
// Returns the number of threads used.
int runInParallel(std::size_t count, int jobs, const std::function<void(std::size_t)>& task);

}  // namespace coni::study
