/* trace_bench_main.c — the tracer benchmark as a program. */
#include "thaw/bench.h"

int main(int argc, char **argv)
{
	return thaw_bench_trace(argc - 1, argv + 1, stdout);
}
