# Monte Carlo localization on an occupancy map: pure computation (no threads, no I/O, no
# allocation per update). Uses controller/ (poses, ScanView) and maps/ (OccupancyMap, the seeded
# random numbers) and nothing else of ours. See docs/localization.md.
add_library(safenav_localization STATIC
  localization_params.cpp
  surface_distance.cpp
  likelihood_field.cpp
  motion_model.cpp
  kld_bins.cpp
  beam_selection.cpp
  monte_carlo_localizer.cpp)
target_link_libraries(safenav_localization PUBLIC safenav_controller safenav_maps)
