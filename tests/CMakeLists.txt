# One GoogleTest binary per core module (tests/<module>/*.cpp) and per layer.
include(GoogleTest)
set(UGV_SERIAL_TEST_DIRS firmware sitl)
file(GLOB test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS test_dirs)
  if(NOT IS_DIRECTORY ${dir})
    continue()
  endif()
  get_filename_component(name ${dir} NAME)
  # The sanitizer stage runs no sitl test (whole processes in real time): it need not build them.
  if(UGV_SANITIZE AND name STREQUAL "sitl")
    continue()
  endif()
  if(EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})  # a folder with special needs defines its own tests
    continue()
  endif()
  # Tests mirror the source folders: tests/sysid/narx/*.cpp belong to test_sysid.
  file(GLOB_RECURSE test_sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(NOT test_sources)
    continue()
  endif()
  add_executable(test_${name} ${test_sources})
  target_link_libraries(test_${name} PRIVATE ugv_core GTest::gtest_main GTest::gmock ugv_warnings)
  target_include_directories(test_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # test_temp.h
  if(TARGET ugv_${name})
    target_link_libraries(test_${name} PRIVATE ugv_${name})
  endif()
  target_compile_definitions(test_${name} PRIVATE
    UGV_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}" UGV_VERSION="${PROJECT_VERSION}")
  # Tests with real-time expectations (threads at 100 Hz, link timeouts, whole
  # processes) run alone, so a parallel CPU-heavy test cannot starve them.
  set(serial FALSE)
  if(name IN_LIST UGV_SERIAL_TEST_DIRS)
    set(serial TRUE)
  endif()
  # The sitl tests include the deployed round trip, about 3.5 minutes of recording.
  set(timeout 600)
  if(name STREQUAL "sitl")
    set(timeout 900)
  endif()
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS ${name} RUN_SERIAL ${serial} TIMEOUT ${timeout})
endforeach()

# The SHA-256 of MAVLink signing is checked against OpenSSL's.
target_link_libraries(test_mavlink PRIVATE OpenSSL::Crypto)

# The layers of src/ugv include one way (core <- io <- client, firmware <- companion).
add_test(NAME Layering.IncludesRunOneWay COMMAND /usr/bin/python3 ${UGV_SOURCE_DIR}/scripts/check-layers.py ${UGV_SOURCE_DIR})
set_tests_properties(Layering.IncludesRunOneWay PROPERTIES LABELS layering)
# The shape of the code: no function in src/ apps/ python/ over 100 lines, no file in
# src/ python/ over 600; every C++ source formatted with .clang-format.
add_test(NAME Shape.FunctionsAndFilesStayShort COMMAND /usr/bin/python3 ${UGV_SOURCE_DIR}/scripts/check-function-size.py ${UGV_SOURCE_DIR})
add_test(NAME Shape.SourcesAreFormatted COMMAND ${UGV_SOURCE_DIR}/scripts/check-format.sh ${UGV_SOURCE_DIR})
set_tests_properties(Shape.FunctionsAndFilesStayShort Shape.SourcesAreFormatted PROPERTIES LABELS layering)

# Mission sets from the command line (docs/simulation.md, "Mission sets"): whole
# processes, so labelled `system`. --strict exits 3 unless every mission reaches its goal.
add_test(NAME CliSets.SmcRobustReachesEveryAnyHeadingGoalOnTheNarxPlant
  COMMAND $<TARGET_FILE:ugv> simulate --mission any-heading --controller smc-robust --strict)
add_test(NAME CliSets.SmcRobustReachesEveryAnyHeadingGoalOnTheTwin
  COMMAND $<TARGET_FILE:ugv> simulate --mission any-heading --controller smc-robust --plant twin --strict)
add_test(NAME CliSets.CompareRunsARandomObstacleSetWithATotalPerController
  COMMAND $<TARGET_FILE:ugv> compare --mission random-obstacles:3:7 --controllers smc,smc-robust)
set_tests_properties(CliSets.CompareRunsARandomObstacleSetWithATotalPerController PROPERTIES
  PASS_REGULAR_EXPRESSION "mission random-obstacles-7-2 / plant.*total random-obstacles:3:7 / smc-robust / [^:]*: [0-3] of 3 missions")
add_test(NAME CliSets.MontecarloRunsEveryMissionOfASetAndATotal
  COMMAND $<TARGET_FILE:ugv> montecarlo --mission any-heading --controller smc-robust --runs 2 --json)
set_tests_properties(CliSets.MontecarloRunsEveryMissionOfASetAndATotal PROPERTIES
  PASS_REGULAR_EXPRESSION "\"mission_set\":\"any-heading\".*\"total\":{\"missions\":16,\"runs\":32")
set_tests_properties(CliSets.SmcRobustReachesEveryAnyHeadingGoalOnTheNarxPlant
  CliSets.SmcRobustReachesEveryAnyHeadingGoalOnTheTwin
  CliSets.CompareRunsARandomObstacleSetWithATotalPerController
  CliSets.MontecarloRunsEveryMissionOfASetAndATotal PROPERTIES LABELS "system;cli")
# The global planner (docs/navigation.md): the U-trap and the maze reached by both
# controllers on both plants, the corridor too, and 500 random fields reached without a collision on the NARX
# plant and on the twin (the planner and the EKF by default).
foreach(controller pid smc-robust)
  add_test(NAME CliSets.PlannerReachesTheUTrapTheMazeAndTheCorridor_${controller}
    COMMAND $<TARGET_FILE:ugv> simulate --mission u-trap,maze,corridor --controller ${controller} --strict)
  add_test(NAME CliSets.PlannerReachesTheUTrapTheMazeAndTheCorridorOnTheTwin_${controller}
    COMMAND $<TARGET_FILE:ugv> simulate --mission u-trap,maze,corridor --controller ${controller}
      --plant twin --strict)
  add_test(NAME CliSets.PlannerReaches500RandomFields_${controller}
    COMMAND $<TARGET_FILE:ugv> simulate --mission random-obstacles:500 --controller ${controller}
      --strict)
  add_test(NAME CliSets.PlannerReaches500RandomFieldsOnTheTwin_${controller}
    COMMAND $<TARGET_FILE:ugv> simulate --mission random-obstacles:500 --controller ${controller}
      --plant twin --strict)
  set_tests_properties(CliSets.PlannerReachesTheUTrapTheMazeAndTheCorridor_${controller}
    CliSets.PlannerReachesTheUTrapTheMazeAndTheCorridorOnTheTwin_${controller}
    CliSets.PlannerReaches500RandomFields_${controller}
    CliSets.PlannerReaches500RandomFieldsOnTheTwin_${controller} PROPERTIES LABELS "system;cli")
endforeach()
# The shipped tuned smc-robust keeps >= 99 % on obstacles on both plants (docs/tuning.md).
foreach(plant narx twin)
  set(plant_args)
  if(plant STREQUAL "twin")
    set(plant_args --plant twin)
  endif()
  add_test(NAME CliSets.TunedSmcRobustReaches99PercentOnObstacles_${plant}
    COMMAND $<TARGET_FILE:ugv> montecarlo --mission obstacles --settings ${UGV_SOURCE_DIR}/config/tuned/smc_robust.yaml
            --runs 200 --seed 2 ${plant_args} --json)
  set_tests_properties(CliSets.TunedSmcRobustReaches99PercentOnObstacles_${plant} PROPERTIES LABELS "system;cli"
    PASS_REGULAR_EXPRESSION "\"success_rate\":(1\\.0|0\\.99[0-9]*)[,}]")
endforeach()
# montecarlo and tune under mpirun print the single-process result (apps/ugv/mpi_campaign.h).
add_test(NAME Mpi.MonteCarloEqualsOneProcess
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/mpi_equal.py ${MPIEXEC_EXECUTABLE}
    $<TARGET_FILE:ugv> montecarlo --mission obstacles --runs 24 --seed 3 --threads 1 --json)
add_test(NAME Mpi.TuneEqualsOneProcess
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/mpi_equal.py ${MPIEXEC_EXECUTABLE}
    $<TARGET_FILE:ugv> tune --mission obstacle-free --held-out real --runs 3 --generations 2
    --population 5 --threads 1 --seed 4 --out @OUT@.yaml --json)
set_tests_properties(Mpi.MonteCarloEqualsOneProcess Mpi.TuneEqualsOneProcess
  PROPERTIES LABELS system TIMEOUT 120)
