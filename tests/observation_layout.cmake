# The observation layout Python reads (training/hdc_training/observation_layout.json) is generated
# from the library's table (include/hdc/observation.h): the ctest fails when the committed file
# differs; the target observation_layout_json rewrites it.
set(HDC_OBSERVATION_LAYOUT_JSON ${PROJECT_SOURCE_DIR}/training/hdc_training/observation_layout.json)
add_executable(hdc_observation_layout ${CMAKE_CURRENT_SOURCE_DIR}/layout/observation_layout_main.cpp)
target_link_libraries(hdc_observation_layout PRIVATE hdc::hdc)
add_test(NAME "observation: layout JSON is the library's"
         COMMAND hdc_observation_layout --check ${HDC_OBSERVATION_LAYOUT_JSON})
set_tests_properties("observation: layout JSON is the library's" PROPERTIES LABELS unit)
add_custom_target(observation_layout_json
                  COMMAND hdc_observation_layout --write ${HDC_OBSERVATION_LAYOUT_JSON}
                  COMMENT "Writing ${HDC_OBSERVATION_LAYOUT_JSON} from the library's observation layout")
