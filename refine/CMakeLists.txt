find_package(PCL REQUIRED COMPONENTS common io features kdtree search sample_consensus segmentation)

set(GF_REFINE_PRIVATE_LINK CGAL::CGAL spdlog::spdlog nlohmann_json::nlohmann_json ${PCL_LIBRARIES})
gf_add_library(
  NAME gf_refine
  SRCS
    classifier.cc
    closing_contact.cc
    cloud_input.cc
    execution_classifier.cc
    flow.cc
    handover_classifier.cc
    panda_arm.cc
    part_segmentation.cc
    refine.cc
    refine_output.cc
    hand_boxes.cc
    sampler_scene.cc
    samplers.cc
    scan_input.cc
    scene.cc
    scene_export.cc
    stability_classifier.cc
    table_classifier.cc
  PUBLIC_LINK gf_core
  PRIVATE_LINK ${GF_REFINE_PRIVATE_LINK})
target_include_directories(gf_refine SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(gf_refine PRIVATE ${PCL_DEFINITIONS})
# The S classifier wraps the train stage's evaluator when that stage is part of the build; no refine
# header includes train, so the link is private.
if(TARGET gf_train)
  target_link_libraries(gf_refine PRIVATE gf_train)
  target_compile_definitions(gf_refine PRIVATE GF_HAVE_TRAIN=1)
endif()

gf_add_executable(NAME gf-refine SRCS main.cc LINK gf_refine)
