gf_add_test(
  NAME gf_evaluate_tests
  SRCS
    grasp_judge_test.cc
    report_test.cc
  LINK gf_evaluate)
