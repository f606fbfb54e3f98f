# ftstune::campaign: Monte Carlo campaigns on the core: durable blocks with a manifest, resume,
# shards and merge, Clopper–Pearson bounds and quantiles, deterministic samplers, a progress
# bar, and the campaign's sample function ([campaign], the sampled problem, its rollout and pass
# criteria, the worst cases and figure data; its LGVI samples fly through the rollout engine,
# batch/engine.hpp). Runs on the executors of exec/ (threads or MPI ranks).
add_library(ftstune_campaign STATIC
  spec.cpp manifest.cpp blocks.cpp summary.cpp dir_lock.cpp store.cpp stats.cpp samplers.cpp progress.cpp
  campaign_schema.cpp model.cpp report.cpp)
add_library(ftstune::campaign ALIAS ftstune_campaign)
target_link_libraries(ftstune_campaign
  PUBLIC ftstune::exec ftstune::core Threads::Threads
  PRIVATE ftstune::batch Boost::headers nlohmann_json::nlohmann_json)
