/* test_plugin.c: a tiny plugin whose variants (compile definitions) are the good and bad .so test
 * cases. */
/*
 * TP_NAME, TP_VERSION (a positive integer) name the model. Its score is a signature of the
 * version: after t symbols log_p = -t * TP_VERSION exactly, so a test can tell which version
 * of the library computed a score. Defects: TP_BAD_MAJOR, TP_SMALL_STRUCT, TP_NULL_OBSERVE,
 * TP_NO_ENTRY, TP_BAD_DIMS (HMM with 5 symbols, descriptor says 4), TP_BAD_M (descriptor
 * says 5, the encoder emits 4), TP_WITH_HMM (a valid HMM attached), TP_GOOD_NORMALIZER and
 * TP_BAD_NORMALIZER (that HMM with a normaliser of its own for t = 1: the true
 * max_O P(O_1) = 0.475, or a claimed 0.9 that no sequence reaches).
 *
 * ABI 1.1 (feature vectors): TP_FEATURES is a plugin of 2-D feature vectors (a track_features
 * encoder, num_symbols 0) whose log_p after t vectors is -sum of 0.5 (f_0^2 + f_1^2) * TP_VERSION,
 * rejecting a wrong dimension (AUGUR_PLUGIN_E_ARGUMENT) and a value that is not finite
 * (AUGUR_PLUGIN_E_SAMPLE). TP_DENSITY adds a valid density HMM (one state, a standard normal in
 * two features); TP_DENSITY_GOOD_NORMALIZER / TP_DENSITY_BAD_NORMALIZER give it a normaliser
 * for t = 1 (the true log max_o b(o) = -log 2 pi, or a claimed 0 that no vector reaches).
 * Defects: TP_FEATURES_NULL_OBSERVE (feature_dimension but no observe_features),
 * TP_FEATURES_BAD_DIM (feature_dimension 3, the encoder measures 2), TP_FEATURES_WITH_M
 * (num_symbols 4), TP_FEATURES_WITH_HMM (a discrete HMM on a feature plugin),
 * TP_OBSERVE_FEATURES_ONLY (observe_features on a plugin of symbols, feature_dimension 0),
 * TP_DENSITY_BAD_DIMS (density HMM with D = 3), TP_DENSITY_BAD_WEIGHTS (weights summing to 0.5).
 * TP_ABI_1_0 changes nothing here: it is built against the frozen ABI 1.0 header
 * (tests/plugins/abi_1_0), as an old plugin was. TP_SLOW_US=N makes every observe_symbol take
 * N microseconds (a slow model that still works, for augurd's overload tests).
 */
#include <math.h>
#include <stdlib.h>
#ifdef TP_SLOW_US
#include <time.h>
#endif

#include "augur/plugin.h"

#ifndef TP_NAME
#define TP_NAME "test_plugin"
#endif
#ifndef TP_VERSION
#define TP_VERSION 1
#endif
#define STR2(x) #x
#define STR(x) STR2(x)

#if defined(TP_DENSITY_GOOD_NORMALIZER) || defined(TP_DENSITY_BAD_NORMALIZER) || \
    defined(TP_DENSITY_BAD_DIMS) || defined(TP_DENSITY_BAD_WEIGHTS)
#define TP_DENSITY
#endif
#if defined(TP_DENSITY) || defined(TP_FEATURES_NULL_OBSERVE) || defined(TP_FEATURES_BAD_DIM) || \
    defined(TP_FEATURES_WITH_M) || defined(TP_FEATURES_WITH_HMM)
#define TP_FEATURES
#endif
#ifdef TP_FEATURES_WITH_HMM
#define TP_WITH_HMM
#endif

#ifdef TP_BAD_M
#define TP_M 5u
#else
#define TP_M 4u
#endif

struct augur_plugin_session {
  uint64_t length;
  double log_p;
};

static augur_plugin_session* create_session(void) {
  return (augur_plugin_session*)calloc(1, sizeof(augur_plugin_session));
}

static void destroy_session(augur_plugin_session* s) {
  free(s);
}

static void reset(augur_plugin_session* s) {
  s->length = 0;
  s->log_p = 0.0;
}

