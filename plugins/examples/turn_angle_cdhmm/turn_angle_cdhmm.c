/* turn_angle_cdhmm.c: example plugin: a continuous-density HMM over turn angles, fed raw track
 * samples. */
/*
 * The paper (Han & Veloso) quantises the turn angle into discrete symbols and names continuous
 * densities as future work. This plugin does that: each state emits the signed turn angle θ
 * (degrees, counter-clockwise positive) from a Gaussian N(μ_j, σ_j²), so a 80° or a 100° corner
 * is "a bit off" rather than "another symbol". It consumes raw track samples (t, x, y, vx, vy)
 * and does its own event detection: the heading atan2(vy, vx) must settle (stay within
 * SETTLE_TOLERANCE_DEG for SETTLE_TIME s) at a new value at least MIN_TURN_DEG away from the
 * last settled heading; the difference is one event θ.
 *
 * Scoring is the scaled forward recursion (Rabiner 1989, eqs. 19-20, section V.A) with
 * b_j(θ) a density, so log_p is a log *density* of the turn angles (per degree^t).
 * L(t) = p(θ_1..t) / max p(θ'_1..t) · min(t, T)/T uses an admissible upper bound of the maximum
 * (g_r(s) = Σ_j a_sj · max_θ b_j(θ) · g_{r-1}(j)), so L is a lower bound: likelihood_exact = 0.
 * The prediction is over 12 bins of 30° (bin k centred on 30k°, k = 0..11, like the
 * heading_change encoder's symbols), integrating each state's Gaussian over the bin.
 *
 * The behavior modelled here: the paper's square driven counter-clockwise (four +90° corners).
 */
#include <math.h>
#include <stdlib.h>

#include "augur/plugin.h"

/* The model's name; tests build a twin under another name (tests/plugins/CMakeLists.txt). */
#ifndef CDHMM_MODEL_NAME
#define CDHMM_MODEL_NAME "square_cdhmm"
#endif
#define N_STATES 2
#define N_BINS 12
#define BIN_WIDTH_DEG 30.0
#define MIN_SPEED 0.08           /* m/s; slower samples carry no heading */
#define MIN_TURN_DEG 30.0        /* settled turns smaller than this are wobble, not events */
#define SETTLE_TIME 0.5          /* s */
#define SETTLE_TOLERANCE_DEG 8.0 /* deg */
#define EXPECTED_LENGTH 4.0      /* T: a square has four corners */
#define HORIZON 64               /* the normaliser bound is tabulated up to here, then held */

static const double kPi[N_STATES] = {0.9, 0.1};
/* state 0: a corner of the square (+90°); state 1: a detour (any small turn). */
static const double kA[N_STATES][N_STATES] = {{0.85, 0.15}, {0.7, 0.3}};
static const double kMean[N_STATES] = {90.0, 0.0};
static const double kSigma[N_STATES] = {10.0, 60.0};

static const double kPiConst = 3.14159265358979323846;

struct augur_plugin_session {
  /* event detection */
  int has_time;
  double last_t;
  int has_reference;
  double reference_heading; /* deg */
  int has_candidate;
  double candidate_heading; /* deg */
  double candidate_since;   /* s */
  /* forward recursion */
  double alpha[N_STATES];
  uint64_t length;
  int impossible;
  double log_p;
};

static double wrap_deg(double a) {
  while (a > 180.0) a -= 360.0;
  while (a <= -180.0) a += 360.0;
  return a;
}

static double log_density(int j, double theta) {
  const double z = (theta - kMean[j]) / kSigma[j];
  return -0.5 * z * z - log(kSigma[j] * sqrt(2.0 * kPiConst));
}

/* log of the admissible upper bound on max_θ p(θ_1..t), t = 1..HORIZON (filled once). */
static double g_log_bound[HORIZON];
static int g_bound_ready = 0;

