# ftstune::exec: the ordered executors that campaigns, falsify, tolerance and certify share:
# evaluate f(i) over a work list on threads (ThreadExecutor, a local pool) or MPI ranks
# (MpiExecutor, in ftstune::exec_mpi) and deliver the records in index order, the same bytes
# whatever the backend. Builds on the core only (interrupts).
add_library(ftstune_exec STATIC record.cpp local_pool.cpp executor.cpp)
add_library(ftstune::exec ALIAS ftstune_exec)
target_link_libraries(ftstune_exec PUBLIC ftstune::core Threads::Threads)

if(FTSTUNE_WITH_MPI)
  add_library(ftstune_exec_mpi STATIC mpi_executor.cpp)
  add_library(ftstune::exec_mpi ALIAS ftstune_exec_mpi)
  target_link_libraries(ftstune_exec_mpi PUBLIC ftstune::exec MPI::MPI_CXX)
  target_compile_definitions(ftstune_exec_mpi PUBLIC FTSTUNE_HAVE_MPI=1)
endif()
