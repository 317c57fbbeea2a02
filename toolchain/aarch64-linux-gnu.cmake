# Cross-compile for the Raspberry Pi 4B (Debian/Raspberry Pi OS arm64) with Debian's
# g++-aarch64-linux-gnu and the arm64 multiarch -dev packages
# (dpkg --add-architecture arm64; apt-get install libfoo-dev:arm64).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(GRASP_TRIPLE aarch64-linux-gnu)

set(CMAKE_C_COMPILER ${GRASP_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${GRASP_TRIPLE}-g++)

# Multiarch: arm64 libraries live in /usr/lib/aarch64-linux-gnu, headers are shared in /usr/include.
set(CMAKE_LIBRARY_ARCHITECTURE ${GRASP_TRIPLE})
set(CMAKE_FIND_ROOT_PATH /usr/${GRASP_TRIPLE} /usr)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# pkg-config must only see the arm64 .pc files.
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/${GRASP_TRIPLE}/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")
set(PKG_CONFIG_EXECUTABLE pkg-config CACHE FILEPATH "pkg-config")

# ctest runs aarch64 test binaries through qemu. -L / lets qemu find the multiarch
# libraries (/lib/ld-linux-aarch64.so.1 and /usr/lib/aarch64-linux-gnu) that dpkg installed.
find_program(GRASP_QEMU qemu-aarch64-static REQUIRED)
# -L / (not /usr/${GRASP_TRIPLE}): with the cross-toolchain sysroot, qemu 7.2 hangs in the first
# pthread_create, so every threaded test timed out.
set(CMAKE_CROSSCOMPILING_EMULATOR ${GRASP_QEMU};-L;/)
