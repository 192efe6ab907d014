gf_add_test(
  NAME gf_evaluate_tests
  SRCS
    evaluate_test.cc
    grasp_judge_test.cc
    report_test.cc
  LINK gf_evaluate gf_datagen gf_train gf_datasets)
