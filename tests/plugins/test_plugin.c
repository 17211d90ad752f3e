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
 */
#include <math.h>
#include <stdlib.h>

#include "augur/plugin.h"

#ifndef TP_NAME
#define TP_NAME "test_plugin"
#endif
#ifndef TP_VERSION
#define TP_VERSION 1
#endif
#define STR2(x) #x
#define STR(x) STR2(x)

#ifdef TP_BAD_M
#define TP_M 5u
#else
#define TP_M 4u
#endif

struct augur_plugin_session {
  uint64_t length;
};

static augur_plugin_session* create_session(void) {
  return (augur_plugin_session*)calloc(1, sizeof(augur_plugin_session));
}

static void destroy_session(augur_plugin_session* s) {
  free(s);
}

static void reset(augur_plugin_session* s) {
  s->length = 0;
}

__attribute__((unused)) static int32_t observe_symbol(augur_plugin_session* s, int32_t symbol,
                                                      augur_plugin_score* out, double* next,
                                                      uint32_t capacity) {
  uint32_t k;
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

static const augur_plugin_descriptor kDescriptor = {
#ifdef TP_SMALL_STRUCT
    16u,
#else
    sizeof(augur_plugin_descriptor),
#endif
#ifdef TP_BAD_MAJOR
    AUGUR_PLUGIN_ABI_MAJOR + 1u,
#else
    AUGUR_PLUGIN_ABI_MAJOR,
#endif
    AUGUR_PLUGIN_ABI_MINOR,
    0u,
    TP_NAME,
    STR(TP_VERSION),
    "test plugin",
    "{\"name\": \"external\", \"channel\": \"test\", \"alphabet_size\": 4}",
    TP_M,
    0u,
    4.0,
    0.5,
    create_session,
    destroy_session,
    reset,
#ifdef TP_NULL_OBSERVE
    NULL,
#else
    observe_symbol,
#endif
    NULL,
    NULL,
    TP_HMM_PTR,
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