__attribute__((unused)) static int32_t observe_symbol(augur_plugin_session* s, int32_t symbol,
                                                      augur_plugin_score* out, double* next,
                                                      uint32_t capacity) {
  uint32_t k;
#ifdef TP_SLOW_US
  const struct timespec pause = {0, (long)(TP_SLOW_US) * 1000L};
  nanosleep(&pause, NULL);
#endif
  if (symbol < 0 || symbol >= (int32_t)TP_M) return AUGUR_PLUGIN_E_SYMBOL;
  ++s->length;
  out->log_p = -(double)s->length * (double)TP_VERSION;
  out->likelihood = 1.0 / (double)TP_VERSION;
  out->fraction = (double)s->length / 4.0;
  out->length = s->length;
  out->symbol = symbol;
  out->likelihood_exact = 1;
  if (next != NULL) {
    for (k = 0; k < capacity && k < TP_M; ++k) next[k] = 1.0 / TP_M;
  }
  return AUGUR_PLUGIN_OK;
}

#if defined(TP_FEATURES) || defined(TP_OBSERVE_FEATURES_ONLY)
__attribute__((unused)) static int32_t observe_features(augur_plugin_session* s,
                                                        const double* features, uint32_t dimension,
                                                        augur_plugin_score* out, double* next,
                                                        uint32_t capacity) {
  (void)next;
  (void)capacity;
  if (s == NULL || features == NULL || out == NULL || dimension != 2u) {
    return AUGUR_PLUGIN_E_ARGUMENT;
  }
  if (!isfinite(features[0]) || !isfinite(features[1])) return AUGUR_PLUGIN_E_SAMPLE;
  ++s->length;
  s->log_p -= 0.5 * (features[0] * features[0] + features[1] * features[1]) * (double)TP_VERSION;
  out->log_p = s->log_p;
  out->likelihood = 1.0 / (double)TP_VERSION;
  out->fraction = (double)s->length / 4.0;
  out->length = s->length;
  out->symbol = AUGUR_PLUGIN_NO_SYMBOL;
  out->likelihood_exact = 1;
  return AUGUR_PLUGIN_OK;
}
#define TP_OBSERVE_FEATURES observe_features
#else
#define TP_OBSERVE_FEATURES NULL
#endif

#ifdef TP_DENSITY
#ifdef TP_DENSITY_BAD_DIMS
#define TP_DENSITY_D 3u
static const double kDensityMeans[3] = {0.0, 0.0, 0.0};
static const double kDensityVariances[3] = {1.0, 1.0, 1.0};
#else
#define TP_DENSITY_D 2u
static const double kDensityMeans[2] = {0.0, 0.0};
static const double kDensityVariances[2] = {1.0, 1.0};
#endif
static const double kDensityPi[1] = {1.0};
static const double kDensityA[1] = {1.0};
#ifdef TP_DENSITY_BAD_WEIGHTS
static const double kDensityWeights[1] = {0.5};
#else
static const double kDensityWeights[1] = {1.0};
#endif
#if defined(TP_DENSITY_GOOD_NORMALIZER) || defined(TP_DENSITY_BAD_NORMALIZER)
#ifdef TP_DENSITY_GOOD_NORMALIZER
static const double kDensityNormalizerLog[1] = {-1.8378770664093453}; /* -log 2 pi */
#else
static const double kDensityNormalizerLog[1] = {0.0}; /* a density of 1: above 1 / 2 pi */
#endif
static const uint8_t kDensityNormalizerExact[1] = {1};
#define TP_DENSITY_NORMALIZER \
  1u, 0u, kDensityNormalizerLog, kDensityNormalizerLog, kDensityNormalizerExact
#else
#define TP_DENSITY_NORMALIZER 0u, 0u, NULL, NULL, NULL
#endif
static const augur_plugin_density_hmm kDensityHmm = {sizeof(augur_plugin_density_hmm),
                                                     1u,
                                                     1u,
                                                     TP_DENSITY_D,
                                                     kDensityPi,
                                                     kDensityA,
                                                     kDensityWeights,
                                                     kDensityMeans,
                                                     kDensityVariances,
                                                     TP_DENSITY_NORMALIZER,
                                                     {NULL, NULL, NULL, NULL}};
