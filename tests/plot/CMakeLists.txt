# Tests of the figure tool tools/plot/report.py: CTest runs plot_test.sh,
# one named test per case, on the hand-made result directories fixture/,
# fixture_replicated/, fixture_sweep/, fixture_claims/ and fixture_claims_vary/. Nothing is built. A case is skipped (exit 77) when
# matplotlib (python3-matplotlib) or, for plot.chromium, Chromium is not
# installed; set MRTASIM_PYTHON to use another Python than /usr/bin/python3.
find_program(BASH_EXECUTABLE bash REQUIRED)

foreach(case IN ITEMS single replicated default_out errors escaping chromium sweep sweep_x
                    sweep_errors claims claims_vary claims_errors)
  add_test(NAME plot.${case}
           COMMAND ${BASH_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.sh ${case})
  set_tests_properties(plot.${case} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS plot)
endforeach()
