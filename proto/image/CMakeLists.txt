# grasp_image: the one RGB image type and the JPEG (libjpeg-turbo) / PNG (libpng) codecs that the
# firmware (hal/ encoder and replay camera, sim/ renders) and the host (perception, render, link)
# share. Both libraries have arm64 multiarch -dev packages, so it cross-builds with the firmware.

add_library(grasp_image
  src/image.cpp
  src/jpeg.cpp
  src/png.cpp
  src/decode.cpp
  src/file.cpp
)
add_library(grasp::image ALIAS grasp_image)
target_include_directories(grasp_image PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_image PUBLIC grasp::proto PRIVATE grasp::turbojpeg grasp::png)
