/* water_bench_main.c — the water benchmark as a program. */
#include "thaw/bench.h"

int main(int argc, char **argv)
{
	return thaw_bench_water(argc - 1, argv + 1, stdout);
}
