# tests/learning: core/nn, MT-SAC and QWALE math (fast, deterministic).
mtq_add_test(mtq_nn_test SOURCES nn_test.cc LIBS mtq_nn TIMEOUT 60)
mtq_add_test(mtq_sac_test SOURCES sac_test.cc LIBS mtq_sac TIMEOUT 120)
mtq_add_test(mtq_sac_learn_test SOURCES sac_learn_test.cc LIBS mtq_sac TIMEOUT 120)
mtq_add_test(mtq_qwale_test SOURCES qwale_test.cc LIBS mtq_qwale TIMEOUT 60)
mtq_add_test(mtq_learning_alloc_test SOURCES sac_alloc_test.cc LIBS mtq_sac mtq_qwale TIMEOUT 60)
foreach(t mtq_nn_test mtq_sac_test mtq_sac_learn_test mtq_qwale_test mtq_learning_alloc_test)
  target_compile_options(${t} PRIVATE -Wno-maybe-uninitialized)
endforeach()
