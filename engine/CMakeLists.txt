upsim_module(upsim_engine ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(upsim_engine PUBLIC upsim_waveforms upsim_acoustics upsim_positioning
  yaml-cpp hdf5::hdf5 OpenMP::OpenMP_CXX)
target_compile_definitions(upsim_engine PRIVATE
  UPSIM_VERSION="${PROJECT_VERSION}" UPSIM_GIT_COMMIT="${UPSIM_GIT_COMMIT}"
  UPSIM_SOURCE_DIR="${UPSIM_SOURCE_DIR}")
