/*
 * Runs a fuzz entry over files without libFuzzer, so that every build
 * (gcc, the sanitizer build) replays the seed corpus and every reproducer
 * kept in it:
 *
 *   fuzz_<name>_replay FILE|DIR...
 *
 * Each file (each regular file of a folder, in name order) is read whole
 * and passed to LLVMFuzzerTestOneInput once.  A crash, a sanitizer report
 * or a broken promise (fuzz_check.h) fails the test; so does finding no
 * input at all.
 */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int run_file(const char *path)
{
	FILE *f = fopen(path, "rb");
	if (!f) {
		perror(path);
		return -1;
	}
	size_t cap = 4096, n = 0;
	uint8_t *buf = malloc(cap);
	for (size_t got; buf && (got = fread(buf + n, 1, cap - n, f)) > 0;) {
		n += got;
		if (n == cap) {
			uint8_t *bigger = realloc(buf, cap *= 2);
			if (!bigger)
				free(buf);
			buf = bigger;
		}
	}
	int bad = ferror(f) || !buf;
	fclose(f);
	if (bad) {
		fprintf(stderr, "%s: cannot read\n", path);
		free(buf);
		return -1;
	}
	/* An exact-size copy, so that ASan sees any read past the input. */
	uint8_t *exact = malloc(n ? n : 1);
	if (!exact) {
		free(buf);
		return -1;
	}
	memcpy(exact, buf, n);
	free(buf);
	LLVMFuzzerTestOneInput(exact, n);
	free(exact);
	return 1;
}

static int by_name(const void *a, const void *b)
{
	return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Number of inputs run from path, or -1. */
static int run_path(const char *path)
{
	struct stat st;
	if (stat(path, &st) != 0) {
		perror(path);
		return -1;
	}
	if (!S_ISDIR(st.st_mode))
		return run_file(path);
	DIR *d = opendir(path);
	if (!d) {
		perror(path);
		return -1;
	}
	char **names = NULL;
	size_t count = 0, cap = 0;
	int ok = 1;
	for (struct dirent *e; (e = readdir(d));) {
		if (e->d_name[0] == '.')
			continue;
		if (count == cap) {
			char **more = realloc(names, sizeof(*names) * (cap = cap ? 2 * cap : 64));
			if (!more) {
				ok = 0;
				break;
			}
			names = more;
		}
		size_t len = strlen(path) + strlen(e->d_name) + 2;
		if (!(names[count] = malloc(len))) {
			ok = 0;
			break;
		}
		snprintf(names[count++], len, "%s/%s", path, e->d_name);
	}
	closedir(d);
	if (names)
		qsort(names, count, sizeof(*names), by_name);
	int total = 0;
	for (size_t i = 0; i < count; i++) {
		if (ok && stat(names[i], &st) == 0 && S_ISREG(st.st_mode)) {
			int r = run_file(names[i]);
			if (r < 0)
				ok = 0;
			else
				total += r;
		}
		free(names[i]);
	}
	free(names);
	return ok ? total : -1;
}

int main(int argc, char **argv)
{
	int total = 0;
	for (int i = 1; i < argc; i++) {
		int r = run_path(argv[i]);
		if (r < 0)
			return 1;
		total += r;
	}
	printf("%d inputs, none crashed\n", total);
	if (!total) {
		fprintf(stderr, "no input found\n");
		return 1;
	}
	return 0;
}
