# Google Benchmark suites, one executable per file.
file(GLOB SLBENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${SLBENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE slcore sldevices benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE SLSTUDIO_DATA_DIR="${SLSTUDIO_DATA_DIR}")
endforeach()
