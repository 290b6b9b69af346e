set(OSAO_SHADERS
  ${PROJECT_SOURCE_DIR}/shaders/lighting.glsl
  ${PROJECT_SOURCE_DIR}/shaders/sphere.vert
  ${PROJECT_SOURCE_DIR}/shaders/sphere.frag
  ${PROJECT_SOURCE_DIR}/shaders/box.vert
  ${PROJECT_SOURCE_DIR}/shaders/box.frag
  ${PROJECT_SOURCE_DIR}/shaders/ambient.glsl
  ${PROJECT_SOURCE_DIR}/shaders/splat.comp
  ${PROJECT_SOURCE_DIR}/shaders/resolve.comp)
osao_embed_shaders(${CMAKE_CURRENT_BINARY_DIR}/shaders.cpp ${OSAO_SHADERS})

# The renderer's objects go into libosao (installed) and straight into the tests and tools.
add_library(osao_render OBJECT
  camera.cpp
  density_volume.cpp
  egl_context.cpp
  gl.cpp
  image_io.cpp
  occlusion.cpp
  palette.cpp
  particles.cpp
  sphere_renderer.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/shaders.cpp)
target_compile_definitions(osao_render PRIVATE osao_EXPORTS)
target_include_directories(osao_render PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>)
target_link_libraries(osao_render
  PUBLIC glm::glm OpenMP::OpenMP_CXX OpenGL::OpenGL OpenGL::EGL OpenImageIO::OpenImageIO)

add_library(osao SHARED $<TARGET_OBJECTS:osao_render>)
add_library(osao::osao ALIAS osao)
generate_export_header(osao EXPORT_FILE_NAME ${PROJECT_BINARY_DIR}/include/osao_export.h)
target_link_libraries(osao
  PUBLIC glm::glm OpenGL::OpenGL
  PRIVATE OpenMP::OpenMP_CXX OpenGL::EGL OpenImageIO::OpenImageIO)
target_include_directories(osao PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(osao PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
install(TARGETS osao EXPORT osaoTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES scene.h frame.h camera.h egl_context.h gl.h sphere_renderer.h image_io.h palette.h
  particles.h occlusion.h density_volume.h
  ${PROJECT_BINARY_DIR}/include/osao_export.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/osao)
