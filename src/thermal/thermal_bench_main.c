/*
 * thermal_bench_main.c — `thaw bench thermal` as a program of its own, for
 * `meson test --benchmark thermal_bench` and for use before the CLI has it.
 */
#include "thaw/bench.h"

int main(int argc, char **argv)
{
	return thaw_bench_thermal(argc, argv, stdout);
}
