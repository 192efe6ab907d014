
gf_add_executable(NAME gf-bench-grasp-sim SRCS grasp_sim_bench.cc LINK gf_datagen gf_datasets)
