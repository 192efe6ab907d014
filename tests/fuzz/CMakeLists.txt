# make fuzz (docs/reliability.md): one libFuzzer binary per reader of outside data, all from
# readers_fuzz.cc with GF_FUZZ_READER naming the reader. Configured only with -DGF_FUZZ=ON by clang,
# the libraries compiled with -fsanitize=fuzzer-no-link,address,undefined (the Makefile sets them).
set(GF_FUZZ_READERS
    grasp_file observation_file manifest gripper scene options object_ply grasp_list mesh cloud
    depth_png camera_json)

find_package(PCL REQUIRED COMPONENTS common io)
# gf-refine's two readers of outside data, without the rest of gf_refine (libtorch, Bullet).
add_library(gf_fuzz_refine_readers STATIC
            ${PROJECT_SOURCE_DIR}/refine/cloud_input.cc ${PROJECT_SOURCE_DIR}/refine/scene.cc)
target_link_libraries(gf_fuzz_refine_readers PUBLIC gf_core PRIVATE nlohmann_json::nlohmann_json
                      ${PCL_LIBRARIES})
target_include_directories(gf_fuzz_refine_readers SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(gf_fuzz_refine_readers PRIVATE ${PCL_DEFINITIONS})

foreach(reader ${GF_FUZZ_READERS})
  add_executable(gf_fuzz_${reader} readers_fuzz.cc)
  target_compile_definitions(gf_fuzz_${reader} PRIVATE GF_FUZZ_READER="${reader}")
  target_link_libraries(gf_fuzz_${reader} PRIVATE gf_fuzz_refine_readers)
  target_link_options(gf_fuzz_${reader} PRIVATE -fsanitize=fuzzer)
  set_target_properties(gf_fuzz_${reader} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  gf_set_warnings(gf_fuzz_${reader})
endforeach()

# gf-train's model files: a target of its own, the one that needs libtorch (model_file_fuzz.cc).
find_package(Torch REQUIRED)
add_executable(gf_fuzz_model_file model_file_fuzz.cc)
target_link_libraries(gf_fuzz_model_file PRIVATE gf_train ${TORCH_LIBRARIES})
target_include_directories(gf_fuzz_model_file SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_link_options(gf_fuzz_model_file PRIVATE -fsanitize=fuzzer)
set_target_properties(gf_fuzz_model_file PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
gf_set_warnings(gf_fuzz_model_file)
