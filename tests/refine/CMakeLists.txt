set(GF_REFINE_TEST_SRCS
    classifier_test.cc
    closing_contact_test.cc
    cloud_input_test.cc
    execution_classifier_test.cc
    flow_test.cc
    hand_boxes_test.cc
    panda_arm_test.cc
    part_segmentation_test.cc
    refine_test.cc
    sampler_scene_test.cc
    scene_test.cc
    scan_input_test.cc
    samplers_test.cc
    table_classifier_test.cc)
# The S adapter is tested only when the train stage is built (it needs libtorch to write a model).
if(TARGET gf_train)
  list(APPEND GF_REFINE_TEST_SRCS stability_classifier_test.cc vae_sampler_test.cc)
endif()
gf_add_test(NAME gf_refine_tests SRCS ${GF_REFINE_TEST_SRCS} LINK gf_refine gf_datasets assimp::assimp)
if(TARGET gf_train)
  find_package(Torch REQUIRED)
  target_link_libraries(gf_refine_tests PRIVATE gf_train ${TORCH_LIBRARIES})
  target_include_directories(gf_refine_tests SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
endif()
