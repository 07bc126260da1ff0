#pragma once
// The MPI layer of `ugv montecarlo` and `ugv tune` (docs/tuning.md, "Campaigns on a
// cluster"). Started by `mpirun -np N`, each process runs one block of the runs
// (WorkShare) and the blocks are merged, so the result is the one of a single
// process for the same seed. Started without mpirun, MPI is not initialised at all
// and the command runs as one process on every core.

#include <cstdint>
#include <vector>

#include "ugv/sim/montecarlo.h"
#include "ugv/sim/sim_types.h"

namespace ugv::cli {

class MpiCampaign {
 public:
  /// Initialises MPI on the first call when the process was started by an MPI launcher.
  static const MpiCampaign& Get();
  MpiCampaign(const MpiCampaign&) = delete;
  MpiCampaign& operator=(const MpiCampaign&) = delete;
  ~MpiCampaign();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }  ///< prints and writes files
  WorkShare share() const { return {rank_, size_}; }
  /// Threads per process by default: the cores shared by the processes on this host.
  int DefaultThreads() const;
  /// Element-wise sum over all processes, result on every process (identity for one process).
  void SumAll(std::vector<double>& values) const;
  /// Gathers every process's block of `per_run` (its share() of the indices) on the root.
  void GatherRuns(std::vector<SimMetrics>& per_run) const;

 private:
  MpiCampaign();
  bool initialised_ = false;
  int rank_ = 0;
  int size_ = 1;
  int local_size_ = 1;
};

}  // namespace ugv::cli
