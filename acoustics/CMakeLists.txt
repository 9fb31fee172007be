upsim_module(upsim_acoustics ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upsim_acoustics PUBLIC upsim_core)
