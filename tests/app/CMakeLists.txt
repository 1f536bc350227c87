# Qt Test suites of the desktop application. They need an X server with OpenGL (VTK does
# not render with the offscreen platform): run them under
#   xvfb-run -a -s "-screen 0 1280x1024x24" ctest --test-dir build -L app
find_package(Qt5 REQUIRED COMPONENTS Test)

add_library(slapptestsupport STATIC app_test_support.cpp)
target_link_libraries(slapptestsupport PUBLIC slapp Qt5::Test)
target_include_directories(slapptestsupport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(slapptestsupport PROPERTIES AUTOMOC ON)

# One executable per test_*.cpp file.
file(GLOB SLAPP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(source ${SLAPP_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  set_target_properties(${name} PROPERTIES AUTOMOC ON)
  target_link_libraries(${name} PRIVATE slapptestsupport)
  add_test(NAME app.${name} COMMAND ${name})
  set_tests_properties(app.${name} PROPERTIES LABELS "app;gui" TIMEOUT 180
    ENVIRONMENT "QT_QPA_PLATFORM=xcb")
endforeach()
