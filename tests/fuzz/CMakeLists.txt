# Fuzz targets of the parsers that read outside input (see fuzz_entry.h). The normal build runs
# each target's regression corpus; tools/fuzz builds one target with clang's libFuzzer.
set(MNEMO_FUZZ_TARGETS ops program tum_lists config state_file)
set(MNEMO_FUZZ_LIBS mnemo::memory_core mnemo::planning mnemo::camera_source_core mnemo::core mnemo::proto)

if(MNEMO_LIBFUZZER)
  foreach(target IN LISTS MNEMO_FUZZ_TARGETS)
    add_executable(fuzz_${target} ${target}.cc fuzz_support.cc)
    target_compile_definitions(fuzz_${target} PRIVATE MNEMO_LIBFUZZER)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz_${target} PRIVATE ${MNEMO_FUZZ_LIBS})
  endforeach()
else()
  list(TRANSFORM MNEMO_FUZZ_TARGETS APPEND ".cc" OUTPUT_VARIABLE sources)
  mnemo_add_test(NAME fuzz_corpus_test LABELS unit
    SOURCES corpus_test.cc fuzz_support.cc ${sources}
    LIBS ${MNEMO_FUZZ_LIBS})
endif()
