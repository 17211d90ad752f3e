/* abi_1_0/augur/plugin.h: ABI 1.0's plugin.h, frozen as it was released, so that a test plugin
 * is built exactly as an old plugin was and must still load on the current host. */
#ifndef AUGUR_PLUGIN_H
#define AUGUR_PLUGIN_H

/*
 * A behavior plugin is a shared library that exports one C function,
 *
 *     const augur_plugin_descriptor* augur_behavior_plugin(void);
 *
 * returning a pointer to a descriptor with static storage duration (valid until dlclose).
 * See docs/plugin-abi.md for the rules, the versioning policy and a complete example.
 *
 * Rules (ABI 1.x):
 *  - Plain C: no C++ types, no exceptions cross the boundary (every callback must catch
 *    everything it throws). Only fixed-width integers, double, pointers and plain structs.
 *  - Whoever allocates memory frees it. The plugin allocates and frees its sessions
 *    (create_session / destroy_session); the host allocates every output buffer
 *    (augur_plugin_score, the next-symbol array) and the plugin only writes into them.
 *  - Strings are NUL-terminated UTF-8 with static storage duration.
 *  - Threading: the host calls one session from one thread at a time, but different sessions
 *    from different threads concurrently. create_session/destroy_session may be called from
 *    any thread. A plugin must not keep mutable global state without its own locking.
 *  - Sessions may outlive the file: the host keeps the library mapped until the last session
 *    has been destroyed.
 *  - Symbols are 0-based integers in [0, num_symbols). t counts events, not seconds.
 *
 * Versioning: abi_major changes only on an incompatible change; the host rejects a plugin
 * whose abi_major differs from its own. abi_minor grows when fields are appended at the end
 * (taken from the reserved space, which stays at the end); the host zero-fills its own copy
 * of the descriptor, copies min(struct_size, sizeof) bytes, and treats a zero/NULL new field
 * as "absent". So an old plugin runs on a new host, and a new plugin (same major) on an old one.
 */

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define AUGUR_PLUGIN_ABI_MAJOR 1u
#define AUGUR_PLUGIN_ABI_MINOR 0u

/* The name of the entry point, for dlsym. */
#define AUGUR_PLUGIN_ENTRY_POINT "augur_behavior_plugin"

/* The encoder string of plugins that consume raw track samples (observe_sample). */
#define AUGUR_PLUGIN_ENCODER_RAW "raw"

/* Return codes of the observe callbacks. */
#define AUGUR_PLUGIN_OK 0            /* an event was scored; *out is filled */
#define AUGUR_PLUGIN_NO_EVENT 1      /* observe_sample only: the sample completed no event */
#define AUGUR_PLUGIN_E_SYMBOL (-1)   /* symbol outside [0, num_symbols) */
#define AUGUR_PLUGIN_E_SAMPLE (-2)   /* sample not finite, or its time goes backwards */
#define AUGUR_PLUGIN_E_ARGUMENT (-3) /* a NULL pointer or too small a buffer */
#define AUGUR_PLUGIN_E_INTERNAL (-4) /* anything else (e.g. out of memory) */

/* Opaque per-agent scoring state, owned by the plugin. */
typedef struct augur_plugin_session augur_plugin_session;

/* One raw track sample: time in s, position in m, velocity in m/s (the tracks topic). */
typedef struct augur_track_sample {
  double t;
  double x;
  double y;
  double vx;
  double vy;
} augur_track_sample;

/* What a session says after one event. Allocated by the host, written by the plugin. */
typedef struct augur_plugin_score {
  double log_p;              /* log P(O_1..t | model); -INFINITY once impossible, never NaN */
  double likelihood;         /* the non-exclusive likelihood L(t) (docs/model-format.md) */
  double fraction;           /* t / T_i, not capped */
  uint64_t length;           /* t: events since creation or reset */
  int32_t symbol;            /* the event's symbol (raw plugins: their own bin in [0, M)) */
  uint32_t likelihood_exact; /* 1 when L used an exact normaliser, 0 when only bounded */
  double reserved[4];        /* zero; for future minor versions */
} augur_plugin_score;

/* Optional HMM parameters (a discrete HMM over the descriptor's num_symbols symbols), so the
 * host can score the model with its own recogniser. All arrays are row-major and live as
 * long as the library is loaded. */
