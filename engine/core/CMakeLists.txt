upsim_module(upsim_core ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upsim_core PUBLIC Eigen3::Eigen PkgConfig::FFTW3)
