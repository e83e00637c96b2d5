# The repository rules of docs/architecture.md (scripts/check-tree.sh): only shipped weights with
# model cards, at most 3 MB of result JSON, pictures as PNGs of at most 300 KB, citations inside
# the repository. Label "unit".
add_test(NAME "tree: repository rules" COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-tree.sh ${PROJECT_SOURCE_DIR})
set_tests_properties("tree: repository rules" PROPERTIES LABELS unit)
# The picture rule bites: a 400 KB PNG and a JPEG in a scratch tree are both refused.
add_test(NAME "tree: pictures are small PNGs"
  COMMAND sh -c "d=$(mktemp -d) && mkdir -p $d/docs/figures && printf '\\211PNG\\r\\n\\032\\n' > $d/docs/figures/big.png && head -c 409600 /dev/zero >> $d/docs/figures/big.png && : > $d/docs/figures/a.jpg && ${PROJECT_SOURCE_DIR}/scripts/check-tree.sh $d; rc=$?; rm -rf $d; echo rc=$rc")
set_tests_properties("tree: pictures are small PNGs" PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "big.png is 409608 bytes, more than 307200[^\n]*\n.*a.jpg: pictures are PNGs|a.jpg: pictures are PNGs.*big.png is 409608 bytes.*rc=1")
