# Build helpers: one library per stage folder, executables and tests with the project's warning flags.
include(CMakeParseArguments)

function(gf_set_warnings target)
  # -ffp-contract=off: outputs must be bit-identical on every machine for a seed, and GCC otherwise
  # fuses multiply-adds wherever the target has FMA (aarch64, -march=native), changing the last bits.
  target_compile_options(${target} PRIVATE -Wall -Wextra -ffp-contract=off)
  if(GF_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# gf_add_library(NAME SRCS a.cc b.cc PUBLIC_LINK x PRIVATE_LINK y)
function(gf_add_library)
  cmake_parse_arguments(GF "" "NAME" "SRCS;PUBLIC_LINK;PRIVATE_LINK" ${ARGN})
  add_library(${GF_NAME} STATIC ${GF_SRCS})
  target_include_directories(${GF_NAME} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${GF_NAME} PUBLIC ${GF_PUBLIC_LINK} PRIVATE ${GF_PRIVATE_LINK})
  gf_set_warnings(${GF_NAME})
endfunction()

# gf_add_executable(NAME SRCS main.cc LINK lib)
function(gf_add_executable)
  cmake_parse_arguments(GF "" "NAME" "SRCS;LINK" ${ARGN})
  add_executable(${GF_NAME} ${GF_SRCS})
  target_link_libraries(${GF_NAME} PRIVATE ${GF_LINK})
  # Every stage binary in one place: build/bin/gf-<stage>.
  set_target_properties(${GF_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  gf_set_warnings(${GF_NAME})
endfunction()

# gf_add_test(NAME SRCS a_test.cc LINK lib): one GoogleTest binary per source folder, cases found by ctest.
function(gf_add_test)
  cmake_parse_arguments(GF "" "NAME" "SRCS;LINK" ${ARGN})
  add_executable(${GF_NAME} ${GF_SRCS})
  target_link_libraries(${GF_NAME} PRIVATE ${GF_LINK} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${GF_NAME} PRIVATE GF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Shared test helpers: #include "common/test_meshes.h".
  target_include_directories(${GF_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  gf_set_warnings(${GF_NAME})
  include(GoogleTest)
  gtest_discover_tests(${GF_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()
