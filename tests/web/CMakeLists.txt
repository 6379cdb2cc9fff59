# Browser tests: node's built-in test runner drives headless Chromium through playwright-core
# (web/node_modules, installed by scripts/setup from web/package-lock.json) against a real
# `safenav --port 0` that each test starts itself. Label "browser": the sanitizer build skips them.
find_program(SAFENAV_NODE node)
set(SAFENAV_CHROMIUM /usr/bin/chromium CACHE FILEPATH "Chromium used by the browser tests")

if(TARGET safenav AND SAFENAV_NODE)
  set(artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
  foreach(name load goal interaction params estop reconnect access origin defects console zones recording localization teleop overlay)
    add_test(NAME web_${name}
             COMMAND ${SAFENAV_NODE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/${name}.test.mjs)
    set_tests_properties(web_${name} PROPERTIES
      LABELS browser
      TIMEOUT 240
      # One browser at a time: two Chromiums plus two servers on 2 cores starve the control loop.
      RESOURCE_LOCK safenav_browser
      ENVIRONMENT "SAFENAV_BIN=$<TARGET_FILE:safenav>;SAFENAV_WEB_ROOT=${CMAKE_SOURCE_DIR}/web;SAFENAV_WEB_ARTIFACTS=${artifacts};SAFENAV_CHROMIUM=${SAFENAV_CHROMIUM}")
  endforeach()
  # Two browsers and two servers each, one of them driving to a wall: 50-170 s on an idle
  # 2-core machine, 240 s and more at load average 28.
  set_tests_properties(web_teleop web_overlay PROPERTIES TIMEOUT 600)
  # These two wait on the page's timers (teleop's 100 ms send loop, the replay's seek) with 45 s
  # bounds; beside the CPU-heavy tests of the other ctest slot they starved past them twice in
  # the full Release run while passing alone, so they run with nothing else beside them.
  set_tests_properties(web_teleop web_recording PROPERTIES RUN_SERIAL TRUE)
endif()

# Browser-free checks of the UI modules (view transform, plot buffer, syntax): run in every build.
if(SAFENAV_NODE)
  add_test(NAME web_unit COMMAND ${SAFENAV_NODE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/unit.test.mjs)
  add_test(NAME web_syntax COMMAND ${SAFENAV_NODE} --experimental-vm-modules --no-warnings ${CMAKE_CURRENT_SOURCE_DIR}/check_syntax.mjs)
  set_tests_properties(web_unit web_syntax PROPERTIES LABELS web TIMEOUT 60)
else()
  message(STATUS "tests/web: node not found, web tests not registered")
endif()

# The Foxglove WebSocket endpoint with the independent client @foxglove/ws-protocol (no browser).
if(TARGET safenav AND SAFENAV_NODE)
  add_test(NAME web_foxglove
           COMMAND ${SAFENAV_NODE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/foxglove.test.mjs)
  set_tests_properties(web_foxglove PROPERTIES
    LABELS "web;foxglove" TIMEOUT 180
    ENVIRONMENT "SAFENAV_BIN=$<TARGET_FILE:safenav>;SAFENAV_WEB_ROOT=${CMAKE_SOURCE_DIR}/web")
endif()
