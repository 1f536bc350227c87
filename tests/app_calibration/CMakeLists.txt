# Qt Test of the calibration dialog. Runs under Xvfb (xvfb-run ctest) or, without a display,
# on the offscreen platform (the dialog has no OpenGL parts).
find_package(Qt5 5.12 REQUIRED COMPONENTS Core Gui Widgets Test)

if(TARGET slapp)
  set(SL_CALIBRATION_DIALOG_LIB slapp)
else()
  # The application library is not in this build: compile the dialog on its own.
  add_library(slcalibdialog STATIC ${CMAKE_SOURCE_DIR}/src/app/calibration_dialog.cpp
    ${CMAKE_SOURCE_DIR}/src/app/calibration_dialog.h)
  set_target_properties(slcalibdialog PROPERTIES AUTOMOC ON)
  target_include_directories(slcalibdialog PUBLIC ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(slcalibdialog PUBLIC slcore sldevices Qt5::Widgets)
  set(SL_CALIBRATION_DIALOG_LIB slcalibdialog)
endif()

add_executable(test_app_calibration test_calibration_dialog.cpp)
set_target_properties(test_app_calibration PROPERTIES AUTOMOC ON)
target_link_libraries(test_app_calibration PRIVATE ${SL_CALIBRATION_DIALOG_LIB} sltestsupport
  Qt5::Widgets Qt5::Test)
add_test(NAME app_calibration_dialog COMMAND test_app_calibration)
set_tests_properties(app_calibration_dialog PROPERTIES LABELS "gui;e2e" TIMEOUT 300)

# The main window's "Perform calibration" action opens the dialog and a saved calibration
# becomes the application's calibration (needs the application's test support and OpenGL).
if(TARGET slapptestsupport)
  add_executable(test_app_calibration_main_window test_main_window_calibration.cpp)
  set_target_properties(test_app_calibration_main_window PROPERTIES AUTOMOC ON)
  target_link_libraries(test_app_calibration_main_window PRIVATE slapptestsupport sltestsupport)
  add_test(NAME app_calibration_main_window COMMAND test_app_calibration_main_window)
  set_tests_properties(app_calibration_main_window PROPERTIES LABELS "app;gui" TIMEOUT 180
    ENVIRONMENT "QT_QPA_PLATFORM=xcb")
endif()
