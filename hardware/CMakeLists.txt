# Device drivers (Segway RMP 200, Hokuyo SCIP 2.0), their emulators and the simulator.
add_library(safenav_hardware STATIC)
target_link_libraries(safenav_hardware PUBLIC safenav_controller safenav_maps Threads::Threads)
find_package(CLI11 REQUIRED)

# --- shared: the device interfaces ---
target_sources(safenav_hardware PRIVATE
  mobile_base.cpp
)

# --- serial/ (pty + termios helpers, used by the RMP and SCIP serial transports) ---
target_sources(safenav_hardware PRIVATE
  serial/fd_io.cpp
  serial/pseudo_terminal.cpp
  serial/serial_port.cpp
  serial/termios_config.cpp
)

# --- rmp/ (Segway RMP 200: codec, transports, driver, emulator) ---
target_sources(safenav_hardware PRIVATE
  rmp/command_codec.cpp
  rmp/status_codec.cpp
  rmp/status_words.cpp
  rmp/integrator_odometry.cpp
  rmp/usb_frame.cpp
  rmp/serial_transport.cpp
  rmp/socketcan_transport.cpp
  rmp/transport.cpp
  rmp/rmp_driver.cpp
  rmp/rmp_model.cpp
  rmp/rmp_emulator.cpp
  rmp/world_plant.cpp
)

# --- tools/ (RMP emulator program) ---
add_executable(safenav_rmp_emulator tools/rmp_emulator_main.cpp)
target_link_libraries(safenav_rmp_emulator PRIVATE safenav_hardware CLI11::CLI11)
add_executable(safenav_device_emulator tools/device_emulator_main.cpp tools/device_emulator_control.cpp)
target_link_libraries(safenav_device_emulator PRIVATE safenav_hardware CLI11::CLI11)

# --- simulator ---
target_sources(safenav_hardware PRIVATE
  sim/laser_sweep.cpp
  sim/simulation_config.cpp
  sim/wheel_odometry.cpp
  sim/simulated_world.cpp
  sim/simulated_devices.cpp
  sim/real_time_simulation.cpp
  sim/world_scan_source.cpp
)
# --- end simulator ---

# --- Hokuyo SCIP 2.0 ---
target_sources(safenav_hardware PRIVATE
  scip/codec.cpp
  scip/reply_parser.cpp
  scip/messages.cpp
  scip/emulated_model.cpp
  scip/emulator_protocol.cpp
  scip/emulator.cpp
  scip/transport.cpp
  scip/scip_driver.cpp
)
add_executable(safenav_scip_emulator tools/scip_emulator_main.cpp)
target_link_libraries(safenav_scip_emulator PRIVATE safenav_hardware CLI11::CLI11)
# --- end Hokuyo SCIP 2.0 ---
