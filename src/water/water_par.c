/*
 * water_par.c — the C twin's per-particle passes on every core.  Each
 * element of a pass (one particle's density, force, Jacobi update) reads
 * what the passes before it wrote and writes only its own slots, so who
 * computes it does not matter: the results are the same bits on one thread
 * or many, and the same as the CL path's.  The reductions stay in the
 * caller, in index order.
 *
 * One pool per process, started on first use: the calling thread and
 * (cores - 1) workers take chunks of WATER_PAR_CHUNK elements from an
 * atomic counter, so a worker the loaded machine does not schedule in time
 * only leaves its chunks to the others.  A pass of fewer than
 * WATER_PAR_MIN elements, or one asked for while another thread holds the
 * pool, runs on the calling thread alone.  THAW_WATER_THREADS=n caps the
 * threads (1: none).
 */
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <unistd.h>

#include "water_priv.h"

#define WATER_PAR_MAX_THREADS 16
#define WATER_PAR_CHUNK	      128u
#define WATER_PAR_MIN	      1024u

static struct {
	pthread_once_t once;
	pthread_mutex_t use;  /* held by the caller of a parallel pass */
	pthread_mutex_t lock; /* the job below */
	pthread_cond_t wake, idle;
	int threads;	   /* including the caller */
	unsigned long gen; /* one per pass */
	int active;	   /* workers inside the current pass */
	water_par_fn fn;
	void *ctx;
	uint32_t n;
	atomic_uint next; /* the next chunk */
} pool = {.once = PTHREAD_ONCE_INIT,
	  .use = PTHREAD_MUTEX_INITIALIZER,
	  .lock = PTHREAD_MUTEX_INITIALIZER,
	  .wake = PTHREAD_COND_INITIALIZER,
	  .idle = PTHREAD_COND_INITIALIZER};

static void run_chunks(water_par_fn fn, void *ctx, uint32_t n)
{
	uint32_t chunks = (n + WATER_PAR_CHUNK - 1) / WATER_PAR_CHUNK;
	for (uint32_t c; (c = atomic_fetch_add(&pool.next, 1u)) < chunks;) {
		uint32_t end = (c + 1) * WATER_PAR_CHUNK;
		fn(ctx, c * WATER_PAR_CHUNK, end < n ? end : n);
	}
}

static void *worker(void *arg)
{
	(void)arg;
	unsigned long seen = 0;
	pthread_mutex_lock(&pool.lock);
	for (;;) {
		while (pool.gen == seen)
			pthread_cond_wait(&pool.wake, &pool.lock);
		seen = pool.gen;
		water_par_fn fn = pool.fn;
		void *ctx = pool.ctx;
		uint32_t n = pool.n;
		pool.active++;
		pthread_mutex_unlock(&pool.lock);
		run_chunks(fn, ctx, n);
		pthread_mutex_lock(&pool.lock);
		if (--pool.active == 0)
			pthread_cond_signal(&pool.idle);
	}
	return NULL;
}

static void start(void)
{
	long cpus = sysconf(_SC_NPROCESSORS_ONLN);
	int t = cpus > 0 ? (int)cpus : 1;
	const char *env = getenv("THAW_WATER_THREADS");
	if (env && atoi(env) > 0 && atoi(env) < t)
		t = atoi(env);
	if (t > WATER_PAR_MAX_THREADS)
		t = WATER_PAR_MAX_THREADS;
	atomic_init(&pool.next, 0u);
	pool.threads = 1;
	pthread_attr_t attr;
	if (pthread_attr_init(&attr))
		return;
	pthread_attr_setdetachstate(&attr, PTHREAD_CREATE_DETACHED);
	for (int i = 1; i < t; i++) {
		pthread_t id;
		if (pthread_create(&id, &attr, worker, NULL))
			break;
		pool.threads++;
	}
	pthread_attr_destroy(&attr);
}

void water_par(uint32_t n, water_par_fn fn, void *ctx)
{
	if (n < WATER_PAR_MIN) {
		fn(ctx, 0, n);
		return;
	}
	pthread_once(&pool.once, start);
	if (pool.threads < 2 || pthread_mutex_trylock(&pool.use)) {
		fn(ctx, 0, n);
		return;
	}
	pthread_mutex_lock(&pool.lock);
	/* a worker that woke late for the last pass may still hold its job */
	while (pool.active)
		pthread_cond_wait(&pool.idle, &pool.lock);
	pool.fn = fn;
	pool.ctx = ctx;
	pool.n = n;
	atomic_store(&pool.next, 0u);
	pool.gen++;
	pthread_cond_broadcast(&pool.wake);
	pthread_mutex_unlock(&pool.lock);
	run_chunks(fn, ctx, n);
	/* every chunk is taken; wait for the workers still in one */
	pthread_mutex_lock(&pool.lock);
	while (pool.active)
		pthread_cond_wait(&pool.idle, &pool.lock);
	pthread_mutex_unlock(&pool.lock);
	pthread_mutex_unlock(&pool.use);
}
