# Acting without LibTorch: the actor's forward pass in Eigen, the action
# sampler and log-probability, the rollout batch. A sim links only this.
add_library(gamatr_policy policy_net.cc actor_shape.cc policy.cc batch.cc
            net_rollout.cc policy_weights.cc)
target_link_libraries(gamatr_policy PUBLIC gamatr_env gamatr_common
                      gamatr_proto Eigen3::Eigen)
# Position-independent: the Python extension (python/) links it, for
# trained policies (gamatr.load_policy).
set_target_properties(gamatr_policy PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(gamatr_policy PRIVATE -fno-semantic-interposition)

# The learner core: LibTorch actor and critics, trust-region updates, all six
# algorithms, checkpoints, rollout sources. torch/torch.h is precompiled once
# for this library and reused by everything that links it.
add_library(gamatr_rl heads.cc actor.cc actor_jacobian.cc gat_attention.cc critic.cc trust_region.cc gae.cc
            options.cc learner.cc source.cc imitation.cc)
target_link_libraries(gamatr_rl PUBLIC gamatr_policy gamatr_env gamatr_common
                      ${TORCH_LIBRARIES})
target_compile_options(gamatr_rl PUBLIC ${TORCH_CXX_FLAGS})
target_precompile_headers(gamatr_rl PUBLIC <torch/torch.h>)

gamatr_test(rl_test
  SOURCES heads_test.cc trust_region_test.cc gae_test.cc critic_test.cc
          gat_attention_test.cc actor_jacobian_test.cc
          learner_test.cc batch_test.cc source_test.cc policy_net_test.cc
          policy_test.cc
  LIBS gamatr_rl
  PCH_FROM gamatr_rl)
