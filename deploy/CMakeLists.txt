# What an installed mnemo needs besides its executables (core/paths.h has the layout), the build
# tree's mirror of it, and the Debian package (CPack).

# share/mnemo/<name> -> the source folder it comes from.
set(mnemo_share
  fastdds ${CMAKE_CURRENT_SOURCE_DIR}/fastdds
  config ${CMAKE_CURRENT_SOURCE_DIR}/config
  launch ${CMAKE_CURRENT_SOURCE_DIR}/launch
  data/procthor ${MNEMO_SOURCE_DIR}/common/world/data/procthor
  detector ${MNEMO_SOURCE_DIR}/tools/detector)

# The build tree mirrors the install layout with links, so a binary finds its files relative to
# itself in both, and an edit of a source profile or config shows in the build at once.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/mnemo/data)
set(pairs ${mnemo_share})
while(pairs)
  list(POP_FRONT pairs name from)
  if(NOT EXISTS ${CMAKE_BINARY_DIR}/share/mnemo/${name})
    file(CREATE_LINK ${from} ${CMAKE_BINARY_DIR}/share/mnemo/${name} SYMBOLIC)
  endif()
  # The detector's npm packages are not shipped: their model's upstream states no licence
  # (tools/detector/README.md); `npm ci` in share/mnemo/detector installs them.
  install(DIRECTORY ${from}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/mnemo/${name} PATTERN node_modules EXCLUDE)
endwhile()

install(PROGRAMS ${MNEMO_SOURCE_DIR}/tools/make-keystore DESTINATION ${CMAKE_INSTALL_BINDIR} RENAME mnemo-make-keystore)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/debian/copyright DESTINATION ${CMAKE_INSTALL_DOCDIR})
# A native package's changelog is changelog.gz, gzipped with -n (no timestamp: reproducible).
set(changelog_gz ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz)
add_custom_command(OUTPUT ${changelog_gz}
  COMMAND gzip -9 -n -c ${CMAKE_CURRENT_SOURCE_DIR}/debian/changelog > ${changelog_gz}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/debian/changelog VERBATIM)
add_custom_target(mnemo_debian_changelog ALL DEPENDS ${changelog_gz})
install(FILES ${changelog_gz} DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/systemd/mnemo@.service DESTINATION lib/systemd/system)

# `cpack` in the build tree (tools/package): mnemo_<version>_amd64.deb, installing to /usr.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME mnemo)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(MNEMO_PACKAGE_CONTACT "mnemo developers <mnemo@example.org>" CACHE STRING "the package's Maintainer field")
set(CPACK_PACKAGE_CONTACT "${MNEMO_PACKAGE_CONTACT}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "embodied planning stack for home robots over DDS")
# Debian wraps the extended description at 80 columns.
set(CPACK_PACKAGE_DESCRIPTION "mnemo keeps a textual, object-centric memory of a home from
an RGB-D camera, plans natural-language tasks as programs of skill calls,
has every step judged by the environment and trains itself from that
feedback. Five services exchange Fast DDS topics.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# `fastdds` (discovery server, shm clean) is a program, not a library dpkg-shlibdeps can see.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "fastdds-tools")
# openssl: tools/make-keystore; nodejs: the detector's default backend runs its model in Node.js.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "openssl, nodejs")
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS OFF)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_PACKAGE_INSTALL_DIRECTORY mnemo)
include(CPack)
