#pragma once
// Where a command's independent rollouts run (campaign, falsify, tolerance): on this
// machine's threads, or across the ranks of an MPI job. MPI is initialised only on that
// path: when the process was started by mpirun/mpiexec/srun (their environment says so) or
// `--mpi` asks for it; a plain run never touches MPI and never needs mpirun. main() ends MPI
// (finish_mpi) after the command returns.

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>

#include "exec/executor.hpp"

namespace ftstune {

/// True when a launcher started this process as a rank of an MPI job (Open MPI's
/// OMPI_COMM_WORLD_SIZE, PMIx, MPICH/Hydra or Slurm's PMI variables).
bool launched_by_mpi();
/// True when this build has the MPI backend (FTSTUNE_WITH_MPI).
bool have_mpi();

struct ParallelOptions {
  int threads = 0;              // 0: every core (without MPI), 1 per rank (under MPI)
  bool mpi = false;             // --mpi: use MPI even when no launcher variable is set
  double rank_timeout_s = 30;   // a rank silent this long is lost (MPI)
};

/// --threads, --mpi and --rank-timeout on `cmd` (falsify, tolerance); `threads` (default:
/// options.threads) receives --threads.
void add_parallel_options(CLI::App* cmd, ParallelOptions& options, int* threads = nullptr);

/// The executor the options ask for: MPI ranks (MPI initialised here, once, with
/// MPI_THREAD_FUNNELED) or threads. Throws UsageError when MPI is asked for and the build has
/// none, or when threads are out of range.
std::unique_ptr<exec::Executor> make_executor(const ParallelOptions& options);

/// This process's rank in the MPI job (0 without MPI).
int mpi_rank();
/// Ends MPI if it was initialised (MPI_Finalize); a no-op otherwise.
void finish_mpi();
/// Ends the whole MPI job with this exit code (MPI_Abort) if MPI was initialised: after a lost
/// rank, MPI_Finalize would wait for it forever. Returns only without MPI.
void abort_mpi(int code);
/// True when MPI was initialised by this process.
bool mpi_active();

/// Runs `check` on the writer only and raises what it threw (the same kind: UsageError,
/// ProblemError, FileError, else std::runtime_error, with its message) on every process: checks
/// that only the writer can make (an output path) stay collective, so no rank waits for one
/// that gave up.
void collective_check(exec::Executor& executor, const std::function<void()>& check);

}  // namespace ftstune
