# Topic /augur/likelihoods: one sample per agent per observation event.
std_msgs/Header header   # stamp = time of the triggering observation
uint64 agent_id
string encoder
uint64 episode           # increments each time the agent's recognisers restart
uint32 t                 # events observed in this episode
uint32 symbol            # the symbol just observed
ModelScore[] scores
string most_likely       # argmax of the posterior; "" when no model fits
float64 most_likely_fraction
float64[] next_symbol_probabilities  # P(O_t+1 | O_1..t, most likely model), size M
uint64 hypothesis       # the hypothesis these scores belong to (its detections carry the same id); 0: none
