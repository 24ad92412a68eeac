# Fuzzing (docs/reliability.md, "Fuzzing").  A stage that parses untrusted
# input appends [name, [entry sources], [deps], max_len] to
# thaw_fuzz_targets (top-level meson.build); the entry defines
# LLVMFuzzerTestOneInput and its seed corpus is tests/fuzz/<name>/.  A new
# target is that one line, its entry file and its corpus folder.  For each:
#   fuzz_<name>_corpus (suite unit, every build): the entry run once over
#     every file of the corpus without libFuzzer (replay.c), so each
#     reproducer kept there is a regression test, also under sanitizers;
#   fuzz_<name> (-Dfuzz=true with clang): the libFuzzer binary.
# 'fuzz' (suite fuzz) runs each libFuzzer binary for a fixed time over a
# copy of its corpus; a build without them has run_fuzz.py build them with
# clang, ASan and UBSan in a scratch folder first.
fuzz_inc = include_directories('.')
# The replays' own sanitizer settings, so that a sanitizer build passes them
# as tools/test.sh does: assimp's leaks suppressed by library
# (tests/lsan.supp), whose frame clang's ASan only records with the slow
# unwinder (no JIT runs here for it to deadlock in).
fuzz_replay_env = environment({
  'ASAN_OPTIONS': 'halt_on_error=1:detect_leaks=1:fast_unwind_on_malloc=0',
  'LSAN_OPTIONS': 'suppressions=' + meson.project_source_root() / 'tests/lsan.supp'
    + ':print_suppressions=0',
  'UBSAN_OPTIONS': 'halt_on_error=1:print_stacktrace=1',
})
fuzz_specs = []
fuzz_exes = []
foreach t : thaw_fuzz_targets
  corpus = meson.current_source_dir() / t[0]
  replay = executable('fuzz_' + t[0] + '_replay', [t[1], files('replay.c')],
    include_directories: [thaw_inc, fuzz_inc], dependencies: t[2])
  # A reproducer of a hang fails here by timing out.
  test('fuzz_' + t[0] + '_corpus', replay, args: [corpus], suite: 'unit', env: fuzz_replay_env,
    timeout: 120, workdir: meson.project_build_root())
  spec = t[0] + '=' + t[3].to_string()
  if thaw_fuzz
    exe = executable('fuzz_' + t[0], t[1], include_directories: [thaw_inc, fuzz_inc],
      dependencies: t[2], link_args: ['-fsanitize=fuzzer'])
    fuzz_exes += exe
    spec += '=' + exe.full_path()
  endif
  fuzz_specs += spec
endforeach

# Seconds per target in CI; THAW_FUZZ_SECONDS overrides it for a longer run.
# A plain 'meson test' leaves the fuzz suite out (it needs clang and takes
# minutes, and the mutation check's fast suite is every test that lists);
# tools/test.sh runs it: meson test --setup fuzz --suite fuzz.
fuzz_seconds = 45
add_test_setup('plain', exclude_suites: ['fuzz'], is_default: true)
add_test_setup('fuzz')
test('fuzz', python, args: [files('run_fuzz.py'), '--seconds', fuzz_seconds.to_string()] + fuzz_specs,
  depends: fuzz_exes, suite: 'fuzz', env: test_env, timeout: 1800,
  workdir: meson.project_build_root(), priority: 50)
