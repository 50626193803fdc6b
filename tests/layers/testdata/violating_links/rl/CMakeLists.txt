add_library(mtq_rl STATIC rl.cc)
# allowed: mtq::core (an alias of a lower layer); rejected: mtq_replay (a
# service), named once although PRIVATE puts it in both link properties
target_link_libraries(mtq_rl PRIVATE mtq::core mtq_replay)
