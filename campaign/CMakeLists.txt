# ftstune::campaign: Monte Carlo campaigns on the core. The engine (an ordered executor with
# a thread backend, durable blocks with a manifest, resume, shards and merge, Clopper–Pearson
# bounds and quantiles, deterministic samplers, a progress bar) and the campaign's sample
# function ([campaign], the sampled problem, its rollout and pass criteria, the worst cases
# and figure data; its LGVI samples fly in SIMD lanes through batch/). Builds on the core and batch/; verify uses its executor for falsify and
# tolerance, certify for its branch and bound. ftstune::campaign_mpi adds the MPI backend (rank 0 schedules and writes).
add_library(ftstune_campaign STATIC
  record.cpp local_pool.cpp executor.cpp store.cpp stats.cpp samplers.cpp progress.cpp
  campaign_schema.cpp model.cpp report.cpp)
add_library(ftstune::campaign ALIAS ftstune_campaign)
target_link_libraries(ftstune_campaign
  PUBLIC ftstune::core Threads::Threads
  PRIVATE ftstune::batch Boost::headers nlohmann_json::nlohmann_json)

if(FTSTUNE_WITH_MPI)
  add_library(ftstune_campaign_mpi STATIC mpi_executor.cpp)
  add_library(ftstune::campaign_mpi ALIAS ftstune_campaign_mpi)
  target_link_libraries(ftstune_campaign_mpi PUBLIC ftstune::campaign MPI::MPI_CXX)
  target_compile_definitions(ftstune_campaign_mpi PUBLIC FTSTUNE_HAVE_MPI=1)
endif()
