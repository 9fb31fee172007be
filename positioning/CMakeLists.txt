upsim_module(upsim_positioning ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upsim_positioning PUBLIC upsim_core Ceres::ceres)
