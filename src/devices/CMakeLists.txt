# libsldevices: camera and projector interfaces, registries and backends (no Qt).
# Optional backends live in backends/<kind>_<name>.cpp and are added when their SDK is found.
file(GLOB SLDEVICES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(sldevices SHARED ${SLDEVICES_SOURCES})
target_link_libraries(sldevices PUBLIC slcore)

find_package(PkgConfig QUIET)
find_package(OpenGL QUIET)

# sl_optional_backend(<NAME> <enabled> <label> <source> <pkg-config modules...> [LIBS <targets...>])
# adds backends/<source> to sldevices when every module is found (and the LIBS targets exist),
# linking them, and defines SLSTUDIO_HAVE_<NAME>=1 for the code and tests that use it.
function(sl_optional_backend name enabled label source)
  cmake_parse_arguments(B "" "" "LIBS" ${ARGN})
  if(NOT enabled OR NOT PkgConfig_FOUND)
    return()
  endif()
  pkg_check_modules(SL_${name} IMPORTED_TARGET ${B_UNPARSED_ARGUMENTS})
  set(ok ${SL_${name}_FOUND})
  foreach(t IN LISTS B_LIBS)
    if(NOT TARGET ${t})
      set(ok FALSE)
    endif()
  endforeach()
  if(ok)
    target_sources(sldevices PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/backends/${source})
    target_link_libraries(sldevices PRIVATE PkgConfig::SL_${name} ${B_LIBS})
    target_compile_definitions(sldevices PUBLIC SLSTUDIO_HAVE_${name}=1)
    message(STATUS "${label}: enabled")
  else()
    string(REPLACE ";" "/" needs "${B_UNPARSED_ARGUMENTS};${B_LIBS}")
    message(STATUS "${label}: disabled (${needs} not found)")
  endif()
endfunction()

sl_optional_backend(ARAVIS "${SLSTUDIO_WITH_ARAVIS}" "Aravis camera backend" camera_aravis.cpp aravis-0.8)
sl_optional_backend(DC1394 "${SLSTUDIO_WITH_DC1394}" "IIDC (libdc1394) camera backend" camera_iidc.cpp
                    libdc1394-2)
sl_optional_backend(GLFW "${SLSTUDIO_WITH_GLFW}" "GLFW projector backend" projector_glfw.cpp glfw3 glew
                    LIBS OpenGL::GL)
