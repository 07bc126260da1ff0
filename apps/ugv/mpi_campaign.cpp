#include "mpi_campaign.h"

#include <mpi.h>

#include <cstdlib>
#include <string>
#include <thread>
#include <type_traits>

#include "ugv/core/error.h"

namespace ugv::cli {
namespace {

// Launchers set these in each process they start (OpenMPI, PMIx, MPICH/Hydra).
bool StartedByMpiLauncher() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

int LocalSize() {
  for (const char* v : {"OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS"})
    if (const char* s = std::getenv(v)) return std::max(1, std::atoi(s));
  return 1;
}

}  // namespace

MpiCampaign::MpiCampaign() {
  if (!StartedByMpiLauncher()) return;
  int provided = 0;
  // Only the main thread calls MPI; the worker threads compute.
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  initialised_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  local_size_ = LocalSize();
}

MpiCampaign::~MpiCampaign() {
  if (initialised_) MPI_Finalize();
}

const MpiCampaign& MpiCampaign::Get() {
  static const MpiCampaign campaign;
  return campaign;
}

int MpiCampaign::DefaultThreads() const {
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  return std::max(1, cores / local_size_);
}

void MpiCampaign::SumAll(std::vector<double>& values) const {
  if (size_ == 1) return;
  MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_SUM,
                MPI_COMM_WORLD);
}

void MpiCampaign::GatherRuns(std::vector<SimMetrics>& per_run) const {
  static_assert(std::is_trivially_copyable_v<SimMetrics>, "sent as bytes");
  if (size_ == 1) return;
  const int n = static_cast<int>(per_run.size());
  constexpr long long kBytes = sizeof(SimMetrics);
  if (static_cast<long long>(n) * kBytes > 0x7fffffffLL)
    throw InputError("too many runs to gather over MPI in one message (at most 2 GiB)");
  std::vector<int> counts(static_cast<std::size_t>(size_)),
      offsets(static_cast<std::size_t>(size_));
  for (int r = 0; r < size_; ++r) {
    const WorkShare s{r, size_};
    counts[static_cast<std::size_t>(r)] = static_cast<int>((s.End(n) - s.Begin(n)) * kBytes);
    offsets[static_cast<std::size_t>(r)] = static_cast<int>(s.Begin(n) * kBytes);
  }
  auto* bytes = reinterpret_cast<char*>(per_run.data());
  const WorkShare mine = share();
  if (root())
    MPI_Gatherv(MPI_IN_PLACE, 0, MPI_BYTE, bytes, counts.data(), offsets.data(), MPI_BYTE, 0,
                MPI_COMM_WORLD);
  else
    MPI_Gatherv(bytes + mine.Begin(n) * kBytes, counts[static_cast<std::size_t>(rank_)], MPI_BYTE,
                nullptr, nullptr, nullptr, MPI_BYTE, 0, MPI_COMM_WORLD);
}

}  // namespace ugv::cli
