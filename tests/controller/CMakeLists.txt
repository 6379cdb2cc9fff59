# Controller tests. Labels: unit (fast, self-contained), oracle (checked against qp-bench
# references or python3-cvxopt).

# The independent KKT checker (qp_kkt.hpp), compiled once for the three QP tests that use it.
add_library(safenav_test_qp_kkt STATIC qp_kkt.cpp)
target_link_libraries(safenav_test_qp_kkt PUBLIC safenav_controller)

add_executable(test_qp_solver test_qp_solver.cpp)
target_link_libraries(test_qp_solver PRIVATE safenav_test_qp_kkt GTest::gmock GTest::gtest_main)
gtest_discover_tests(test_qp_solver PROPERTIES LABELS unit)

add_executable(test_qp_row_scan test_qp_row_scan.cpp)
target_link_libraries(test_qp_row_scan PRIVATE safenav_controller GTest::gtest_main)
gtest_discover_tests(test_qp_row_scan PROPERTIES LABELS unit)

add_executable(test_qp_no_alloc test_qp_no_alloc.cpp)
target_link_libraries(test_qp_no_alloc PRIVATE safenav_controller GTest::gtest_main)
gtest_discover_tests(test_qp_no_alloc PROPERTIES LABELS unit)

add_executable(test_qp_bench test_qp_bench.cpp)
target_link_libraries(test_qp_bench PRIVATE safenav_test_qp_kkt GTest::gtest_main)
gtest_discover_tests(test_qp_bench PROPERTIES LABELS oracle)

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
          test_delay_prediction)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE safenav_controller_sim GTest::gmock GTest::gtest_main)
  gtest_discover_tests(${t} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endforeach()
