/* third_party.c: the smallest useful plugin: a uniform model over 4 external symbols. */
#include <augur/plugin.h>
#include <math.h>
#include <stdlib.h>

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

static int32_t observe_symbol(augur_plugin_session* s, int32_t symbol, augur_plugin_score* out,
                              double* next, uint32_t capacity) {
  uint32_t k;
  if (symbol < 0 || symbol >= 4) return AUGUR_PLUGIN_E_SYMBOL;
  ++s->length;
  out->log_p = (double)s->length * log(0.25);
  out->likelihood =
      s->length < 4 ? (double)s->length / 4.0 : 1.0; /* every sequence is a most likely one */
  out->fraction = (double)s->length / 4.0;
  out->length = s->length;
  out->symbol = symbol;
  out->likelihood_exact = 1;
  for (k = 0; next != NULL && k < capacity && k < 4; ++k) next[k] = 0.25;
  return AUGUR_PLUGIN_OK;
}

static const augur_plugin_descriptor kDescriptor = {
    sizeof(augur_plugin_descriptor),
    AUGUR_PLUGIN_ABI_MAJOR,
    AUGUR_PLUGIN_ABI_MINOR,
    0u,
    "third_party",
    "0.1",
    "uniform over four symbols",
    "{\"name\": \"external\", \"channel\": \"gestures\", \"alphabet_size\": 4}",
    4u,
    1u,
    4.0,
    0.5,
    create_session,
    destroy_session,
    reset,
    observe_symbol,
    NULL,
    NULL,
    NULL,
    {NULL}};

AUGUR_PLUGIN_EXPORT const augur_plugin_descriptor* augur_behavior_plugin(void) {
  return &kDescriptor;
}