static void compute_bound(double* out) {
  double g[N_STATES], next[N_STATES], peak[N_STATES];
  int r, s, j;
  for (j = 0; j < N_STATES; ++j) {
    peak[j] = 1.0 / (kSigma[j] * sqrt(2.0 * kPiConst));
    g[j] = 1.0;
  }
  /* bound_t = Σ_i π_i peak_i g_{t-1}(i); g_r(s) = Σ_j a_sj peak_j g_{r-1}(j). */
  for (r = 0; r < HORIZON; ++r) {
    double bound = 0.0;
    for (s = 0; s < N_STATES; ++s) bound += kPi[s] * peak[s] * g[s];
    out[r] = log(bound);
    for (s = 0; s < N_STATES; ++s) {
      double sum = 0.0;
      for (j = 0; j < N_STATES; ++j) sum += kA[s][j] * peak[j] * g[j];
      next[s] = sum;
    }
    for (s = 0; s < N_STATES; ++s) g[s] = next[s];
  }
}

static void session_reset(augur_plugin_session* s) {
  int j;
  s->has_time = 0;
  s->last_t = 0.0;
  s->has_reference = 0;
  s->reference_heading = 0.0;
  s->has_candidate = 0;
  s->candidate_heading = 0.0;
  s->candidate_since = 0.0;
  for (j = 0; j < N_STATES; ++j) s->alpha[j] = kPi[j];
  s->length = 0;
  s->impossible = 0;
  s->log_p = 0.0;
}

/* P(next bin = k | θ_1..t), integrating each state's Gaussian over the 30° bin (wrapped). */
static void predict(const augur_plugin_session* s, double* next) {
  double state[N_STATES];
  double total = 0.0;
  int i, j, k, w;
  for (j = 0; j < N_STATES; ++j) {
    double sum = 0.0;
    if (s->length == 0) {
      state[j] = s->alpha[j];
      continue;
    }
    for (i = 0; i < N_STATES; ++i) sum += s->alpha[i] * kA[i][j];
    state[j] = sum;
  }
  for (k = 0; k < N_BINS; ++k) {
    const double centre = wrap_deg(k * BIN_WIDTH_DEG);
    double p = 0.0;
    for (j = 0; j < N_STATES; ++j) {
      double mass = 0.0;
      for (w = -1; w <= 1; ++w) { /* the bin and its images one turn away */
        const double lo =
            (centre - 0.5 * BIN_WIDTH_DEG + 360.0 * w - kMean[j]) / (kSigma[j] * sqrt(2.0));
        const double hi =
            (centre + 0.5 * BIN_WIDTH_DEG + 360.0 * w - kMean[j]) / (kSigma[j] * sqrt(2.0));
        mass += 0.5 * (erf(hi) - erf(lo));
      }
      p += state[j] * mass;
    }
    next[k] = p;
    total += p;
  }
  for (k = 0; k < N_BINS; ++k) next[k] = (s->impossible || !(total > 0.0)) ? 0.0 : next[k] / total;
}

/* One event with turn angle θ (deg): the scaled forward step. */
static void score_event(augur_plugin_session* s, double theta, augur_plugin_score* out) {
  double scratch[N_STATES];
  double scale = 0.0;
  int i, j;
  ++s->length;
  if (!s->impossible) {
    for (j = 0; j < N_STATES; ++j) {
      double prior = 0.0;
      if (s->length == 1) {
        prior = kPi[j];
      } else {
        for (i = 0; i < N_STATES; ++i) prior += s->alpha[i] * kA[i][j];
      }
      scratch[j] = prior * exp(log_density(j, theta));
      scale += scratch[j];
    }
    if (scale > 0.0) {
      for (j = 0; j < N_STATES; ++j) s->alpha[j] = scratch[j] / scale;
      s->log_p += log(scale);
    } else {
      s->impossible = 1;
      for (j = 0; j < N_STATES; ++j) s->alpha[j] = 0.0;
    }
  }
  out->log_p = s->impossible ? -INFINITY : s->log_p;
  out->length = s->length;
  out->fraction = (double)s->length / EXPECTED_LENGTH;
  out->likelihood_exact = 0;
  out->symbol = (int32_t)(((long)lround(theta / BIN_WIDTH_DEG) % N_BINS + N_BINS) % N_BINS);
  if (s->impossible) {
    out->likelihood = 0.0;
  } else {
    const uint64_t k = s->length < HORIZON ? s->length : HORIZON;
    const double t = (double)s->length;
    const double fraction = (t < EXPECTED_LENGTH ? t : EXPECTED_LENGTH) / EXPECTED_LENGTH;
    const double value = exp(s->log_p - g_log_bound[k - 1]) * fraction;
    out->likelihood = value < 1.0 ? value : 1.0;
  }
}

