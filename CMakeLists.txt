cmake_minimum_required(VERSION 3.18)
# C is declared on purpose: Debian's PCL/VTK config needs MPI::MPI_C when later stages pull them in.
project(graspflow VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GF_WERROR "Treat warnings in project code as errors" OFF)
# make fuzz: only gf_core, gf_train and the libFuzzer targets (tests/fuzz), built by clang.
option(GF_FUZZ "Build the libFuzzer targets of the file readers instead of the toolchain" OFF)
# Stages left out of the build, e.g. -DGF_SKIP_STAGES="train;refine" on a machine without libtorch.
set(GF_SKIP_STAGES "" CACHE STRING "Stages (augment, train, refine, evaluate) not to build")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GraspflowHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.2 REQUIRED)
find_package(spdlog REQUIRED)
find_package(assimp REQUIRED)
find_package(CGAL REQUIRED)
find_package(Threads REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
# FindHDF5 defines hdf5::hdf5 from CMake 3.19 on; older CMake gets the same target from its variables.
if(NOT TARGET hdf5::hdf5)
  add_library(hdf5::hdf5 INTERFACE IMPORTED)
  target_include_directories(hdf5::hdf5 INTERFACE ${HDF5_C_INCLUDE_DIRS})
  target_compile_definitions(hdf5::hdf5 INTERFACE ${HDF5_C_DEFINITIONS})
  target_link_libraries(hdf5::hdf5 INTERFACE ${HDF5_C_LIBRARIES})
endif()

# CGAL's headers warn about things in their own code; mark them as system headers.
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)

add_subdirectory(core)
if(GF_FUZZ)
  add_subdirectory(train)  # the model files' target needs gf_train; gf-train itself is not built
  set_target_properties(gf-train PROPERTIES EXCLUDE_FROM_ALL TRUE)
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(datasets)
add_subdirectory(datagen)
# Later stages, added as they land.
foreach(stage augment train refine evaluate)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt AND NOT stage IN_LIST GF_SKIP_STAGES)
    add_subdirectory(${stage})
  endif()
endforeach()
add_subdirectory(bench)

if(GF_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
