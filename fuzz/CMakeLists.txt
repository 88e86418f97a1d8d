# libFuzzer targets for the readers of untrusted files (scripts/fuzz runs them). Each takes the
# input as one file's bytes; anything but cylpose::InputError escaping a reader is a bug.
function(cylpose_fuzzer name)
  add_executable(${name} ${name}.cpp fuzz_support.h)
  target_link_libraries(${name} PRIVATE ${ARGN} cylpose_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

cylpose_fuzzer(fuzz_scenario cylpose::scenarios)
cylpose_fuzzer(fuzz_urdf cylpose::robots)
cylpose_fuzzer(fuzz_mesh cylpose::robots)
cylpose_fuzzer(fuzz_dataset cylpose::estimator cylpose::reports)
