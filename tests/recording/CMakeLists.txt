# MCAP recording: the pure parts and the Recorder's queue (GoogleTest), and the files read back
# by the independent reader @mcap/core (web/node_modules) under node's test runner.
add_executable(recording_test recording_test.cpp)
target_link_libraries(recording_test PRIVATE safenav_recording GTest::gtest_main)
safenav_discover_tests(recording_test LABELS "recording;unit" DISCOVERY_TIMEOUT 60)

add_executable(mcap_fixture mcap_fixture.cpp)
target_link_libraries(mcap_fixture PRIVATE safenav_recording)

find_program(SAFENAV_NODE node)
if(SAFENAV_NODE)
  set(_env "MCAP_FIXTURE=$<TARGET_FILE:mcap_fixture>;SAFENAV_WEB_ROOT=${CMAKE_SOURCE_DIR}/web;SAFENAV_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
  if(TARGET safenav-mission)
    # An offline mission's recording, read back too.
    list(APPEND _env "SAFENAV_MISSION_BIN=$<TARGET_FILE:safenav-mission>")
  endif()
  add_test(NAME recording.mcap_core_reader
           COMMAND ${SAFENAV_NODE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/mcap_read.test.mjs)
  set_tests_properties(recording.mcap_core_reader PROPERTIES
    LABELS "recording;web" TIMEOUT 120
    ENVIRONMENT "${_env}")
  if(TARGET safenav)
    # safenav --replay of a Recorder file, through the Foxglove protocol (FoxgloveClient).
    add_test(NAME recording.replay
             COMMAND ${SAFENAV_NODE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/replay.test.mjs)
    set_tests_properties(recording.replay PROPERTIES
      LABELS "recording;web" TIMEOUT 120
      ENVIRONMENT "${_env};SAFENAV_BIN=$<TARGET_FILE:safenav>")
  endif()
endif()
