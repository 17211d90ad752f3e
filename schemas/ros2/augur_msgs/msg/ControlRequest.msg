# Topic /augur/control/request.
string client_id         # unique per client process; replies carry it back
uint64 sequence_number   # per client; replies carry it back
string command           # list_models | get_estimate | list_agents | reset_agent | stats
uint64 agent_id          # for get_estimate and reset_agent
