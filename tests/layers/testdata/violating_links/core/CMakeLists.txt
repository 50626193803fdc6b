add_library(mtq_core STATIC core.cc)
add_library(mtq::core ALIAS mtq_core)
add_library(mtq_core_iface INTERFACE)
target_link_libraries(mtq_core_iface INTERFACE mtq_core mtq_learner)  # rejected: mtq_learner
