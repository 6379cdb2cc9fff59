# Controller tests. Labels: unit (fast, self-contained), oracle (checked against qp-bench
# references or python3-cvxopt), qp (the qp-bench fixture and its determinism check).

# The independent KKT checker (qp_kkt.hpp), compiled once for the three QP tests that use it.
add_library(safenav_test_qp_kkt STATIC qp_kkt.cpp)
target_link_libraries(safenav_test_qp_kkt PUBLIC safenav_controller)

add_executable(test_qp_solver test_qp_solver.cpp)
target_link_libraries(test_qp_solver PRIVATE safenav_test_qp_kkt GTest::gmock GTest::gtest_main)
gtest_discover_tests(test_qp_solver PROPERTIES LABELS unit)

add_executable(test_qp_row_scan test_qp_row_scan.cpp)
target_link_libraries(test_qp_row_scan PRIVATE safenav_controller GTest::gtest_main)
gtest_discover_tests(test_qp_row_scan PROPERTIES LABELS unit)

# The qp-bench set (docs/qp-solver.md): the controller's own QPs along simulated runs
# (qpb_generate), references by python3-cvxopt (qpb_reference.py), certified by the KKT checker
# (qpb_generate --certify), written into the build tree by a fixture before the tests that read
# it. Deterministic: a second generation must give the same bytes.
set(SAFENAV_QPB_FIXTURE_DIR ${CMAKE_CURRENT_BINARY_DIR}/qp_bench)
add_executable(qpb_generate qpb_generate.cpp)
target_link_libraries(qpb_generate PRIVATE safenav_controller_sim safenav_test_qp_kkt)
add_test(NAME controller.qp_bench_generate
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/qpb_make_set.sh $<TARGET_FILE:qpb_generate>
                 ${SAFENAV_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/qpb_reference.py
                 ${SAFENAV_QPB_FIXTURE_DIR})
set_tests_properties(controller.qp_bench_generate PROPERTIES
                     FIXTURES_SETUP qp_bench LABELS "oracle;qp" TIMEOUT 900)
add_test(NAME controller.qp_bench_deterministic
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/qpb_check_deterministic.sh $<TARGET_FILE:qpb_generate>
                 ${SAFENAV_QPB_FIXTURE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/qp_bench_again)
set_tests_properties(controller.qp_bench_deterministic PROPERTIES
                     FIXTURES_REQUIRED qp_bench LABELS "unit;qp")

add_executable(test_qp_no_alloc test_qp_no_alloc.cpp)
target_link_libraries(test_qp_no_alloc PRIVATE safenav_controller GTest::gtest_main)
target_compile_definitions(test_qp_no_alloc PRIVATE
                           SAFENAV_QPB_FIXTURE_DIR="${SAFENAV_QPB_FIXTURE_DIR}")
gtest_discover_tests(test_qp_no_alloc PROPERTIES LABELS unit FIXTURES_REQUIRED qp_bench)

add_executable(test_qp_bench test_qp_bench.cpp)
target_link_libraries(test_qp_bench PRIVATE safenav_test_qp_kkt GTest::gtest_main)
target_compile_definitions(test_qp_bench PRIVATE SAFENAV_QPB_FIXTURE_DIR="${SAFENAV_QPB_FIXTURE_DIR}")
gtest_discover_tests(test_qp_bench PROPERTIES LABELS oracle FIXTURES_REQUIRED qp_bench)

# python3-cvxopt oracle: a fixture writes >= 10,000 random controller-shaped QPs and cvxopt's
# answers into the build tree (seeded; the seed is printed), then the gtest compares.
set(SAFENAV_CVXOPT_ORACLE_DIR ${CMAKE_CURRENT_BINARY_DIR}/cvxopt_oracle)
add_test(NAME controller.qp_cvxopt_oracle_generate
         COMMAND ${SAFENAV_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/qp_cvxopt_oracle.py
                 --out-dir ${SAFENAV_CVXOPT_ORACLE_DIR} --count 10600 --seed 20261214)
set_tests_properties(controller.qp_cvxopt_oracle_generate PROPERTIES
                     FIXTURES_SETUP qp_cvxopt_oracle LABELS oracle TIMEOUT 300)

add_executable(test_qp_cvxopt test_qp_cvxopt.cpp)
target_link_libraries(test_qp_cvxopt PRIVATE safenav_test_qp_kkt GTest::gtest_main)
add_test(NAME controller.qp_vs_cvxopt COMMAND test_qp_cvxopt)
set_tests_properties(controller.qp_vs_cvxopt PROPERTIES
                     FIXTURES_REQUIRED qp_cvxopt_oracle LABELS oracle TIMEOUT 300
                     ENVIRONMENT SAFENAV_CVXOPT_ORACLE_DIR=${SAFENAV_CVXOPT_ORACLE_DIR})

# Control law (controller/): derivatives, parameters, closed loop.
foreach(t test_derivatives test_controller_params test_obstacles test_unicycle_model
          test_controller test_braking test_route_follower test_controller_no_alloc
          test_obstacle_tracker test_freezes
          test_delay_prediction test_people test_teleop_filter)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE safenav_controller_sim GTest::gmock GTest::gtest_main)
  gtest_discover_tests(${t} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endforeach()

# A speed zone's cap on the forward command (ControlInput::speed_limit, issue #19).
add_executable(test_speed_limit test_speed_limit.cpp)
target_link_libraries(test_speed_limit PRIVATE safenav_controller GTest::gtest_main)
gtest_discover_tests(test_speed_limit PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
