
gf_add_executable(NAME gf-bench-grasp-sim SRCS grasp_sim_bench.cc LINK gf_datagen gf_datasets)
gf_add_executable(NAME gf-bench-datagen SRCS datagen_bench.cc LINK gf_datagen gf_datasets)
