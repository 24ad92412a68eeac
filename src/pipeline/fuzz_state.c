/*
 * Fuzz entry for the state-file reader, thaw_state_read_mem
 * (tests/fuzz/meson.build builds it into a libFuzzer binary with clang and
 * into a corpus replay everywhere; docs/reliability.md, "Fuzzing"):
 *
 *   CC=clang meson setup /tmp/build-fuzz -Dfuzz=true \
 *       -Db_sanitize=address,undefined -Db_lundef=false
 *   meson compile -C /tmp/build-fuzz fuzz_state
 *   /tmp/build-fuzz/tests/fuzz/fuzz_state -max_len=65536 \
 *       -dict=tests/fuzz/state.dict CORPUS tests/fuzz/state
 *
 * A state file carries two CRC-32s and this build's layout hash, so a
 * mutated file is nearly always refused at the header: the section
 * readers, whose bounds checks are what stands between a file and an
 * allocation, would hardly be reached.  So the first byte of an input
 * names a mode and the rest is the file:
 *
 *   mode % 4 == 0  the file as it is (the checksums and the layout guard);
 *   mode % 4 == 1  repaired after mutation: this build's layout hash, the
 *                  payload size set to what the file holds, both CRC-32s
 *                  worked out again, then read with the checks on, so
 *                  every mutation of a section body reaches its reader;
 *   mode % 4 == 2  repaired as 1 but for the payload size: its checks
 *                  against the file's length are exercised past the CRC;
 *   mode % 4 == 3  read with THAW_STATE_NO_CHECKSUM, the bytes untouched.
 *
 * A failure must be one line naming the file; a state that is read must
 * hold what the reader promises (state.h): counts within their bytes,
 * alive flags 0 or 1 counting alive_count, neighbours in range, every
 * float finite, the water grid sorted within its slots.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_check.h"
#include "thaw/state.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static const char name[] = "fuzz.thaw";

/* CRC-32 (IEEE 802.3), worked out here on its own so that a repaired file
 * does not depend on the reader's table. */
static uint32_t crc32_bytes(const uint8_t *p, size_t n)
{
	uint32_t c = 0xffffffffu;
	for (size_t i = 0; i < n; i++) {
		c ^= p[i];
		for (int k = 0; k < 8; k++)
			c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
	}
	return c ^ 0xffffffffu;
}

static void put32(uint8_t *p, uint32_t v)
{
	for (int i = 0; i < 4; i++)
		p[i] = (uint8_t)(v >> 8 * i);
}

static void put64(uint8_t *p, uint64_t v)
{
	put32(p, (uint32_t)v);
	put32(p + 4, (uint32_t)(v >> 32));
}

static uint64_t get64(const uint8_t *p)
{
	uint64_t v = 0;
	for (int i = 7; i >= 0; i--)
		v = v << 8 | p[i];
	return v;
}

/* Mode 1 and 2's repair of f (n bytes, a copy). */
static void repair(uint8_t *f, size_t n, int fix_size)
{
	if (n < THAW_STATE_HEADER)
		return;
	put64(f + 16, thaw_state_layout_hash());
	if (fix_size)
		put64(f + 40, n - THAW_STATE_HEADER);
	uint64_t claim = get64(f + 40);
	size_t body = n - THAW_STATE_HEADER;
	put32(f + 48, crc32_bytes(f + THAW_STATE_HEADER, claim < body ? (size_t)claim : body));
	put32(f + 60, crc32_bytes(f, 60));
}

static int all_finite(const float *v, size_t n)
{
	for (size_t i = 0; i < n; i++)
		if (!isfinite(v[i]))
			return 0;
	return 1;
}

