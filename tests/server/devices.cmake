# Full stack on the device emulators (included from tests/server/CMakeLists.txt).
if(TARGET safenav AND TARGET safenav_device_emulator)
  add_test(NAME server.full_stack_on_emulators
           COMMAND ${SAFENAV_DEBIAN_PYTHON} -m unittest -v full_stack_test
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(server.full_stack_on_emulators PROPERTIES
    LABELS "server;integration;hardware"
    TIMEOUT 240
    ENVIRONMENT "SAFENAV_BIN=$<TARGET_FILE:safenav>;SAFENAV_DEVICE_EMULATOR=$<TARGET_FILE:safenav_device_emulator>;SAFENAV_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
  # Issue #16, defect 5: a frozen laser or a vanished base link pauses the goal until an
  # operator resumes, through the real transports (faults typed on the emulator's stdin).
  add_test(NAME server.fault_latch_on_emulators
           COMMAND ${SAFENAV_DEBIAN_PYTHON} -m unittest -v fault_latch_test
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(server.fault_latch_on_emulators PROPERTIES
    LABELS "server;integration;hardware"
    TIMEOUT 420
    ENVIRONMENT "SAFENAV_BIN=$<TARGET_FILE:safenav>;SAFENAV_DEVICE_EMULATOR=$<TARGET_FILE:safenav_device_emulator>;SAFENAV_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endif()

# open_devices() and the --base / --laser spellings.
if(TARGET safenav_runtime)
  add_executable(server_devices_test devices_test.cpp)
  target_link_libraries(server_devices_test PRIVATE safenav_runtime GTest::gmock_main)
  safenav_discover_tests(server_devices_test LABELS "server;unit" DISCOVERY_TIMEOUT 60)
endif()