#define TP_DENSITY_PTR (&kDensityHmm)
#else
#define TP_DENSITY_PTR NULL
#endif

#if defined(TP_GOOD_NORMALIZER) || defined(TP_BAD_NORMALIZER)
#define TP_WITH_HMM
#ifdef TP_GOOD_NORMALIZER
static const double kNormalizerLog[1] = {-0.7444404749474959}; /* log 0.475 */
#else
static const double kNormalizerLog[1] = {-0.10536051565782628}; /* log 0.9 */
#endif
static const uint8_t kNormalizerExact[1] = {1};
#endif

#if defined(TP_BAD_DIMS) || defined(TP_WITH_HMM)
#ifdef TP_BAD_DIMS
#define TP_HMM_M 5u
static const double kB[2 * 5] = {0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2};
#else
#define TP_HMM_M 4u
static const double kB[2 * 4] = {0.25, 0.25, 0.25, 0.25, 0.7, 0.1, 0.1, 0.1};
#endif
static const double kPi[2] = {0.5, 0.5};
static const double kA[4] = {0.9, 0.1, 0.2, 0.8};
#if defined(TP_GOOD_NORMALIZER) || defined(TP_BAD_NORMALIZER)
static const augur_plugin_hmm kHmm = {sizeof(augur_plugin_hmm), 2u, TP_HMM_M, 1u, kPi, kA, kB,
                                      kNormalizerLog, kNormalizerLog, kNormalizerExact,
                                      {NULL, NULL, NULL, NULL}};
#else
static const augur_plugin_hmm kHmm = {
    sizeof(augur_plugin_hmm), 2u, TP_HMM_M, 0u, kPi, kA, kB, NULL, NULL, NULL,
    {NULL, NULL, NULL, NULL}};
#endif
#define TP_HMM_PTR (&kHmm)
#else
#define TP_HMM_PTR NULL
#endif

#ifdef TP_FEATURES
#define TP_ENCODER "{\"name\": \"track_features\", \"features\": [\"turn_deg\", \"log_leg_ratio\"]}"
#ifdef TP_FEATURES_WITH_M
#define TP_DESCRIPTOR_M 4u
#else
#define TP_DESCRIPTOR_M 0u
#endif
#ifdef TP_FEATURES_BAD_DIM
#define TP_FEATURE_DIMENSION 3u
#else
#define TP_FEATURE_DIMENSION 2u
#endif
#else
#define TP_ENCODER "{\"name\": \"external\", \"channel\": \"test\", \"alphabet_size\": 4}"
#define TP_DESCRIPTOR_M TP_M
#define TP_FEATURE_DIMENSION 0u
#endif

static const augur_plugin_descriptor kDescriptor = {
#ifdef TP_SMALL_STRUCT
    16u,
#else
    sizeof(augur_plugin_descriptor),
#endif
#ifdef TP_BAD_MAJOR
    AUGUR_PLUGIN_ABI_MAJOR + 1u,
    0u, /* a plugin of ABI 2.0 */
#else
    AUGUR_PLUGIN_ABI_MAJOR,
    AUGUR_PLUGIN_ABI_MINOR,
#endif
    0u,
    TP_NAME,
    STR(TP_VERSION),
    "test plugin",
    TP_ENCODER,
    TP_DESCRIPTOR_M,
    0u,
    4.0,
    0.5,
    create_session,
    destroy_session,
    reset,
#if defined(TP_NULL_OBSERVE) || defined(TP_FEATURES)
    NULL,
#else
    observe_symbol,
#endif
    NULL,
    NULL,
    TP_HMM_PTR,
#ifndef TP_ABI_1_0
#ifdef TP_FEATURES_NULL_OBSERVE
    NULL,
#else
    TP_OBSERVE_FEATURES,
#endif
    TP_DENSITY_PTR,
    TP_FEATURE_DIMENSION,
    0u,
#endif
    {NULL}};

#ifdef TP_NO_ENTRY
AUGUR_PLUGIN_EXPORT const augur_plugin_descriptor* augur_behaviour_plugin_misspelt(void) {
  return &kDescriptor;
}
#else
AUGUR_PLUGIN_EXPORT const augur_plugin_descriptor* augur_behavior_plugin(void) {
  return &kDescriptor;
}
#endif
