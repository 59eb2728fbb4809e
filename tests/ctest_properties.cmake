# Properties of single GoogleTest tests, which exist only once discovered: ctest reads this file after every test
# is registered (tests/cli/CMakeLists.txt adds it last). A name that no longer exists is ignored silently.

# The label "long": tests of minutes each under the sanitizers, which scripts/test-sanitized.sh leaves out
# (ctest -LE long) to keep the sanitized CI pass within its time. Each is an end-to-end run of code that shorter
# tests cover piece by piece; the Release pass runs them all. Times in docs/fuzzing.md.
set_tests_properties(
    Envelope.BisectionAgreesWithADenseScanOfTheScale
    Envelope.ThreadsDoNotChangeTheEnvelopeAndSectorEdgesSeparateTheClasses
    Install.ExampleBuildsAgainstTheInstalledPackage
    Cli.ReproduceRunsTheWholeStudy
    Reproduce.ThreadsDoNotChangeTheResultsAndAStudyDirectoryResumes
    StudyCli.KillNineAtAnyMomentThenResumeGivesTheUninterruptedTables
    StudyCli.ThreadCountShardsAndMergeGiveTheSameTables
    StudyCli.MpiRanksGiveTheSameTablesAsOneProcess
  PROPERTIES LABELS long)

# Under ASan, OpenMPI's MPI_Finalize leaves some 3,300 blocks of its own (libmpi, libopen-pal and the MCA
# components it dlopens and unloads before LeakSanitizer reports, so their stacks cannot be matched by a
# suppression file): no leak checking in the two tests that run qtune under mpirun (the long one and its short
# form, which the sanitized pass runs); the address and UB checks stay. Without ASan the variable is ignored.
set_tests_properties(StudyCli.MpiRanksGiveTheSameTablesAsOneProcess
                     StudyCli.MpiRanksGiveTheSameTablesAsOneProcessOnASmallStudy
  PROPERTIES ENVIRONMENT_MODIFICATION "ASAN_OPTIONS=string_append::detect_leaks=0")
