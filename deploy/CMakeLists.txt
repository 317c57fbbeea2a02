# Installation layout + CPack DEB packages:
#   grasp-firmware  (grasp-fw, systemd unit, /etc/grasp/firmware.json)  -- arm64 by the aarch64 preset,
#                   amd64 by the host preset (an x86 mini-PC with UVC cameras; the installed-system test)
#   grasp-host      (grasp-host, systemd unit, /etc/grasp/host.json)     -- amd64 by the host preset,
#                   arm64 by the aarch64 preset; embedded and kserve detectors, no libtorch dependency
#   grasp-host-gdino (/usr/lib/grasp/libgrasp_gdino.so, the libtorch GroundingDINO plugin grasp-host
#                   dlopen()s for "detector": "gdino")                   -- amd64, when Torch is found
include(GNUInstallDirs)

set(_components "")
if(TARGET grasp-fw)
  install(TARGETS grasp-fw RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT firmware)
  install(FILES systemd/grasp-fw.service DESTINATION lib/systemd/system COMPONENT firmware)
  install(FILES config/firmware.json DESTINATION /etc/grasp COMPONENT firmware)
  install(FILES ${CMAKE_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR}/../grasp-firmware COMPONENT firmware)
  list(APPEND _components firmware)
endif()
if(TARGET grasp-host)
  install(TARGETS grasp-host RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT host)
  install(FILES systemd/grasp-host.service DESTINATION lib/systemd/system COMPONENT host)
  install(FILES config/host.json DESTINATION /etc/grasp COMPONENT host)
  install(FILES ${CMAKE_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR}/../grasp-host COMPONENT host)
  list(APPEND _components host)
endif()
if(TARGET grasp-host AND TARGET grasp_gdino_plugin)
  install(TARGETS grasp_gdino_plugin LIBRARY DESTINATION lib/grasp COMPONENT gdino)
  list(APPEND _components gdino)
endif()
if(NOT _components)
  return()
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME grasp)
set(CPACK_PACKAGE_VENDOR "GRASP")
set(CPACK_PACKAGE_CONTACT "GRASP developers <grasp@localhost>")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_DIRECTORY ${CMAKE_BINARY_DIR}/packages)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL ${_components})
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
if(CMAKE_CROSSCOMPILING)
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
else()
  execute_process(COMMAND dpkg --print-architecture OUTPUT_VARIABLE _arch OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${_arch})
endif()
# dpkg-shlibdeps resolves the shared-library dependencies from the installed (multiarch) packages.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_NAME grasp-firmware)
# postinst/postrm create and remove the grasp system user (adduser/deluser); shlibdeps adds the rest.
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_HOST_PACKAGE_NAME grasp-host)
set(CPACK_DEBIAN_GDINO_PACKAGE_NAME grasp-host-gdino)
# shlibdeps adds libtorch and the rest; the plugin only runs inside the grasp-host of its version.
set(CPACK_DEBIAN_GDINO_PACKAGE_DEPENDS "grasp-host (= ${PROJECT_VERSION})")
set(CPACK_DEBIAN_GDINO_PACKAGE_SECTION misc)
set(CPACK_COMPONENT_GDINO_DESCRIPTION "GRASP host GroundingDINO detector on libtorch (the plugin grasp-host loads for detector gdino)")
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_HOST_PACKAGE_SECTION misc)
set(CPACK_COMPONENT_FIRMWARE_DESCRIPTION "GRASP firmware daemon for the Raspberry Pi 4B arm (real-time control loop, camera streaming)")
if(TARGET grasp_gdino_plugin)
  set(CPACK_COMPONENT_HOST_DESCRIPTION "GRASP host daemon (embedded colour detector, GroundingDINO on a KServe v2 / Triton server, goal planner, robot link server; in-process GroundingDINO on libtorch: grasp-host-gdino)")
else()
  # Debian's libtorch-dev is not Multi-Arch co-installable, so the cross build has no GroundingDINO.
  set(CPACK_COMPONENT_HOST_DESCRIPTION "GRASP host daemon (embedded colour detector, goal planner, robot link server; built without the GroundingDINO/libtorch backend)")
endif()
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/firmware/postinst
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/firmware/prerm
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/firmware/postrm
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/firmware/conffiles)
set(CPACK_DEBIAN_HOST_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/host/postinst
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/host/prerm
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/host/postrm
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/host/conffiles)
include(CPack)
