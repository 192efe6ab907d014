find_package(Torch REQUIRED)
gf_add_test(
  NAME gf_train_tests
  SRCS
    grasp_vae_test.cc
    grouped_mlp_test.cc
    metrics_test.cc
    model_file_test.cc
    network_test.cc
    point_sampling_test.cc
    rigid_augmentation_test.cc
    trainer_test.cc
    training_data_test.cc
  LINK gf_train ${TORCH_LIBRARIES})
target_include_directories(gf_train_tests SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
