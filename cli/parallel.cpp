#include "cli/parallel.hpp"

#include <cstdlib>

#include "cli/command.hpp"
#include "src/thread_pool.hpp"
#ifdef FTSTUNE_HAVE_MPI
#include <mpi.h>

#include "exec/mpi_executor.hpp"
#endif

namespace ftstune {
namespace {
bool g_mpi_started = false;
}  // namespace

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK", "MPI_LOCALNRANKS"})
    if (std::getenv(v)) return true;
  return false;
}

bool have_mpi() {
#ifdef FTSTUNE_HAVE_MPI
  return true;
#else
  return false;
#endif
}

bool mpi_active() { return g_mpi_started; }

void add_parallel_options(CLI::App* cmd, ParallelOptions& o, int* threads) {
  cmd->add_option("--threads", threads ? *threads : o.threads,
                  "compute threads (0: all cores; at most 4 x the cores; under MPI: per rank, default 1)")
      ->check(thread_range());
  cmd->add_flag("--mpi", o.mpi, "run as an MPI job even without a launcher's environment (mpirun -np P ftstune ...)");
  cmd->add_option("--rank-timeout", o.rank_timeout_s, "MPI: a rank silent this long (s) is lost")->check(finite_above(0));
}

std::unique_ptr<exec::Executor> make_executor(const ParallelOptions& o) {
  const bool mpi = o.mpi || launched_by_mpi();
  if (!mpi) return std::make_unique<exec::ThreadExecutor>(thread_count(o.threads));
#ifdef FTSTUNE_HAVE_MPI
  if (!(o.rank_timeout_s > 0)) throw UsageError("--rank-timeout must be > 0");
  if (!g_mpi_started) {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    g_mpi_started = true;
  }
  exec::MpiExecutor::Options mo;
  mo.threads_per_rank = o.threads == 0 ? 1 : thread_count(o.threads);
  mo.rank_timeout_s = o.rank_timeout_s;
  return std::make_unique<exec::MpiExecutor>(MPI_COMM_WORLD, mo);
#else
  throw UsageError(o.mpi ? "--mpi: this ftstune was built without MPI (install libopenmpi-dev and rebuild)"
                         : "started by an MPI launcher, but this ftstune was built without MPI (install "
                           "libopenmpi-dev and rebuild, or run it without mpirun)");
#endif
}

int mpi_rank() {
#ifdef FTSTUNE_HAVE_MPI
  if (g_mpi_started) {
    int r = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &r);
    return r;
  }
#endif
  return 0;
}

void finish_mpi() {
#ifdef FTSTUNE_HAVE_MPI
  if (g_mpi_started) {
    g_mpi_started = false;
    MPI_Finalize();
  }
#endif
}

void abort_mpi(int code) {
#ifdef FTSTUNE_HAVE_MPI
  if (g_mpi_started) MPI_Abort(MPI_COMM_WORLD, code);
#else
  (void)code;
#endif
}

void collective_check(exec::Executor& executor, const std::function<void()>& check) {
  // the error's kind (U: UsageError, P: ProblemError, F: FileError, E: anything else) then its text
  std::string error;
  if (executor.is_writer()) try {
      check();
    } catch (const UsageError& e) {
      error = std::string("U") + e.what();
    } catch (const ProblemError& e) {
      error = std::string("P") + e.what();
    } catch (const FileError& e) {
      error = std::string("F") + e.what();
    } catch (const std::exception& e) {  // e.g. filesystem_error: the other ranks must not wait forever
      error = std::string("E") + e.what();
    }
  executor.broadcast(error);
  if (error.empty()) return;
  const std::string what = error.substr(1);
  switch (error[0]) {
    case 'U': throw UsageError(what);
    case 'P': throw ProblemError(what);
    case 'F': throw FileError(what);
    default: throw std::runtime_error(what);
  }
}

}  // namespace ftstune
