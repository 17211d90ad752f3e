/* plugin.h: the stable C ABI between augurd (the host) and a behavior-model plugin (.so). */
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
 *  - Feature vectors (ABI 1.1): a plugin whose feature_dimension D is not 0 takes D doubles per
 *    event through observe_features (a density model fed by a feature encoder such as
 *    "track_features"); its num_symbols is 0 and its scores carry AUGUR_PLUGIN_NO_SYMBOL.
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
#define AUGUR_PLUGIN_ABI_MINOR 1u

/* The name of the entry point, for dlsym. */
#define AUGUR_PLUGIN_ENTRY_POINT "augur_behavior_plugin"

/* The encoder string of plugins that consume raw track samples (observe_sample). */
#define AUGUR_PLUGIN_ENCODER_RAW "raw"

/* Return codes of the observe callbacks. */
#define AUGUR_PLUGIN_OK 0            /* an event was scored; *out is filled */
#define AUGUR_PLUGIN_NO_EVENT 1      /* observe_sample only: the sample completed no event */
#define AUGUR_PLUGIN_E_SYMBOL (-1)   /* symbol outside [0, num_symbols) */
#define AUGUR_PLUGIN_E_SAMPLE (-2)   /* sample or feature not finite, or time goes backwards */
#define AUGUR_PLUGIN_E_ARGUMENT (-3) /* a NULL pointer, too small a buffer, a wrong dimension */
#define AUGUR_PLUGIN_E_INTERNAL (-4) /* anything else (e.g. out of memory) */

/* The symbol of a score that has none (ABI 1.1): the events of observe_features. augurd
 * publishes it as 4294967295 (the estimate's "no symbol"), as for its own density models. */
#define AUGUR_PLUGIN_NO_SYMBOL (-1)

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
  int32_t symbol;            /* the event's symbol (raw plugins: their own bin in [0, M));
                                AUGUR_PLUGIN_NO_SYMBOL for a feature vector */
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

/* Optional (ABI 1.1) parameters of a continuous-density HMM over feature_dimension features,
 * so that the host can score the model itself, like a density model file (docs/model-format.md,
 * "Density models"): N states, each a mixture of K diagonal Gaussians over D features,
 *   b_j(o) = sum_k weights[j*K + k] * prod_d N(o_d; means[(j*K + k)*D + d],
 *                                              variances[(j*K + k)*D + d]).
 * All arrays are row-major and live as long as the library is loaded. */
typedef struct augur_plugin_density_hmm {
  uint32_t struct_size;       /* sizeof(augur_plugin_density_hmm) as the plugin was built */
  uint32_t num_states;        /* N */
  uint32_t num_components;    /* K >= 1, the same for every state */
  uint32_t num_dimensions;    /* D; must equal the descriptor's feature_dimension */
  const double* pi;           /* [N]        pi_i = P(q_1 = i) */
  const double* a;            /* [N * N]    a[i*N + j] = P(q_{t+1} = j | q_t = i) */
  const double* weights;      /* [N * K]    the mixture weights of each state, summing to 1 */
  const double* means;        /* [N * K * D] */
  const double* variances;    /* [N * K * D] each >= 1e-300 */
  uint32_t normalizer_length; /* entries in the normaliser arrays; 0 = host computes it */
  uint32_t reserved_u32;      /* zero */
  /* For t = 1..normalizer_length: bounds on log max_O p(O_1..t | model), the largest density of
   * a length-t feature sequence (may be positive; docs/density-normalizer.md). */
  const double* normalizer_log_lower;
  const double* normalizer_log_upper;
  const uint8_t* normalizer_exact;
  const void* reserved[4];
} augur_plugin_density_hmm;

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

  /* --- ABI 1.1: feature vectors. Taken from the front of ABI 1.0's reserved[16]: a 1.0 plugin
   *     has zeros here, which mean "absent". (A pointer comes first, so that a 1.0 source whose
   *     initializer ends in {NULL} still compiles.) --- */
  /* Adds one feature vector features[0..dimension). Writes *out (symbol =
   * AUGUR_PLUGIN_NO_SYMBOL) and, when next != NULL, the filtered state distribution
   * P(q_t = i | O_1..t) into next[0..num_states) (capacity >= num_states; there is no symbol
   * to predict). Returns AUGUR_PLUGIN_OK; AUGUR_PLUGIN_E_ARGUMENT for a NULL pointer, too small
   * a buffer or dimension != feature_dimension; AUGUR_PLUGIN_E_SAMPLE for a value that is not
   * finite (NaN, +-inf). On an error the session is unchanged.
   * Required when feature_dimension != 0. */
  int32_t (*observe_features)(augur_plugin_session* session, const double* features,
                              uint32_t dimension, augur_plugin_score* out, double* next,
                              uint32_t capacity);
  /* Optional (NULL when absent): the density HMM behind observe_features. */
  const augur_plugin_density_hmm* density_hmm;
  /* D, the length of the feature vectors observe_features takes; 0 for a plugin of symbols or
   * raw samples. When not 0, encoder is a feature encoder with D features ("track_features")
   * and num_symbols is 0. */
  uint32_t feature_dimension;
  uint32_t reserved_u32; /* zero */

  /* --- reserved: zero; later minor versions take fields from the front. 16 slots in ABI 1.0,
   *     of which 1.1 took the size of two uint32_t and two pointers. --- */
  const void* reserved[14 - 8 / sizeof(const void*)];
} augur_plugin_descriptor;

/* The smallest struct_size a host accepts for ABI 1.x: everything up to and including hmm. */
#define AUGUR_PLUGIN_DESCRIPTOR_MIN_SIZE_V1 \
  (offsetof(augur_plugin_descriptor, hmm) + sizeof(const augur_plugin_hmm*))

/* The size of an ABI 1.0 descriptor: ABI 1.1 took its fields from reserved[], so it is also
 * sizeof(augur_plugin_descriptor) in every 1.x. */
#define AUGUR_PLUGIN_DESCRIPTOR_SIZE_V1 \
  (AUGUR_PLUGIN_DESCRIPTOR_MIN_SIZE_V1 + 16 * sizeof(const void*))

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
