gf_add_test(
  NAME gf_datagen_tests
  SRCS
    candidates_test.cc
    convex_decomposition_test.cc
    datagen_test.cc
    geometric_labels_test.cc
    grasp_labeler_test.cc
    grasp_sim_test.cc
    label_votes_test.cc
  LINK gf_datagen gf_datasets)
