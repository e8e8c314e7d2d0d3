# The viewer page's script (viewer/src/main.js with three.js) bundled by esbuild into build/viewer/viewer.js, which
# `p4d view` and `p4d annotate` inline into view.html. npm installs the pinned packages (package-lock.json) into the
# build folder; the source tree is not written.
find_program(P4D_NPM npm)
set(P4D_VIEWER_BUNDLE ${CMAKE_BINARY_DIR}/viewer/viewer.js CACHE INTERNAL "the bundled viewer script")
if(NOT P4D_NPM)
  message(WARNING "npm not found: p4d view and annotate's view.html need ${P4D_VIEWER_BUNDLE}")
  return()
endif()
set(work ${CMAKE_BINARY_DIR}/viewer)
configure_file(package.json ${work}/package.json COPYONLY)
configure_file(package-lock.json ${work}/package-lock.json COPYONLY)
add_custom_command(
  OUTPUT ${work}/node_modules/.package-lock.json
  COMMAND ${P4D_NPM} ci --no-audit --no-fund --loglevel=error
  WORKING_DIRECTORY ${work}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "npm ci (three, esbuild) for the viewer")
add_custom_command(
  OUTPUT ${P4D_VIEWER_BUNDLE}
  COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=${work}/node_modules ${work}/node_modules/.bin/esbuild
          ${CMAKE_CURRENT_SOURCE_DIR}/src/main.js --bundle --minify --format=iife --target=es2020 --log-level=warning
          --outfile=${P4D_VIEWER_BUNDLE}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/main.js ${work}/node_modules/.package-lock.json
  COMMENT "esbuild: the viewer page's script")
add_custom_target(p4d_viewer ALL DEPENDS ${P4D_VIEWER_BUNDLE})
