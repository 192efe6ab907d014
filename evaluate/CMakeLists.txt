# The execution judge's robot libraries (Debian: liborocos-kdl-dev, libfcl-dev, liburdfdom-dev).
find_package(orocos_kdl REQUIRED)
find_package(fcl REQUIRED)
find_package(urdfdom REQUIRED)

gf_add_library(
  NAME gf_evaluate
  SRCS
    evaluate.cc
    onpolicy_grasps.cc
    execution_judge.cc
    flow_trace.cc
    grasp_judge.cc
    grasp_render.cc
    placements.cc
    report.cc
    report_stats.cc
    resting_poses.cc
    urdf_arm.cc
  PUBLIC_LINK gf_core gf_datagen gf_datasets gf_refine
  PRIVATE_LINK spdlog::spdlog nlohmann_json::nlohmann_json PkgConfig::GF_BULLET fcl
               ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES})
target_include_directories(gf_evaluate SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS}
                                                      ${urdfdom_INCLUDE_DIRS})

gf_add_executable(NAME gf-evaluate SRCS main.cc LINK gf_evaluate)
