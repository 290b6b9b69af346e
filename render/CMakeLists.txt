set(OSAO_SHADERS
  ${PROJECT_SOURCE_DIR}/shaders/lighting.glsl
  ${PROJECT_SOURCE_DIR}/shaders/sphere.vert
  ${PROJECT_SOURCE_DIR}/shaders/sphere.frag
  ${PROJECT_SOURCE_DIR}/shaders/impostor.glsl
  ${PROJECT_SOURCE_DIR}/shaders/ellipsoid.glsl
  ${PROJECT_SOURCE_DIR}/shaders/shade.frag
  ${PROJECT_SOURCE_DIR}/shaders/fullscreen.vert
  ${PROJECT_SOURCE_DIR}/shaders/ellipsoid.vert
  ${PROJECT_SOURCE_DIR}/shaders/ellipsoid.frag
  ${PROJECT_SOURCE_DIR}/shaders/bond.glsl
  ${PROJECT_SOURCE_DIR}/shaders/bond.vert
  ${PROJECT_SOURCE_DIR}/shaders/bond.frag
  ${PROJECT_SOURCE_DIR}/shaders/box.vert
  ${PROJECT_SOURCE_DIR}/shaders/box.frag
  ${PROJECT_SOURCE_DIR}/render/ao_shared.h
  ${PROJECT_SOURCE_DIR}/shaders/ambient.glsl
  ${PROJECT_SOURCE_DIR}/shaders/splat.comp
  ${PROJECT_SOURCE_DIR}/shaders/resolve.comp
  ${PROJECT_SOURCE_DIR}/shaders/downsample.comp
  ${PROJECT_SOURCE_DIR}/shaders/sphere_ao.comp
  ${PROJECT_SOURCE_DIR}/shaders/contact.glsl
  ${PROJECT_SOURCE_DIR}/shaders/contact_axes.comp
  ${PROJECT_SOURCE_DIR}/shaders/contact_grid.comp)
osao_embed_files(${CMAKE_CURRENT_BINARY_DIR}/shaders.cpp shader_source ${OSAO_SHADERS})

# The renderer's objects go into libosao (installed) and straight into the tests and tools.
add_library(osao_render OBJECT
  ao_params.cpp
  camera.cpp
  density_volume.cpp
  egl_context.cpp
  gl.cpp
  gl_programs.cpp
  huge_pages.cpp
  lights.cpp
  outline.cpp
  palette.cpp
  particles.cpp
  splat.cpp
  read_back.cpp
  sphere_renderer.cpp
  supersample.cpp
  transparency.cpp
  text.cpp
  threads.cpp
  volume_texture.cpp
  cpu/cones.cpp
  cpu/contact.cpp
  cpu/cpu_passes.cpp
  cpu/occlusion.cpp
  cpu/shading.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/shaders.cpp)
target_compile_definitions(osao_render PRIVATE osao_EXPORTS)
# The density splat's block loops (splat_kernel.h, in particles.cpp and splat.cpp), the culler's
# cells (cpu/occlusion.cpp) and the cone pass's samples (cpu/cones.cpp) compare and convert
# floats: GCC vectorizes them only where it may assume that no floating-point trap is watched.
# The results are the same.
set_source_files_properties(particles.cpp splat.cpp cpu/cones.cpp PROPERTIES COMPILE_OPTIONS
                            -fno-trapping-math)
# The CPU shading pass's and the culler's square roots too: GCC keeps a call to set errno beside
# each unless told that nothing reads it (their arguments are never negative).
set_source_files_properties(cpu/shading.cpp cpu/occlusion.cpp cpu/contact.cpp PROPERTIES COMPILE_OPTIONS
                            "-fno-trapping-math;-fno-math-errno")
# The export header generated for libosao (adaptor/CMakeLists.txt), used by these headers.
target_include_directories(osao_render PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>)
target_link_libraries(osao_render
  PUBLIC glm::glm OpenMP::OpenMP_CXX OpenGL::OpenGL OpenGL::EGL ${CMAKE_DL_LIBS}
  # Text in the pictures (text.cpp): FreeType, and the font of Debian's fonts-dejavu-core.
  Freetype::Freetype)