typedef struct augur_plugin_hmm {
  uint32_t struct_size;       /* sizeof(augur_plugin_hmm) as the plugin was built */
  uint32_t num_states;        /* N */
  uint32_t num_symbols;       /* M; must equal the descriptor's num_symbols */
  uint32_t normalizer_length; /* entries in the normaliser arrays; 0 = host computes it */
  const double* pi;           /* [N]      pi_i = P(q_1 = i) */
  const double* a;            /* [N * N]  a[i*N + j] = P(q_{t+1} = j | q_t = i) */
  const double* b;            /* [N * M]  b[j*M + k] = P(O_t = k | q_t = j) */
  /* For t = 1..normalizer_length: bounds on log max_O P(O_1..t | model) (may all be NULL). */
  const double* normalizer_log_lower;
  const double* normalizer_log_upper;
  const uint8_t* normalizer_exact;
  const void* reserved[4];
} augur_plugin_hmm;

/* The descriptor. Fields are only ever appended (taken from reserved[]) within a major. */
typedef struct augur_plugin_descriptor {
  /* --- header: never moves --- */
  uint32_t struct_size; /* sizeof(augur_plugin_descriptor) as the plugin was built */
  uint32_t abi_major;   /* AUGUR_PLUGIN_ABI_MAJOR */
  uint32_t abi_minor;   /* AUGUR_PLUGIN_ABI_MINOR */
  uint32_t flags;       /* 0; reserved for future use */

  /* --- metadata --- */
  const char* name;        /* unique model name: 1-64 characters of [A-Za-z0-9_.-] */
  const char* version;     /* free form, e.g. "1.2.0" */
  const char* description; /* one line */
  /* The encoder spec as a JSON object (the model file's "encoder" section, e.g.
   * {"name":"heading_change","bin_width_deg":30}), or AUGUR_PLUGIN_ENCODER_RAW. */
  const char* encoder;
  uint32_t num_symbols;   /* M: the alphabet of observe_symbol and of the prediction */
  uint32_t num_states;    /* N, informational; 0 when the model has no discrete states */
  double expected_length; /* T_i, in events, > 0 */
  double threshold;       /* L at or above which the behavior is "occurring", in (0, 1] */

  /* --- functions (required unless marked optional) --- */
  /* A new session, or NULL on failure (e.g. out of memory). */
  augur_plugin_session* (*create_session)(void);
  /* Frees a session made by create_session. NULL is ignored. */
  void (*destroy_session)(augur_plugin_session* session);
  /* Forgets every observation. */
  void (*reset)(augur_plugin_session* session);
  /* Adds one symbol. Writes *out and, when next_symbol != NULL, the prediction
   * P(O_{t+1} = k | O_1..t) into next_symbol[0..num_symbols) (capacity >= num_symbols).
   * Returns AUGUR_PLUGIN_OK or an error code (the session is then unchanged).
   * Required unless encoder is AUGUR_PLUGIN_ENCODER_RAW. */
  int32_t (*observe_symbol)(augur_plugin_session* session, int32_t symbol, augur_plugin_score* out,
                            double* next_symbol, uint32_t capacity);
  /* Adds one raw track sample; the plugin does its own event detection. Returns
   * AUGUR_PLUGIN_OK (an event: *out and next_symbol written), AUGUR_PLUGIN_NO_EVENT, or an
   * error code. Required when encoder is AUGUR_PLUGIN_ENCODER_RAW, optional otherwise. */
  int32_t (*observe_sample)(augur_plugin_session* session, const augur_track_sample* sample,
                            augur_plugin_score* out, double* next_symbol, uint32_t capacity);
  /* Optional (NULL when absent): the prediction before any event (or after reset). Same
   * contract for next_symbol as observe_symbol. */
  int32_t (*predict)(const augur_plugin_session* session, double* next_symbol, uint32_t capacity);

  /* --- optional HMM parameters (NULL when absent) --- */
  const augur_plugin_hmm* hmm;

  /* --- reserved: zero; later minor versions append fields here --- */
  const void* reserved[16];
} augur_plugin_descriptor;

/* The smallest struct_size a host accepts for ABI 1.x: everything up to and including hmm. */
#define AUGUR_PLUGIN_DESCRIPTOR_MIN_SIZE_V1 \
  (offsetof(augur_plugin_descriptor, hmm) + sizeof(const augur_plugin_hmm*))

/* The entry point's type. A plugin defines it with AUGUR_PLUGIN_EXPORT. */
typedef const augur_plugin_descriptor* (*augur_plugin_entry_fn)(void);

#if defined(__GNUC__)
#define AUGUR_PLUGIN_EXPORT __attribute__((visibility("default")))
#else
#define AUGUR_PLUGIN_EXPORT
#endif

/* Declaration of the entry point each plugin defines:
 *   AUGUR_PLUGIN_EXPORT const augur_plugin_descriptor* augur_behavior_plugin(void) { ... } */
AUGUR_PLUGIN_EXPORT const augur_plugin_descriptor* augur_behavior_plugin(void);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* AUGUR_PLUGIN_H */
