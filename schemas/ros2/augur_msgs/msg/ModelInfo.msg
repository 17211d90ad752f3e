# One entry of the model catalogue (a loaded model or a file that failed to load).
string name
string version
string description
string source            # file path
string kind              # "json" or "so"
uint32 n_states
uint32 n_symbols
float64 expected_length  # T_i, events
float64 threshold
string encoder
string status            # "loaded" or "error"
string error             # "" when loaded
builtin_interfaces/Time load_time