static augur_plugin_session* create_session(void) {
  augur_plugin_session* s = (augur_plugin_session*)malloc(sizeof *s);
  if (s != NULL) session_reset(s);
  return s;
}

static void destroy_session(augur_plugin_session* s) {
  free(s);
}

static void reset(augur_plugin_session* s) {
  session_reset(s);
}

static int32_t observe_sample(augur_plugin_session* s, const augur_track_sample* in,
                              augur_plugin_score* out, double* next, uint32_t capacity) {
  double heading;
  if (s == NULL || in == NULL || out == NULL || (next != NULL && capacity < N_BINS))
    return AUGUR_PLUGIN_E_ARGUMENT;
  if (!isfinite(in->t) || !isfinite(in->x) || !isfinite(in->y) || !isfinite(in->vx) ||
      !isfinite(in->vy) || (s->has_time && in->t < s->last_t)) {
    return AUGUR_PLUGIN_E_SAMPLE;
  }
  s->has_time = 1;
  s->last_t = in->t;
  if (sqrt(in->vx * in->vx + in->vy * in->vy) < MIN_SPEED) return AUGUR_PLUGIN_NO_EVENT;
  heading = atan2(in->vy, in->vx) * 180.0 / kPiConst;
  if (!s->has_candidate || fabs(wrap_deg(heading - s->candidate_heading)) > SETTLE_TOLERANCE_DEG) {
    s->has_candidate = 1; /* the heading moved: start settling again from here */
    s->candidate_heading = heading;
    s->candidate_since = in->t;
    return AUGUR_PLUGIN_NO_EVENT;
  }
  if (in->t - s->candidate_since < SETTLE_TIME) return AUGUR_PLUGIN_NO_EVENT;
  if (!s->has_reference) { /* the first settled heading is the reference, not an event */
    s->has_reference = 1;
    s->reference_heading = s->candidate_heading;
    return AUGUR_PLUGIN_NO_EVENT;
  }
  {
    const double turn = wrap_deg(s->candidate_heading - s->reference_heading);
    if (fabs(turn) < MIN_TURN_DEG) return AUGUR_PLUGIN_NO_EVENT;
    s->reference_heading = s->candidate_heading;
    score_event(s, turn, out);
  }
  if (next != NULL) predict(s, next);
  return AUGUR_PLUGIN_OK;
}

static int32_t predict_first(const augur_plugin_session* s, double* next, uint32_t capacity) {
  if (s == NULL || next == NULL || capacity < N_BINS) return AUGUR_PLUGIN_E_ARGUMENT;
  predict(s, next);
  return AUGUR_PLUGIN_OK;
}

static const augur_plugin_descriptor kDescriptor = {
    sizeof(augur_plugin_descriptor),
    AUGUR_PLUGIN_ABI_MAJOR,
    AUGUR_PLUGIN_ABI_MINOR,
    0u,
    CDHMM_MODEL_NAME,
    "1.0.0",
    "Counter-clockwise square as a continuous-density HMM over turn angles (raw track samples)",
    AUGUR_PLUGIN_ENCODER_RAW,
    N_BINS,
    N_STATES,
    EXPECTED_LENGTH,
    0.3,
    create_session,
    destroy_session,
    reset,
    NULL,
    observe_sample,
    predict_first,
    NULL,
    NULL, /* ABI 1.1: observe_features, density_hmm, feature_dimension: no feature vectors */
    NULL,
    0u,
    0u,
    {NULL}};

AUGUR_PLUGIN_EXPORT const augur_plugin_descriptor* augur_behavior_plugin(void) {
  /* The host calls the entry point once, from one thread, right after dlopen. */
  if (!g_bound_ready) {
    compute_bound(g_log_bound);
    g_bound_ready = 1;
  }
  return &kDescriptor;
}
