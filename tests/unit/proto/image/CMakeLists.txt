# proto/image: the shared RGB image type and the JPEG/PNG codecs. TurboJPEG directly too: the
# encoder tests decode with the library itself, so a bug shared by our encoder and decoder cannot
# hide.
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
grasp_add_test(proto_image_test
  SOURCES jpeg_encoder_test.cpp jpeg_decoder_test.cpp png_test.cpp decode_file_test.cpp
  LIBS grasp::image PkgConfig::TURBOJPEG)
