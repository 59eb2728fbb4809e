# scripts/figures.sh end to end on coarse runs (--quick): every figure written as a decodable, non-blank PNG with
# the controllers' colours, and a PDF; bad input gives one line and a non-zero exit. Needs python3-matplotlib
# (scripts/install-deps.sh installs it); without it the test fails and says so.
add_test(NAME Figures.ScriptWritesEveryFigure
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/figures_test.sh $<TARGET_FILE:qtune> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(Figures.ScriptWritesEveryFigure PROPERTIES
                     LABELS "figures;scripts" TIMEOUT 600
                     ENVIRONMENT "QTUNE_DATA_DIR=${PROJECT_SOURCE_DIR}/data")
