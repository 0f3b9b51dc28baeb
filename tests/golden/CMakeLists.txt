# Golden runs: scenario + seed -> byte-identical results (docs/testing.md).
# Regenerate deliberately with tools/update-golden.sh after a change that is
# meant to alter results, and say why in the commit message.
# Allocators pinned by the baseline golden run.
set(MRTASIM_GOLDEN_ALLOCATORS "local,auction,pauction,central")
add_test(NAME golden.baseline
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check.sh $<TARGET_FILE:mrtasim_tool> ${PROJECT_SOURCE_DIR}
          baseline ${MRTASIM_GOLDEN_ALLOCATORS} ${CMAKE_CURRENT_SOURCE_DIR}/baseline)