static void check_state(const struct thaw_state *st, size_t size)
{
	struct thaw_error none = {0};
	const struct thaw_thermal_state *ice = &st->ice;
	size_t n = ice->count;
	/* every element came out of the file: 37 bytes an ice particle */
	if (n > size / 37 + 1 || !ice->temperature || !ice->alive || !ice->nbr)
		fuzz_fail("an ice section larger than its file", &none);
	uint64_t cells = 1, alive = 0;
	for (int a = 0; a < 3; a++) {
		if (ice->dims[a] < 1)
			fuzz_fail("a lattice of no cell", &none);
		cells *= (uint64_t)ice->dims[a];
	}
	if (n > cells || !(ice->h > 0.0f) || !isfinite(ice->h))
		fuzz_fail("an ice section its lattice cannot hold", &none);
	for (size_t i = 0; i < n; i++) {
		if (ice->alive[i] > 1)
			fuzz_fail("an alive flag neither 0 nor 1", &none);
		alive += ice->alive[i];
	}
	if (alive != ice->alive_count)
		fuzz_fail("alive_count is not the flags' count", &none);
	for (size_t i = 0; i < 6 * n; i++)
		if (ice->nbr[i] < -1 || ice->nbr[i] >= (int64_t)n)
			fuzz_fail("a neighbour out of range", &none);
	if (!all_finite(ice->temperature, n) || !all_finite(ice->latent, n) ||
	    !all_finite(ice->water, n))
		fuzz_fail("an ice value not finite", &none);
	if (!st->has_water)
		return;
	const struct thaw_water_state *w = &st->water;
	size_t m = w->count;
	if (m > w->capacity || m > size / 32 + 1 || w->cell_slots < 3 ||
	    w->cell_slots > size / 4 + 1 || (w->ice_count && w->ice_count != ice->count))
		fuzz_fail("a water section its file cannot hold", &none);
	if (!all_finite(w->pos, 3 * m) || !all_finite(w->vel, 3 * m) ||
	    !all_finite(w->ice_carry, w->ice_count))
		fuzz_fail("a water value not finite", &none);
	for (size_t c = 1; c < w->cell_slots; c++)
		if (w->cell_start[c] < w->cell_start[c - 1])
			fuzz_fail("a grid that is not sorted", &none);
	if (w->cell_start[w->cell_slots - 1] > w->capacity)
		fuzz_fail("a grid past its slots", &none);
	if (w->solver && (!w->pi || !w->pi_v || !all_finite(w->pi, m) || !all_finite(w->pi_v, m)))
		fuzz_fail("DFSPH warm starts missing or not finite", &none);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	unsigned mode = size ? data[0] % 4u : 0u;
	if (size) {
		data++;
		size--;
	}
	/* an exact-size copy, so that ASan sees any read past the file */
	uint8_t *f = malloc(size ? size : 1);
	if (!f)
		return 0;
	memcpy(f, data, size);
	if (mode == 1 || mode == 2)
		repair(f, size, mode == 1);
	struct thaw_state *st = NULL;
	struct thaw_error err = {0};
	enum thaw_status s = thaw_state_read_mem(f, size, name,
						 mode == 3 ? THAW_STATE_NO_CHECKSUM : 0, &st, &err);
	fuzz_check_error(s, &err);
	/* THAW_FUZZ_STATE_LOG=1: each input's outcome on stderr, to see what
	 * a corpus reaches (fuzz_state_replay DIR 2>&1 | sort | uniq -c). */
	static int log = -1;
	if (log < 0)
		log = getenv("THAW_FUZZ_STATE_LOG") != NULL;
	if (log) {
		char line[2048];
		if (s)
			thaw_error_format(&err, line, sizeof(line));
		fprintf(stderr, "mode %u: %s\n", mode, s ? line : "read");
	}
	if (s == THAW_OK)
		check_state(st, size);
	else if (st)
		fuzz_fail("a state returned with an error", &err);
	else if (s != THAW_ERR_NOMEM && strcmp(err.file, name) != 0)
		fuzz_fail("a state error does not name the file", &err);
	thaw_state_free(st);
	free(f);
	return 0;
}
