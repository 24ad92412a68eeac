# The thaw command; the executable itself is declared at the top level so
# that it lands in the build folder's root (build/thaw).
thaw_cli_src = files('main.c')
# `thaw bench thermal|water|trace` runs the stages' bench libraries, which are
# not part of the stages themselves.
thaw_cli_deps = [thaw_pipeline_dep, thaw_thermal_bench_dep, thaw_water_bench_dep,
  thaw_trace_bench_dep]
