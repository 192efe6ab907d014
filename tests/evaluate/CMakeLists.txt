gf_add_test(
  NAME gf_evaluate_tests
  SRCS
    evaluate_test.cc
    execution_judge_test.cc
    flow_trace_test.cc
    grasp_judge_test.cc
    report_stats_test.cc
    report_test.cc
    resting_poses_test.cc
    urdf_arm_test.cc
  LINK gf_evaluate gf_datagen gf_train gf_datasets assimp::assimp)
