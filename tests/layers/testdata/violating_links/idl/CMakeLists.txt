add_library(mtq_wire STATIC wire.cc)
target_link_libraries(mtq_wire PUBLIC mtq_core)  # rejected: idl/ links none of ours
