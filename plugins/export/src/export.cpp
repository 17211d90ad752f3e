// export.cpp: the C code generator behind `augur export-plugin`.
#include "augur/plugin_export/export.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "augur/core/error.hpp"

namespace augur::plugin_export {
namespace {

/// A double as a C literal that reads back bit-identically.
std::string c_double(double v) {
  if (std::isnan(v)) return "NAN";
  if (std::isinf(v)) return v < 0 ? "(-INFINITY)" : "INFINITY";
  char text[64];
  std::snprintf(text, sizeof text, "%.17g", v);
  std::string s = text;
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

/// A C string literal with every byte outside printable ASCII escaped.
std::string c_string(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c >= 0x20 && c < 0x7f && c != '?') {  // '?' avoids trigraphs
      out += static_cast<char>(c);
    } else {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\%03o", c);
      out += esc;
    }
  }
  return out + "\"";
}

std::string c_identifier(const std::string& name) {
  std::string id;
  for (char c : name) id += (std::isalnum(static_cast<unsigned char>(c)) != 0) ? c : '_';
  return id;
}

template <typename F>
std::string table(std::size_t count, F value, std::size_t per_line = 4) {
  std::ostringstream out;
  for (std::size_t k = 0; k < count; ++k) {
    out << (k % per_line == 0 ? "\n    " : " ") << value(k) << (k + 1 < count ? "," : "");
  }
  return out.str();
}

// The body is independent of the model; the tables and metadata come before it. Every loop
// mirrors core/src/forward_step.hpp, core/src/forward_filter.cpp (ForwardFilter,
// detail::ScaleAccumulator) and core/src/recognizer.cpp (nonexclusive_likelihood) operation
// for operation: keep them in step (plugins_export_test checks bit equality).
constexpr const char* kBody = R"C(
/* ---- scoring: the arithmetic of augur::ForwardFilter, operation for operation ---- */

#define LOG_EVERY 16            /* detail::ScaleAccumulator::kLogEvery */
#define FLUSH_BELOW 1e-150      /* detail::ScaleAccumulator::kFlushBelow */

struct augur_plugin_session {
  double alpha[N_STATES];
  double scratch[N_STATES];
  uint64_t length;
  int impossible;
  double log_sum;   /* ScaleAccumulator: sum of logs of flushed products */
  double product;   /* ScaleAccumulator: product of the scales not yet logged */
  int count;        /* ScaleAccumulator: scales in product */
};

static void session_reset(augur_plugin_session* s) {
  int i;
  for (i = 0; i < N_STATES; ++i) s->alpha[i] = PI[i];
  s->length = 0;
  s->impossible = 0;
  s->log_sum = 0.0;
  s->product = 1.0;
  s->count = 0;
}

static void scale_add(augur_plugin_session* s, double scale) {
  if (s->count == LOG_EVERY || s->product < FLUSH_BELOW || scale < FLUSH_BELOW) {
    s->log_sum += log(s->product);
    s->product = 1.0;
    s->count = 0;
  }
  s->product *= scale;
  ++s->count;
}

static double log_likelihood(const augur_plugin_session* s) {
  if (s->impossible) return -INFINITY;
  return s->length == 0 ? 0.0 : s->log_sum + log(s->product);
}

/* Rabiner 1989 eqs. 19-20 with scaling; returns the scale factor c_t. */
static double forward_step(augur_plugin_session* s, int symbol) {
  const double* b = BT + symbol * N_STATES;
  double scale = 0.0;
  int i, j;
  if (s->length == 1) {
    for (j = 0; j < N_STATES; ++j) s->scratch[j] = PI[j] * b[j];
  } else {
    for (j = 0; j < N_STATES; ++j) {
      double sum = 0.0;
      for (i = 0; i < N_STATES; ++i) sum += s->alpha[i] * A[i * N_STATES + j];
      s->scratch[j] = sum * b[j];
    }
  }
  for (j = 0; j < N_STATES; ++j) scale += s->scratch[j];
  if (scale > 0.0) {
    const double inverse = 1.0 / scale;
    for (j = 0; j < N_STATES; ++j) s->scratch[j] *= inverse;
  }
  for (j = 0; j < N_STATES; ++j) s->alpha[j] = s->scratch[j];
  return scale;
}

static void predict(const augur_plugin_session* s, double* next_symbol) {
  double next_state[N_STATES];
  int i, j, o;
  if (s->impossible) {
    for (o = 0; o < N_SYMBOLS; ++o) next_symbol[o] = 0.0;
    return;
  }
  for (j = 0; j < N_STATES; ++j) {
    double sum = 0.0;
    if (s->length == 0) {
      next_state[j] = s->alpha[j];
      continue;
    }
    for (i = 0; i < N_STATES; ++i) sum += s->alpha[i] * A[i * N_STATES + j];
    next_state[j] = sum;
  }
  for (o = 0; o < N_SYMBOLS; ++o) {
    const double* b = BT + o * N_STATES;
    double sum = 0.0;
    for (j = 0; j < N_STATES; ++j) sum += next_state[j] * b[j];
    next_symbol[o] = sum;
  }
}

/* augur::nonexclusive_likelihood: L = P(O_1..t) / max_O' P(O'_1..t) * min(t, T) / T, capped at 1. */
static double likelihood(double log_p, uint64_t t, uint32_t* exact) {
  const int beyond_table = t > NORMALIZER_LENGTH;
  const uint64_t k = (beyond_table ? NORMALIZER_LENGTH : t) - 1;
  double td, fraction, value;
  if (t == 0) {
    *exact = 1;
    return 0.0;
  }
  *exact = NORMALIZER_EXACT[k] && !beyond_table;
  if (!isfinite(log_p) || !isfinite(NORMALIZER_LOG_UPPER[k])) return 0.0;
  td = (double)t;
  fraction = (EXPECTED_LENGTH < td ? EXPECTED_LENGTH : td) / EXPECTED_LENGTH;
  value = exp(log_p - NORMALIZER_LOG_UPPER[k]) * fraction;
  return 1.0 < value ? 1.0 : value;
}

/* ---- the ABI ---- */

static augur_plugin_session* create_session(void) {
  augur_plugin_session* s = (augur_plugin_session*)malloc(sizeof *s);
  if (s != NULL) session_reset(s);
  return s;
}

static void destroy_session(augur_plugin_session* s) { free(s); }

static void reset(augur_plugin_session* s) { session_reset(s); }

static int32_t observe_symbol(augur_plugin_session* s, int32_t symbol, augur_plugin_score* out,
                              double* next_symbol, uint32_t capacity) {
  double scale;
  if (s == NULL || out == NULL || (next_symbol != NULL && capacity < N_SYMBOLS)) return AUGUR_PLUGIN_E_ARGUMENT;
  if (symbol < 0 || symbol >= N_SYMBOLS) return AUGUR_PLUGIN_E_SYMBOL;
  ++s->length;
  if (!s->impossible) {
    scale = forward_step(s, symbol);
    if (scale > 0.0) {
      scale_add(s, scale);
    } else {
      int j;
      s->impossible = 1;
      for (j = 0; j < N_STATES; ++j) s->alpha[j] = 0.0;
    }
  }
  out->log_p = log_likelihood(s);
  out->likelihood = likelihood(out->log_p, s->length, &out->likelihood_exact);
  out->fraction = (double)s->length / EXPECTED_LENGTH;
  out->length = s->length;
  out->symbol = symbol;
  if (next_symbol != NULL) predict(s, next_symbol);
  return AUGUR_PLUGIN_OK;
}

static int32_t predict_first(const augur_plugin_session* s, double* next_symbol, uint32_t capacity) {
  if (s == NULL || next_symbol == NULL || capacity < N_SYMBOLS) return AUGUR_PLUGIN_E_ARGUMENT;
  predict(s, next_symbol);
  return AUGUR_PLUGIN_OK;
}

static const augur_plugin_hmm HMM = {
    sizeof(augur_plugin_hmm), N_STATES, N_SYMBOLS, NORMALIZER_LENGTH, PI, A, B,
    NORMALIZER_LOG_LOWER, NORMALIZER_LOG_UPPER, NORMALIZER_EXACT, {NULL, NULL, NULL, NULL}};

static const augur_plugin_descriptor DESCRIPTOR = {
    sizeof(augur_plugin_descriptor), AUGUR_PLUGIN_ABI_MAJOR, AUGUR_PLUGIN_ABI_MINOR, 0u,
    MODEL_NAME, MODEL_VERSION, MODEL_DESCRIPTION, MODEL_ENCODER,
    N_SYMBOLS, N_STATES, EXPECTED_LENGTH, THRESHOLD,
    create_session, destroy_session, reset, observe_symbol, NULL, predict_first,
    &HMM,
    {NULL}};

AUGUR_PLUGIN_EXPORT const augur_plugin_descriptor* augur_behavior_plugin(void) { return &DESCRIPTOR; }
)C";

}  // namespace

