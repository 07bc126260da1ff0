# Interoperability with node-mavlink, an independent MAVLink v2 implementation
# (npm), over real loopback UDP sockets, unsigned and signed, in both
# directions. The package is installed into the build tree at test time.
find_program(UGV_NODE node)
find_program(UGV_NPM npm)
if(NOT UGV_NODE OR NOT UGV_NPM)
  message(WARNING "node/npm not found: MAVLink interoperability tests are not registered")
  return()
endif()
set(node_prefix ${CMAKE_CURRENT_BINARY_DIR}/node)
add_test(NAME interop_npm_install
  COMMAND ${UGV_NPM} install --no-audit --no-fund --prefix ${node_prefix} node-mavlink@^2.0.9)
set_tests_properties(interop_npm_install PROPERTIES
  FIXTURES_SETUP node_mavlink LABELS interop TIMEOUT 600)
foreach(mode unsigned signed)
  add_test(NAME interop_node_mavlink_${mode}
    COMMAND ${UGV_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/interop.js ${mode}
            $<TARGET_FILE:ugv-firmware> ${CMAKE_CURRENT_BINARY_DIR}/work_${mode})
  set_tests_properties(interop_node_mavlink_${mode} PROPERTIES
    FIXTURES_REQUIRED node_mavlink LABELS interop TIMEOUT 120
    ENVIRONMENT "NODE_PATH=${node_prefix}/node_modules")
endforeach()
