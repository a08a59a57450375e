#include "cli/mpi_world.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

namespace quadtune::cli {

namespace {

const MpiWorld* g_world = nullptr;

// The size of the job mpirun started this process in (Open MPI, or a PMI launcher), or 1.
int launched_size() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"})
    if (const char* v = std::getenv(var)) return std::max(1, std::atoi(v));
  return 1;
}

// quadtune_mpi.so's entry point. The module stays loaded to the end of the process (Open MPI
// must not be unmapped), and globally: Open MPI's own plugins look up libmpi's symbols.
StartMpiJob load_mpi_module() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("MPI: cannot find the quadtune executable's folder: " + ec.message());
  const std::string module = (exe.parent_path() / kMpiModuleFile).string();
  void* handle = dlopen(module.c_str(), RTLD_NOW | RTLD_GLOBAL);
  if (!handle)
    throw std::runtime_error("MPI: started by mpirun, but cannot load " + module + " (built beside quadtune): " +
                             dlerror());
  auto* start = reinterpret_cast<StartMpiJob>(dlsym(handle, kStartMpiJobSymbol));
  if (!start) throw std::runtime_error("MPI: " + module + " has no " + kStartMpiJobSymbol);
  return start;
}

}  // namespace

MpiWorld::MpiWorld(int& argc, char**& argv) {
  if (launched_size() <= 1) return;
  job_.reset(load_mpi_module()(&argc, &argv));
  rank_ = job_->rank();
  size_ = job_->size();
}

MpiWorld::~MpiWorld() = default;

std::vector<std::string> MpiWorld::gather_to_root(const std::string& mine) const {
  return job_ ? job_->gather_to_root(mine) : std::vector<std::string>{mine};
}

std::vector<std::string> MpiWorld::all_gather(const std::string& mine) const {
  return job_ ? job_->all_gather(mine) : std::vector<std::string>{mine};
}

int MpiWorld::broadcast_from_root(int value) const { return job_ ? job_->broadcast_from_root(value) : value; }

void MpiWorld::abort(int code) const {
  if (job_) job_->abort(code);
  std::exit(code);
}

const MpiWorld& mpi_world() {
  if (!g_world) throw std::logic_error("mpi_world: not set");
  return *g_world;
}

void set_mpi_world(const MpiWorld* world) { g_world = world; }

}  // namespace quadtune::cli