PluginProject generate_plugin_project(const BehaviorModel& model) {
  if (model.normalizer.empty()) {
    throw Error("augur.plugin.401", model.name, "/normalizer",
                "the model has no normaliser; compute it first (augur::with_normalizer)");
  }
  const Hmm& hmm = model.hmm;
  const int n = hmm.num_states();
  const int m = hmm.num_symbols();
  const std::size_t len = model.normalizer.size();
  PluginProject project;
  project.target = model.name;
  project.source_name = c_identifier(model.name) + "_plugin.c";

  std::ostringstream c;
  c << "/* " << project.source_name << ": behavior plugin \"" << model.name
    << "\", generated by `augur export-plugin`; do not edit. */\n"
    << "/* Scores exactly like the JSON model it came from (same log P and L). Build it with\n"
    << " * CMakeLists.txt next to it: find_package(Augur) + augur_add_behavior_plugin(). */\n"
    << "#include <math.h>\n#include <stdlib.h>\n\n#include \"augur/plugin.h\"\n\n"
    << "#define N_STATES " << n << "\n#define N_SYMBOLS " << m << "\n#define NORMALIZER_LENGTH "
    << len << "u\n"
    << "#define EXPECTED_LENGTH " << c_double(model.expected_length) << "\n"
    << "#define THRESHOLD " << c_double(model.threshold) << "\n"
    << "#define MODEL_NAME " << c_string(model.name) << "\n"
    << "#define MODEL_VERSION " << c_string(model.version) << "\n"
    << "#define MODEL_DESCRIPTION " << c_string(model.description) << "\n"
    << "#define MODEL_ENCODER " << c_string(model.encoder.to_json().dump()) << "\n\n"
    << "/* pi[i] = P(q_1 = i) */\nstatic const double PI[N_STATES] = {"
    << table(n, [&](std::size_t i) { return c_double(hmm.pi()(static_cast<int>(i))); }) << "};\n\n"
    << "/* A[i*N + j] = P(q_{t+1} = j | q_t = i) */\nstatic const double A[N_STATES * N_STATES] = {"
    << table(static_cast<std::size_t>(n) * n,
             [&](std::size_t k) {
               return c_double(hmm.A()(static_cast<int>(k / n), static_cast<int>(k % n)));
             })
    << "};\n\n"
    << "/* B[j*M + o] = P(O_t = o | q_t = j) (exported through the descriptor) */\n"
    << "static const double B[N_STATES * N_SYMBOLS] = {"
    << table(static_cast<std::size_t>(n) * m,
             [&](std::size_t k) {
               return c_double(hmm.B()(static_cast<int>(k / m), static_cast<int>(k % m)));
             })
    << "};\n\n"
    << "/* BT[o*N + j] = P(O_t = o | q_t = j): the emission column of one symbol, contiguous */\n"
    << "static const double BT[N_SYMBOLS * N_STATES] = {"
    << table(static_cast<std::size_t>(n) * m,
             [&](std::size_t k) {
               return c_double(hmm.B()(static_cast<int>(k % n), static_cast<int>(k / n)));
             })
    << "};\n\n"
    << "/* Bounds on log max_O P(O_1..t) for t = 1..NORMALIZER_LENGTH, computed by augur core. */\n"
    << "static const double NORMALIZER_LOG_LOWER[NORMALIZER_LENGTH] = {"
    << table(len, [&](std::size_t t) { return c_double(model.normalizer[t].log_lower); }) << "};\n"
    << "static const double NORMALIZER_LOG_UPPER[NORMALIZER_LENGTH] = {"
    << table(len, [&](std::size_t t) { return c_double(model.normalizer[t].log_upper); }) << "};\n"
    << "static const uint8_t NORMALIZER_EXACT[NORMALIZER_LENGTH] = {"
    << table(
           len, [&](std::size_t t) { return std::string(model.normalizer[t].exact ? "1" : "0"); },
           16)
    << "};\n"
    << kBody;
  project.source = c.str();

  std::ostringstream cm;
  cm << "# Builds behavior plugin \"" << model.name << "\" (generated by `augur export-plugin`).\n"
     << "#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<augur install prefix> && cmake --build "
        "build\n"
     << "# gives build/" << model.name << ".so; copy it into augurd's models directory.\n"
     << "cmake_minimum_required(VERSION 3.16)\n"
     << "project(augur_plugin_" << c_identifier(model.name) << " LANGUAGES C)\n"
     << "find_package(Augur 0.1 REQUIRED)\n"
     << "augur_add_behavior_plugin(" << model.name << " SOURCES " << project.source_name << ")\n";
  project.cmake_lists = cm.str();
  return project;
}

std::vector<std::string> write_plugin_project(const PluginProject& project,
                                              const std::string& directory) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec)
    throw Error("augur.plugin.402", directory, "", "cannot create directory: " + ec.message());
  std::vector<std::string> written;
  for (const auto& [name, text] :
       {std::pair<std::string, const std::string*>{project.source_name, &project.source},
        {"CMakeLists.txt", &project.cmake_lists}}) {
    const std::string path = (std::filesystem::path(directory) / name).string();
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << *text;
    out.close();
    if (!out) throw Error("augur.plugin.402", path, "", "cannot write file");
    written.push_back(path);
  }
  return written;
}

}  // namespace augur::plugin_export
