find_package(GTest REQUIRED)
include(GoogleTest)

add_library(sltestsupport STATIC support/test_support.cpp support/codec_harness.cpp)
target_include_directories(sltestsupport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(sltestsupport PUBLIC SLSTUDIO_DATA_DIR="${SLSTUDIO_DATA_DIR}"
  SLSTUDIO_CLI_PATH="$<TARGET_FILE:slstudio-cli>")
target_link_libraries(sltestsupport PUBLIC slcore GTest::gtest)

# sl_add_test_suite(<name> <folder> [LIBS libs...] [LABELS labels...])
# One GoogleTest executable per test folder: every *.cpp in it (tests mirror src/).
function(sl_add_test_suite name folder)
  cmake_parse_arguments(ARG "" "" "LIBS;LABELS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE sltestsupport GTest::gtest_main ${ARG_LIBS})
  add_dependencies(${name} slstudio-cli)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}"
    ENVIRONMENT "SLSTUDIO_CLI=$<TARGET_FILE:slstudio-cli>")
endfunction()

sl_add_test_suite(test_core core LABELS unit)
sl_add_test_suite(test_io io LABELS unit)
sl_add_test_suite(test_cli cli LABELS e2e)
sl_add_test_suite(test_sim sim LIBS sldevices LABELS unit)
sl_add_test_suite(test_devices devices LIBS sldevices LABELS unit)
sl_add_test_suite(test_calibration calibration LIBS sldevices LABELS unit)
sl_add_test_suite(test_codecs codecs LIBS sldevices LABELS unit)

if(SLSTUDIO_BUILD_APP AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/app/CMakeLists.txt)
  add_subdirectory(app)
endif()
if(SLSTUDIO_BUILD_APP AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/app_calibration/CMakeLists.txt)
  add_subdirectory(app_calibration)
endif()
