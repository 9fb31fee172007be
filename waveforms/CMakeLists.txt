upsim_module(upsim_waveforms ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upsim_waveforms PUBLIC upsim_core)
