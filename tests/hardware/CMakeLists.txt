# Hardware tests: protocol codecs against the published protocol facts (docs/hardware.md, with
# their public sources), drivers against their emulators over real ptys / sockets.

# --- RMP 200 and serial helpers (tests/hardware/rmp_*.cpp) ---
add_executable(rmp_tests
  rmp_codec_test.cpp
  rmp_device_emulator_test.cpp
  rmp_driver_test.cpp
  rmp_fault_test.cpp
  rmp_libsegwayrmp_test.cpp
  rmp_model_test.cpp
  rmp_serial_pty_test.cpp
  rmp_transport_test.cpp
  rmp_usb_frame_test.cpp
)
target_link_libraries(rmp_tests PRIVATE safenav_hardware GTest::gtest_main GTest::gmock)
gtest_discover_tests(rmp_tests TEST_PREFIX "hardware.rmp." PROPERTIES LABELS hardware
                     DISCOVERY_TIMEOUT 30)

# The emulator program: starts, prints its pty, obeys stdin commands, exits cleanly.
add_test(NAME hardware.rmp.emulator_cli
         COMMAND sh -c "printf 'drop 0.5\\nstall on\\nbogus\\ndrop 7\\nstatus\\nquit\\n' | '$<TARGET_FILE:safenav_rmp_emulator>' --link '' --duration 5")
set_tests_properties(hardware.rmp.emulator_cli PROPERTIES LABELS hardware TIMEOUT 30
  PASS_REGULAR_EXPRESSION "safenav_rmp_emulator: pty /dev/pts/.*unknown command 'bogus'.*drop = 7 is invalid.*pose x=")
# The device emulator program: one world behind the RMP pty and the SCIP TCP port.
add_test(NAME hardware.rmp.device_emulator_cli
         COMMAND safenav_device_emulator --rmp-link "" --laser-port 0 --duration 1 --status-period 0.4)
set_tests_properties(hardware.rmp.device_emulator_cli PROPERTIES LABELS hardware TIMEOUT 60
  PASS_REGULAR_EXPRESSION "RMP 200 on pty /dev/pts/.*on tcp:127.0.0.1:[0-9]+.*run: safenav --base rmp:/dev/pts/[0-9]+ --laser scip-tcp:127.0.0.1:[0-9]+.*true pose")
# Its run-time fault commands on stdin (hardware/tools/device_emulator_control): bad input is
# refused with the reason and changes nothing, good input is confirmed (the effect on a driver
# is server.fault_latch_on_emulators).
add_test(NAME hardware.rmp.device_emulator_control
         COMMAND sh -c "printf 'laser stall maybe\\nlaser stall on\\nrmp disconnect 1e9\\nbogus\\nrmp disconnect 0.2\\nlaser disconnect\\nlaser stall off\\n' | '$<TARGET_FILE:safenav_device_emulator>' --rmp-link '' --laser-port 0 --duration 2")
set_tests_properties(hardware.rmp.device_emulator_control PROPERTIES LABELS hardware TIMEOUT 60
  PASS_REGULAR_EXPRESSION "control: error: laser stall needs on or off, got \"maybe\".*control: ok laser stall on.*control: error: rmp disconnect needs a duration in \\[0, 60\\] s.*control: error: unknown command \"bogus\".*control: ok rmp disconnect 0.2 s.*control: ok laser disconnect 0 s.*control: ok laser stall off")

# --- simulator and SCIP 2.0 ---
add_executable(sim_tests
  sim_world_test.cpp
  sim_devices_test.cpp
  sim_ideal_golden_test.cpp
  sim_realism_test.cpp
  delay_estimator_sim_test.cpp
  priority_inheritance_mutex_test.cpp
)
target_link_libraries(sim_tests PRIVATE safenav_hardware GTest::gtest_main GTest::gmock)
gtest_discover_tests(sim_tests TEST_PREFIX "hardware.sim." PROPERTIES LABELS hardware
                     DISCOVERY_TIMEOUT 60)
add_executable(scip_tests
  scip_codec_test.cpp
  scip_parser_test.cpp
)
target_link_libraries(scip_tests PRIVATE safenav_hardware GTest::gtest_main GTest::gmock)
gtest_discover_tests(scip_tests TEST_PREFIX "hardware.scip." PROPERTIES LABELS hardware
                     DISCOVERY_TIMEOUT 60)

add_executable(scip_driver_tests
  scip_driver_test.cpp
  scip_emulator_test.cpp
  scip_sim_pipeline_test.cpp
  scip_urg_library_test.cpp
)
target_link_libraries(scip_driver_tests PRIVATE safenav_hardware GTest::gtest_main GTest::gmock)
gtest_discover_tests(scip_driver_tests TEST_PREFIX "hardware.scip." PROPERTIES LABELS hardware
                     TIMEOUT 120 DISCOVERY_TIMEOUT 60)
# An independent Python SCIP client (urg_library's open sequence) against the emulator program.
foreach(model urg-04lx utm-30lx ust-10lx)
  add_test(NAME hardware.scip.python_client.${model}
           COMMAND ${SAFENAV_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/scip_python_client.py
                   $<TARGET_FILE:safenav_scip_emulator> ${model})
  set_tests_properties(hardware.scip.python_client.${model} PROPERTIES LABELS hardware TIMEOUT 60)
endforeach()
# --- end simulator and SCIP 2.0 ---
