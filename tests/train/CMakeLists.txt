find_package(Torch REQUIRED)
gf_add_test(
  NAME gf_train_tests
  SRCS
    distributed_test.cc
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
# Inputs the fuzzer found (tests/train/data/README.md).
target_compile_definitions(gf_train_tests PRIVATE GF_TRAIN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
