# Topic /augur/control/reply.
string client_id
uint64 sequence_number
int32 status_code        # 0 ok, otherwise an error (see docs/protocol.md)
string message           # human-readable error or "ok"
string payload_json      # the result as JSON
