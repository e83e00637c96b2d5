# The repository rules of docs/architecture.md (scripts/check-tree.sh): only shipped weights with
# model cards, at most 3 MB of result JSON, citations inside the repository. Label "unit".
add_test(NAME "tree: repository rules" COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-tree.sh ${PROJECT_SOURCE_DIR})
set_tests_properties("tree: repository rules" PROPERTIES LABELS unit)
