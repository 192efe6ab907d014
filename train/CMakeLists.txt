# libtorch stays private: stages that use the evaluator include train/stability_evaluator.h only.
find_package(Torch REQUIRED)

gf_add_library(
  NAME gf_train
  SRCS
    compute_threads.cc
    distributed.cc
    fused_ops.cc
    grasp_vae.cc
    grasp_vae_sampler.cc
    grouped_mlp_folded.cc
    grouped_mlp_level.cc
    grouped_mlp_training.cc
    metrics.cc
    model_file.cc
    network_options.cc
    point_sampling.cc
    pointnet2.cc
    rigid_augmentation.cc
    stability_evaluator.cc
    tile_kernels.cc
    train_report.cc
    trainer.cc
    training_data.cc
    vae_report.cc
    vae_trainer.cc
  PUBLIC_LINK gf_core
  PRIVATE_LINK ${TORCH_LIBRARIES} gloo nlohmann_json::nlohmann_json spdlog::spdlog)
# Torch's headers warn about their own code; include them as system headers.
target_include_directories(gf_train SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})

gf_add_executable(NAME gf-train SRCS main.cc LINK gf_train)
