# The distributed runtime's logic (sim worker, learner service), written
# against the bus::Transport seam so it runs over DDS or in one process.
# gamatr_runtime_sim is the sim's side and links no LibTorch (acting is
# rl::PolicyNet); gamatr_runtime adds the learner service.
add_library(gamatr_runtime_sim weights.cc run_config.cc trajectory.cc inbox.cc
            sim_worker.cc)
target_link_libraries(gamatr_runtime_sim PUBLIC gamatr_policy gamatr_bus)
add_library(gamatr_runtime assembly.cc learner_service.cc progress.cc epoch_file.cc
            metric_journal.cc replay.cc)
target_link_libraries(gamatr_runtime PUBLIC gamatr_runtime_sim gamatr_rl
                      gamatr_bus PRIVATE gamatr_bag)
target_precompile_headers(gamatr_runtime REUSE_FROM gamatr_rl)

gamatr_test(runtime_test SOURCES trajectory_test.cc inbox_test.cc progress_test.cc
            metric_journal_test.cc epoch_file_test.cc
            runtime_test.cc run_config_test.cc
            LIBS gamatr_runtime
            LABELS "runtime" PCH_FROM gamatr_rl)
gamatr_fuzz(trajectory_fuzz SOURCES trajectory_fuzz.cc LIBS gamatr_runtime_sim)
gamatr_fuzz(weights_fuzz SOURCES weights_fuzz.cc LIBS gamatr_runtime_sim)
